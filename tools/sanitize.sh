#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Builds the C parts with AddressSanitizer + UndefinedBehaviorSanitizer
# (-DPYCTRL_SANITIZE=ON) in build-asan/ and runs every ctest there.
#
# Why a copy of the sources: building libpyctrl copies it into the source
# tree's modelica/PyCtrl/Resources/Library (for loadFile()), and an
# ASan-instrumented libpyctrl there would break every non-ASan host that
# loads it (ASan's runtime must be the first library of the process).  The
# build therefore runs on a snapshot in build-asan/src, never touching the
# tree others use.
#
# Leaks: CPython never frees what an embedded interpreter allocates (by
# design pyctrl never calls Py_Finalize), so LeakSanitizer would report
# thousands of blocks from libpython and numpy.  Those are suppressed by
# module; a leak whose allocation stack has no Python frame (a malloc in
# libpyctrl, libpyctrl_sim or a test that is never freed) still fails the run.
#
# Usage: tools/sanitize.sh [ctest arguments, e.g. -R core]
# Env:   PYCTRL_VENV (default .venv) selects the Python to build against.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${PYCTRL_VENV:-$ROOT/.venv}
OUT=$ROOT/build-asan
SRC=$OUT/src
BIN=$OUT/bin
say() { printf '\033[1m[sanitize]\033[0m %s\n' "$*" >&2; }

[ -x "$VENV/bin/python" ] || { echo "sanitize.sh: no Python at $VENV/bin/python; run tools/setup.sh first" >&2; exit 2; }

say "snapshot of the sources in $SRC"
mkdir -p "$SRC" "$BIN"
# Refresh the snapshot: delete files that disappeared, overwrite the rest.
find "$SRC" -mindepth 1 -maxdepth 1 -exec rm -rf {} +
tar -C "$ROOT" -cf - \
  --exclude=./.git --exclude=./.venv --exclude=./build --exclude='./build-*' --exclude=./out \
  --exclude='__pycache__' --exclude='*.pyc' --exclude=./modelica/PyCtrl/Resources/Library \
  --exclude=.pytest_cache --exclude=.hypothesis . | tar -C "$SRC" -xf -

say "configuring and building with -DPYCTRL_SANITIZE=ON in $BIN"
cmake -S "$SRC" -B "$BIN" -DPython_EXECUTABLE="$VENV/bin/python" -DPYCTRL_SANITIZE=ON \
  -DCMAKE_BUILD_TYPE=RelWithDebInfo >"$OUT/configure.log" 2>&1 || { cat "$OUT/configure.log" >&2; exit 1; }
cmake --build "$BIN" -j "${PYCTRL_JOBS:-2}" >"$OUT/build.log" 2>&1 || { tail -50 "$OUT/build.log" >&2; exit 1; }

# Allocations made inside the interpreter and its extension modules: see
# the comment at the top.  The pattern matches any frame's module.
cat >"$OUT/lsan.supp" <<'EOF'
leak:libpython3
leak:/site-packages/
leak:/lib-dynload/
EOF

# abort_on_error: a finding ends the test with a non-zero status ctest sees.
# The soak tests watch resident memory; ASan's quarantine keeps freed blocks
# resident on purpose, so it is kept small to leave the 1 MiB limit meaningful.
export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:detect_stack_use_after_return=1:check_initialization_order=1:quarantine_size_mb=1:malloc_context_size=30"
export LSAN_OPTIONS="suppressions=$OUT/lsan.supp:print_suppressions=0"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"
# Python allocates with malloc directly, so ASan sees every object
# (use-after-free of a PyObject is then found too).
export PYTHONMALLOC=malloc

say "ctest under ASan+UBSan"
cd "$BIN"
# The soak tests' 1 MiB resident-memory limit measures libpyctrl in the
# normal build; under ASan the allocator's own caches and quarantine grow
# by a few MiB, so here the soaks run below, for errors and leaks only.
ctest --output-on-failure -E '^soak_' "$@"
if [ $# -eq 0 ]; then
  say "bench_soak under ASan+UBSan (errors and leaks; memory growth is checked in the normal build)"
  export PYTHONPATH="$SRC/python:$SRC/tests/fixtures"
  "$BIN/bench/bench_soak" one 100000 --limit-kib 1048576
  "$BIN/bench/bench_soak" many 100000 --limit-kib 1048576
  "$BIN/bench/bench_soak" cycles 5000 --limit-kib 1048576
fi
say "ASan+UBSan: all tests passed"
