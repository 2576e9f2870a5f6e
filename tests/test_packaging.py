"""A non-editable install (a wheel) must carry the preset files."""

import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_ships_the_presets_and_finds_them(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path / "wheel"), str(REPO)], check=True, cwd=tmp_path)
    wheel = next((tmp_path / "wheel").glob("lerobot_policy_lfs-*.whl"))
    with zipfile.ZipFile(wheel) as archive:
        archive.extractall(tmp_path / "site")
    probe = ("import json; from lfs_lerobot.presets import preset_dir, preset_names; "
             "print(json.dumps({k: [str(preset_dir(k)), preset_names(k)] for k in ('dataset', 'policy')}))")
    env = {**os.environ, "PYTHONPATH": str(tmp_path / "site")}
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=env,
                         cwd=tmp_path)
    found = json.loads(out.stdout)
    for kind, folder in (("dataset", "datasets_cfg"), ("policy", "policies")):
        directory, names = found[kind]
        assert directory.startswith(str(tmp_path / "site")) and directory.endswith(f"_presets/{folder}")
        assert names == sorted(p.stem for p in (REPO / folder).glob("*.yaml"))


def test_every_package_folder_is_listed_for_the_wheel():
    """setuptools ships only the packages pyproject names: a folder not named is not in the wheel."""
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    for package in ("lfs_lerobot", "lerobot_policy_lfs"):
        for init in (REPO / package).rglob("__init__.py"):
            name = ".".join(init.parent.relative_to(REPO).parts)
            assert name in listed, f"{name} is missing from [tool.setuptools] packages"
