"""The package's imports: every module imports on its own (in a process where none of ours was
imported yet), and the graph of imports between its modules, those inside functions included, has no
cycle."""

from __future__ import annotations

import ast
import graphlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("lfs_lerobot", "lerobot_policy_lfs")


def module_files() -> dict[str, Path]:
    """Dotted module name -> its file, for every module of our packages."""
    files = {}
    for package in PACKAGES:
        for path in sorted((ROOT / package).rglob("*.py")):
            parts = path.relative_to(ROOT).with_suffix("").parts
            files[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    return files


MODULES = module_files()


def imported_modules(path: Path) -> set[str]:
    """Our modules that `path` imports anywhere in its body: `from a.b import c` names a.b.c when that is a
    module, else a.b. (A package's __init__ running first is Python's doing, not an import of ours.)"""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import"
            submodules = [f"{node.module}.{alias.name}" for alias in node.names]
            names = [name if name in MODULES else node.module for name in submodules]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        else:
            continue
        found |= {name for name in names if name in MODULES}
    return found


def test_the_import_graph_has_no_cycle():
    graph = {name: imported_modules(path) - {name} for name, path in MODULES.items()}
    try:
        order = list(graphlib.TopologicalSorter(graph).static_order())
    except graphlib.CycleError as error:
        pytest.fail(f"import cycle: {' -> '.join(error.args[1])}")
    assert set(order) == set(MODULES)


# In a fresh interpreter: import every third-party module ours import (the slow part, done once), check
# that none of ours came with them, then fork one child per module of ours, which imports it alone.
FORKED_IMPORTS = r"""
import importlib, json, os, sys, traceback
ours, external = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for name in external:
    try:
        importlib.import_module(name)
    except Exception:
        pass  # an optional package, imported only where it is used
already = sorted(m for m in sys.modules if m.split(".")[0] in ("lfs_lerobot", "lerobot_policy_lfs"))
results = {}
for name in ours:
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid == 0:
        try:
            importlib.import_module(name)
            os._exit(0)
        except BaseException:
            sys.stderr.write(f"--- {name}\n{traceback.format_exc()}")
            sys.stderr.flush()
            os._exit(1)
    _, status = os.waitpid(pid, 0)
    results[name] = os.waitstatus_to_exitcode(status)
print(json.dumps({"already": already, "results": results}))
"""


def external_imports() -> list[str]:
    names = set()
    for path in MODULES.values():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                names.add(node.module)
            elif isinstance(node, ast.Import):
                names |= {alias.name for alias in node.names}
    return sorted(n for n in names if n.split(".")[0] not in PACKAGES and n != "__future__")


@pytest.fixture(scope="module")
def fresh_imports() -> dict[str, int]:
    """Each module's import exit code, each imported in a process where no module of ours was."""
    run = subprocess.run([sys.executable, "-c", FORKED_IMPORTS, json.dumps(sorted(MODULES)),
                          json.dumps(external_imports())], capture_output=True, text=True, cwd=ROOT,
                         timeout=600)
    assert run.returncode == 0, run.stderr[-3000:]
    out = json.loads(run.stdout.strip().splitlines()[-1])
    assert out["already"] == [], f"importing third-party modules imported ours: {out['already']}"
    assert set(out["results"]) == set(MODULES)
    return {"codes": out["results"], "stderr": run.stderr}


@pytest.mark.parametrize("name", sorted(MODULES))
def test_every_module_imports_on_its_own(name, fresh_imports):
    code = fresh_imports["codes"][name]
    assert code == 0, fresh_imports["stderr"].split(f"--- {name}\n", 1)[-1].split("\n--- ", 1)[0][-3000:]
