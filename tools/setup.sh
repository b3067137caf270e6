#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs what pyctrl needs on a Debian/Ubuntu machine and builds it:
#   system packages (compiler, CMake, SUNDIALS, Python headers and venv),
#   a virtual environment ($PYCTRL_VENV, default .venv), pyctrl in it (pip install .),
#   and a CMake build of the C parts and their tests in build/.
# Sourced by tools/quickstart.sh and tools/test.sh; safe to run again (it skips what is there).
set -euo pipefail
PYCTRL_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${PYCTRL_VENV:-$PYCTRL_ROOT/.venv}
PYTHON=${PYCTRL_BASE_PYTHON:-python3}
say() { printf '\033[1m[pyctrl]\033[0m %s\n' "$*" >&2; }

need_pkgs=()
command -v cmake >/dev/null || need_pkgs+=(cmake)
command -v cc >/dev/null || need_pkgs+=(build-essential)
command -v valgrind >/dev/null || need_pkgs+=(valgrind)   # tools/valgrind.sh (the tests)
[ -f /usr/include/cvode/cvode.h ] || need_pkgs+=(libsundials-dev)
command -v "$PYTHON" >/dev/null || need_pkgs+=(python3)
if command -v "$PYTHON" >/dev/null; then
  inc=$("$PYTHON" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  [ -f "$inc/Python.h" ] || need_pkgs+=(python3-dev)
  "$PYTHON" -c 'import ensurepip' 2>/dev/null || need_pkgs+=(python3-venv)
fi
if [ ${#need_pkgs[@]} -gt 0 ]; then
  say "installing Debian packages: ${need_pkgs[*]}"
  SUDO=""; [ "$(id -u)" = 0 ] || SUDO=sudo
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need_pkgs[@]}" >/dev/null
fi

if [ ! -x "$VENV/bin/python" ]; then
  say "creating the virtual environment $VENV"
  "$PYTHON" -m venv "$VENV"
fi
say "installing pyctrl into $VENV (pip install .)"
"$VENV/bin/python" -m pip install -q --disable-pip-version-check "$PYCTRL_ROOT[test,plot]"

say "building the C parts and tests in $PYCTRL_ROOT/build"
cmake -S "$PYCTRL_ROOT" -B "$PYCTRL_ROOT/build" -DPython_EXECUTABLE="$VENV/bin/python" >/dev/null
cmake --build "$PYCTRL_ROOT/build" -j "$(nproc)" >/dev/null
export PATH="$VENV/bin:$PATH"
