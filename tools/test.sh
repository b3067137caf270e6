#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every test of pyctrl: installs and builds (tools/setup.sh), then ctest and pytest.
# Extra arguments go to pytest (e.g. tools/test.sh -k simulate).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
cd "$PYCTRL_ROOT/build"
say "ctest"
ctest --output-on-failure
cd "$PYCTRL_ROOT"
say "pytest"
"$VENV/bin/python" -m pytest tests "$@"
# The checks of issue 3: sanitizers, valgrind, fuzzing.  PYCTRL_QUICK=1 skips them.
if [ "${PYCTRL_QUICK:-0}" != 1 ]; then
  say "AddressSanitizer + UndefinedBehaviorSanitizer build and ctest"
  bash "$PYCTRL_ROOT/tools/sanitize.sh"
  say "valgrind memcheck"
  bash "$PYCTRL_ROOT/tools/valgrind.sh"
  say "fuzzing (${FUZZ_SECONDS:-60} s)"
  FUZZ_SECONDS=${FUZZ_SECONDS:-60} bash "$PYCTRL_ROOT/tools/fuzz.sh"
fi
