# `make demo`: set up and run the main job; `make test`: set up and run the tests.
.PHONY: setup demo test lint bench

setup: .venv/.setup-done

.venv/.setup-done: pyproject.toml scripts/setup.sh
	bash scripts/setup.sh
	touch $@

demo: setup
	bash scripts/demo.sh

test: setup
	MUJOCO_GL=$${MUJOCO_GL:-egl} HF_HUB_OFFLINE=1 .venv/bin/pytest -q

lint: setup
	.venv/bin/ruff check .
