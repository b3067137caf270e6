#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Installs what pyctrl needs on a Debian/Ubuntu machine and builds it:
#   system packages (compiler, CMake, SUNDIALS, Python with its headers and venv),
#   a virtual environment ($PYCTRL_VENV, default .venv), pyctrl in it (pip install .),
#   and a CMake build of the C parts and their tests in build/.
# Sourced by tools/quickstart.sh and tools/test.sh; safe to run again (it skips what is there).
# Works from a bare Debian 12 / Ubuntu 24.04 with nothing but apt (as root, or with sudo).
#
# PYCTRL_SETUP_DRY_RUN=1 bash tools/setup.sh   prints each check and what it would install,
#   create and build, and changes nothing (apt-get is not run, not even its update).
# PYCTRL_BASE_PYTHON=python3.12                the interpreter to build against (default python3).
set -euo pipefail
PYCTRL_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${PYCTRL_VENV:-$PYCTRL_ROOT/.venv}
PYTHON=${PYCTRL_BASE_PYTHON:-python3}
DRY_RUN=${PYCTRL_SETUP_DRY_RUN:-0}
say() { printf '\033[1m[pyctrl]\033[0m %s\n' "$*" >&2; }
# A line when each step starts, and one with its duration when it ends.
_step_name="" _step_start=0
step() { _step_name=$1; _step_start=$SECONDS; say "$1"; }
step_done() { say "  done in $((SECONDS - _step_start)) s: ${_step_name%% (*}"; }
dry() { [ "$DRY_RUN" = 1 ]; }
check() { dry && say "check: $*"; return 0; }   # the decisions, told in a dry run

SUDO=""
_apt_updated=0
apt_update() {   # once per run, and only when something is to be installed
  if dry || [ "$_apt_updated" = 1 ]; then return 0; fi
  if [ "$(id -u)" != 0 ]; then
    command -v sudo >/dev/null || { say "packages are missing, but this is not root and there is no sudo: install them (see below), then run again"; exit 1; }
    SUDO=sudo
  fi
  say "apt-get update (package lists from the Debian/Ubuntu mirrors; about 30 MB, under a minute)"
  $SUDO apt-get update -q
  _apt_updated=1
}
apt_install() {
  [ $# -gt 0 ] || return 0
  if dry; then say "dry run: would apt-get install $*"; return 0; fi
  step "installing Debian packages: $* (from the apt mirrors; 1-5 min, apt prints each package)"
  apt_update
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "$@"
  step_done
}
# The first of these package names that apt knows: python3.11-venv on Debian 12, python3.12-venv
# on Ubuntu 24.04, for the interpreter's own version (python3-venv is the default version's, so
# it is the answer only when the versioned one is unknown).  Call apt_update first: a bare
# container has no package lists.
apt_pick() {
  local p
  for p in "$@"; do
    if apt-cache show "$p" >/dev/null 2>&1; then echo "$p"; return 0; fi
  done
  echo "${@: -1}"
}

# 1. Python first: what else it needs (venv, headers) can only be asked of the interpreter itself.
if command -v "$PYTHON" >/dev/null; then
  check "$PYTHON is $(command -v "$PYTHON")"
else
  case "$PYTHON" in
    python3|python3.[0-9]*) check "$PYTHON not found"; apt_install "$PYTHON" ;;
    *) say "PYCTRL_BASE_PYTHON=$PYTHON not found; install it or unset PYCTRL_BASE_PYTHON"; exit 1 ;;
  esac
fi

