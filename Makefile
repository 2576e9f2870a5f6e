# `make demo`: set up and run the main job; `make test`: set up and run the tests.
.PHONY: setup demo test test-fast lint bench

setup: .venv/.setup-done

.venv/.setup-done: pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $@

demo: setup
	bash scripts/demo.sh

test: setup
	MUJOCO_GL=$${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 .venv/bin/pytest -q --durations=15

test-fast: setup  # everything but the tests marked slow (CI runs them all: `make test`)
	MUJOCO_GL=$${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 .venv/bin/pytest -q -m "not slow"

lint: setup
	.venv/bin/ruff check .
