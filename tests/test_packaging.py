"""A non-editable install (a wheel) must carry the preset files and the shipped SAC actors."""

import hashlib
import json
import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_wheel_ships_the_presets_and_the_sac_actors_and_finds_them(tmp_path):
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", "--no-build-isolation",
                    "-w", str(tmp_path / "wheel"), str(REPO)], check=True, cwd=tmp_path)
    wheel = next((tmp_path / "wheel").glob("lerobot_policy_lfs-*.whl"))
    site = tmp_path / "site"
    with zipfile.ZipFile(wheel) as archive:
        archive.extractall(site)
    probe = ("import json; from lfs_lerobot.presets import PRESET_KINDS, preset_dir, preset_names; "
             "from lfs_lerobot.oracles import shipped; "
             "print(json.dumps({'presets': {k: [f, str(preset_dir(k)), preset_names(k)] "
             "for k, f in PRESET_KINDS.items()}, 'actors': str(shipped.ACTORS_DIR), "
             "'manifest': shipped.manifest()}))")
    # the wheel's files first; the suite's network guard (tests/netguard, on PYTHONPATH) stays on
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(site), os.environ["PYTHONPATH"]])}
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True, env=env,
                         cwd=tmp_path)
    found = json.loads(out.stdout)
    # every preset folder of the repository (each one a kind), all its presets, byte for byte
    folders = {f for f, _, _ in found["presets"].values()}
    assert folders == {p.parent.name for p in REPO.glob("*/*.yaml")}  # the repository's preset folders
    for kind, (folder, directory, names) in found["presets"].items():
        assert directory == str(site / "lfs_lerobot" / "_presets" / folder), kind
        shipped_files = sorted((REPO / folder).glob("*.yaml"))
        assert shipped_files and names == [p.stem for p in shipped_files], kind
        for path in shipped_files:
            assert (Path(directory) / path.name).read_bytes() == path.read_bytes(), path
    # the SAC actors: every file of the package's sac_actors, loaded from the installed copy
    actors = Path(found["actors"])
    assert actors == site / "lfs_lerobot" / "oracles" / "sac_actors"
    source = sorted(p for p in (REPO / "lfs_lerobot" / "oracles" / "sac_actors").iterdir() if p.is_file())
    assert {p.name for p in source} >= {"manifest.json", "walker_stand.pt", "walker_walk.pt"}
    assert sorted(p.name for p in actors.iterdir()) == [p.name for p in source]
    for path in source:
        assert (actors / path.name).read_bytes() == path.read_bytes(), path.name
    assert {"walker_stand", "walker_walk"} <= found["manifest"].keys()
    for entry in found["manifest"].values():
        assert hashlib.sha256((actors / entry["file"]).read_bytes()).hexdigest() == entry["sha256"]


def test_every_package_folder_is_listed_for_the_wheel():
    """setuptools ships only the packages pyproject names: a folder not named is not in the wheel."""
    listed = set(tomllib.loads((REPO / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    for package in ("lfs_lerobot", "lerobot_policy_lfs"):
        for init in (REPO / package).rglob("__init__.py"):
            name = ".".join(init.parent.relative_to(REPO).parts)
            assert name in listed, f"{name} is missing from [tool.setuptools] packages"