# 2. Build tools, SUNDIALS, and what this Python lacks for a venv (ensurepip) and for embedding
#    (Python.h and libpython, CMake's Development.Embed).
need_pkgs=()
have_cmd() { command -v "$1" >/dev/null; }
want() {   # want PACKAGE WHAT TEST...: PACKAGE is needed unless TEST succeeds
  local pkg=$1 what=$2
  shift 2
  if "$@"; then check "$what: there"; else check "$what: missing, needs $pkg"; need_pkgs+=("$pkg"); fi
}
want cmake "cmake" have_cmd cmake
want build-essential "C compiler and make" eval 'have_cmd cc && have_cmd make'
want valgrind "valgrind (tools/valgrind.sh)" have_cmd valgrind
want libsundials-dev "SUNDIALS headers" test -f /usr/include/cvode/cvode.h
if command -v "$PYTHON" >/dev/null; then
  ver=$("$PYTHON" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
  if "$PYTHON" -c 'import ensurepip, venv' 2>/dev/null; then
    check "python $ver has ensurepip and venv"
  else
    check "python $ver lacks ensurepip (Debian splits it off)"
    apt_update; need_pkgs+=("$(apt_pick "python$ver-venv" python3-venv)")
  fi
  if "$PYTHON" - <<'EOF' 2>/dev/null
import os, sys, sysconfig
inc = sysconfig.get_paths()["include"]
lib = os.path.join(sysconfig.get_config_var("LIBDIR") or "", sysconfig.get_config_var("LDLIBRARY") or "")
sys.exit(0 if os.path.isfile(os.path.join(inc, "Python.h")) and os.path.isfile(lib) else 1)
EOF
  then
    check "python $ver has Python.h and its shared libpython"
  else
    check "python $ver lacks Python.h or libpython (embedding needs both)"
    apt_update; need_pkgs+=("$(apt_pick "python$ver-dev" python3-dev)")
  fi
else
  # Only in a dry run: python3 would have been installed above.
  check "after installing $PYTHON: ensurepip and Python.h are probed with it, python3-venv/python3-dev installed if missing"
fi
apt_install "${need_pkgs[@]}"

# 3. The virtual environment.  One without pip (made before python3-venv was there) is made
#    again over itself, which adds pip and keeps what is installed.
if [ -x "$VENV/bin/python" ] && "$VENV/bin/python" -m pip --version >/dev/null 2>&1; then
  check "virtual environment $VENV found"
elif dry; then
  say "dry run: would create the virtual environment $VENV"
else
  step "creating the virtual environment $VENV (a few seconds)"
  "$PYTHON" -m venv "$VENV"
  step_done
fi
if dry; then
  say "dry run: would pip install ${PYCTRL_ROOT}[test,plot] into $VENV and build $PYCTRL_ROOT/build with CMake"
  # shellcheck disable=SC2317  # 'exit' when run, 'return' when sourced
  return 0 2>/dev/null || exit 0
fi
# 4. pyctrl into the venv.  Skipped when the venv holds the install of exactly these sources: a
#    stamp in the venv records a hash of every file the wheel is built from (pyproject.toml, the
#    CMake files, csrc/, python/, modelica/) and of the interpreter; any change reinstalls.
install_inputs_hash() {
  ( cd "$PYCTRL_ROOT" && {
      "$VENV/bin/python" -c 'import sys; print(sys.version)'
      find pyproject.toml CMakeLists.txt csrc python modelica -type f \
        ! -name '*.pyc' ! -path '*/__pycache__/*' ! -path '*.egg-info/*' -print0 |
        LC_ALL=C sort -z | xargs -0 sha256sum
    } | sha256sum | cut -d' ' -f1 )
}
stamp="$VENV/.pyctrl-install-stamp"
inputs=$(install_inputs_hash)
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$inputs" ] && "$VENV/bin/python" -c 'import pyctrl' 2>/dev/null; then
  say "pyctrl in $VENV is the install of these sources (stamp $stamp): no pip install"
else
  rm -f "$stamp"
  step "installing pyctrl and its dependencies into $VENV (pip install '.[test,plot]': the first time 68 packages, 230 MB from PyPI, 0.9 GB in the venv, and a compile of the C parts, 2-10 min; pip prints each package)"
  "$VENV/bin/python" -m pip install --disable-pip-version-check --progress-bar off "${PYCTRL_ROOT}[test,plot]"
  echo "$inputs" >"$stamp"
  step_done
fi

# 5. The CMake build of the C parts and their tests.  Configured once (again only for another
#    Python); 'cmake --build' itself reconfigures when a CMake file changed, and rebuilds only
#    what changed.
build="$PYCTRL_ROOT/build"
configured_python=$(sed -n 's/^Python_EXECUTABLE:[A-Z]*=//p' "$build/CMakeCache.txt" 2>/dev/null || true)
if [ "$configured_python" = "$VENV/bin/python" ]; then
  say "CMake build in $build: configured already"
else
  step "configuring the CMake build in $build (a few seconds)"
  cmake -S "$PYCTRL_ROOT" -B "$build" -DPython_EXECUTABLE="$VENV/bin/python" >/dev/null
  step_done
fi
step "building the C parts and tests in $build (about 1 min the first time, seconds after; a line per file compiled)"
cmake --build "$build" -j "$(nproc)" | { grep -E '^\[ *[0-9]+%\] (Building|Linking)' || true; }
step_done
export PATH="$VENV/bin:$PATH"
