# `make demo`: set up and run the main job; `make test`: set up and run the tests.
.PHONY: setup demo test test-fast lint bench
# The venv's bytecode is a cache of its own: Python writes it at a module's first import (set-up writes
# most of it), also where the shell sets PYTHONDONTWRITEBYTECODE; without it every process that imports
# LeRobot compiles it again.
unexport PYTHONDONTWRITEBYTECODE

setup: .venv/.setup-done

.venv/.setup-done: pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $@

demo: setup
	bash scripts/demo.sh

# Three pytest workers on this project's 2 cores: with one per core, the tests (waiting on the processes
# and files they start) kept 1.75 of 2 cores busy. Each worker holds about 1.5 GB and its script servers
# 0.85 GB each: on a larger machine, set TEST_WORKERS to what its memory allows. A test file stays on one
# worker (its module fixtures are built once).
TEST_WORKERS ?= 3
test: setup
	MUJOCO_GL=$${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 .venv/bin/pytest -q -n $(TEST_WORKERS) --dist loadfile \
	  --durations=15

test-fast: setup  # everything but the tests marked slow (CI runs them all: `make test`)
	MUJOCO_GL=$${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 .venv/bin/pytest -q -m "not slow"

lint: setup
	.venv/bin/ruff check .
