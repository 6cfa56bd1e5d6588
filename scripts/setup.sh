#!/usr/bin/env bash
# Set up hapticsim on a fresh Debian/Ubuntu machine: system libraries for headless
# rendering (EGL), a virtual environment in .venv, and the exact versions of
# constraints.txt. Usage: scripts/setup.sh [test]   ("test" adds the test extras).
set -euo pipefail
cd "$(dirname "$0")/.."

need_apt=()
for pkg in libegl1 libegl-mesa0 libgl1-mesa-dri; do
  dpkg -s "$pkg" >/dev/null 2>&1 || need_apt+=("$pkg")
done
if [ ${#need_apt[@]} -gt 0 ]; then
  if command -v apt-get >/dev/null 2>&1; then
    SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
    echo "setup: installing ${need_apt[*]} (headless MuJoCo rendering)"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_apt[@]}" >/dev/null
  else
    echo "setup: warning: no apt-get; install EGL (${need_apt[*]}) yourself for rendering" >&2
  fi
fi

PYTHON=${PYTHON:-python3}
[ -x .venv/bin/python ] || "$PYTHON" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
extras=""
[ "${1:-}" = "test" ] && extras="[test]"
# torch first, pinned, so nothing else can make pip choose a CUDA build.
.venv/bin/python -m pip install -q -c constraints.txt "torch==2.13.0"
.venv/bin/python -m pip install -q -c constraints.txt -e ".${extras}"
.venv/bin/python -m pip check
echo "setup: done ($(.venv/bin/hapticsim --version))"
