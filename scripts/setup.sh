#!/usr/bin/env bash
# Set up a fresh machine: system libraries (if missing), a Python >= 3.12 venv in .venv, the project.
set -euo pipefail
cd "$(dirname "$0")/.."
VENV=${VENV:-.venv}

python_ok() { "$1" -c 'import sys; sys.exit(sys.version_info < (3, 12))' 2>/dev/null; }

find_python() {
  local candidates=("${PYTHON:-}" python3.13 python3.12 python3)
  if command -v pyenv >/dev/null 2>&1; then
    candidates+=("$(pyenv root)"/versions/3.1[2-9]*/bin/python)
  fi
  candidates+=("$HOME"/.pyenv/versions/3.1[2-9]*/bin/python /usr/local/bin/python3.1[2-9] /usr/bin/python3.1[2-9])
  for py in "${candidates[@]}"; do
    [ -n "$py" ] && command -v "$py" >/dev/null 2>&1 && python_ok "$py" && { command -v "$py"; return; }
  done
  echo "error: no Python >= 3.12 found (LeRobot 0.6 needs it). Install one (e.g. 'pyenv install 3.12')" \
       "or point PYTHON=/path/to/python3.12 at it." >&2
  exit 1
}

# FFmpeg's shared libraries let torchcodec decode the datasets' videos (pyav is the slower fallback);
# EGL/GL libraries let MuJoCo render headless. Headless Chromium runs the web-viewer test
# (tests/viz/test_web_viewer.py); a distribution without Debian's package skips that test (CI fails it).
need_apt=()
want_apt=()
ldconfig -p | grep -q 'libavutil.so' || need_apt+=(ffmpeg)
ldconfig -p | grep -q 'libEGL.so.1' || need_apt+=(libegl1 libgl1 libgles2)
command -v chromium-headless-shell >/dev/null 2>&1 || want_apt+=(chromium-headless-shell)
if [ ${#need_apt[@]} -gt 0 ] || [ ${#want_apt[@]} -gt 0 ]; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    echo "Installing system packages: ${need_apt[*]} ${want_apt[*]}"
    apt-get update -qq
    if [ ${#need_apt[@]} -gt 0 ]; then
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${need_apt[@]}" >/dev/null
    fi
    for pkg in ${want_apt[@]+"${want_apt[@]}"}; do
      DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "$pkg" >/dev/null ||
        echo "warning: could not install $pkg; the tests that need it are skipped" >&2
    done
  else
    echo "warning: missing system packages: ${need_apt[*]} ${want_apt[*]} (install them with your package" \
         "manager)" >&2
  fi
fi

if [ ! -x "$VENV/bin/python" ] || ! python_ok "$VENV/bin/python"; then
  PY=$(find_python)
  echo "Creating $VENV with $PY ($("$PY" --version))"
  rm -rf "$VENV"
  "$PY" -m venv "$VENV"
fi
# uv installs the project: from its cache it links the wheels' files instead of unpacking them (torch and
# its CUDA libraries are gigabytes): a set-up with a warm cache takes a fraction of pip's time
# (docs/cli.md). It reads no pip.conf: an index of your own goes in UV_INDEX_URL / UV_EXTRA_INDEX_URL,
# or LFS_INSTALLER=pip uses pip as before.
if [ "${LFS_INSTALLER:-uv}" = uv ] && "$VENV/bin/python" -m pip install -q "uv>=0.5,<1"; then
  if "$VENV/bin/uv" pip install -q --python "$VENV/bin/python" -e ".[dev]"; then
    # Bytecode for the modules the project's commands and tests import, written by importing them
    # (two processes, one per group), instead of compiling all 20k modules of the install: with
    # PYTHONDONTWRITEBYTECODE set, nothing else would write it, and every lerobot-train would start
    # twice as slowly.
    warm() {
      env -u PYTHONDONTWRITEBYTECODE MUJOCO_GL="${MUJOCO_GL:-egl}" "$VENV/bin/python" -c \
        'import importlib, sys; [importlib.import_module(name) for name in sys.argv[1:]]' "$@" \
        2> >(grep -v "reward functions were updated in v1.2.1" >&2)  # gymnasium-robotics' notice at import
    }
    warm lerobot.scripts.lerobot_train lerobot.scripts.lerobot_eval lerobot.scripts.lerobot_record \
      lerobot.scripts.lerobot_dataset_viz transformers.models.auto.modeling_auto & first=$!
    # torch last here: by then the first process has compiled it (26 s in all, against 33 with torch early)
    warm dm_control.suite mujoco gymnasium_robotics rerun scipy.stats matplotlib.pyplot pytest xdist \
      hypothesis submitit timm accelerate lerobot_policy_lfs lfs_lerobot.cli.study & second=$!
    wait "$first"
    wait "$second"
  else
    echo "warning: uv could not install the project; trying pip (LFS_INSTALLER=pip skips uv)" >&2
    "$VENV/bin/python" -m pip install -q -e ".[dev]"
  fi
else
  "$VENV/bin/python" -m pip install -q --upgrade pip
  "$VENV/bin/python" -m pip install -q -e ".[dev]"
fi
echo "Environment ready: $VENV ($("$VENV/bin/python" --version))"
