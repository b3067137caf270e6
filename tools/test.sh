#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs every test of pyctrl: installs and builds (tools/setup.sh), then ctest, pytest, the
# OpenModelica stage, and (unless PYCTRL_QUICK=1) sanitizers, valgrind and fuzzing.
# Extra arguments go to both pytest stages (e.g. tools/test.sh -k omc).
#
# OpenModelica: omc 1.26.9 is installed into build/openmodelica from ../shared/tools/openmodelica
# when that folder is beside the clone; otherwise an omc on PATH or in $OPENMODELICAHOME/bin is
# used.  Without any, the OpenModelica tests skip and say so, unless PYCTRL_REQUIRE_OPENMODELICA=1
# (set by .ci/run), which makes that a failure.
#
# Each pytest stage writes a JUnit report to build/test-reports/ (.ci/run checks that tests ran).
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
reports="$PYCTRL_ROOT/build/test-reports"
mkdir -p "$reports"
rm -f "$reports"/*.xml

# pytest exits with 5 when its selection is empty.  With the caller's own selection (-k ...)
# one stage may well have nothing to run; without one, an empty stage is a failure.
user_selection=$#
run_pytest() {
  local rc=0
  "$VENV/bin/python" -m pytest "$@" || rc=$?
  if [ "$rc" = 5 ] && [ "$user_selection" -gt 0 ]; then
    say "(nothing selected in this stage)"
    return 0
  fi
  return "$rc"
}

# omc, before any pytest: tests outside the OpenModelica stage may need it as well.
omc_installer="$(dirname "$PYCTRL_ROOT")/shared/tools/openmodelica/install.sh"
if [ -f "$omc_installer" ]; then
  say "installing OpenModelica (omc) into $PYCTRL_ROOT/build/openmodelica"
  # The prefix must be absolute: install.sh checks omc from a temporary folder.
  omc_prefix=$(bash "$omc_installer" "$PYCTRL_ROOT/build/openmodelica")
  export PATH="$omc_prefix/bin:$PATH"
  export OPENMODELICALIBRARY="$omc_prefix/lib/omlibrary"
elif command -v omc >/dev/null; then
  say "OpenModelica: using $(command -v omc)"
elif [ -n "${OPENMODELICAHOME:-}" ] && [ -x "$OPENMODELICAHOME/bin/omc" ]; then
  say "OpenModelica: using $OPENMODELICAHOME/bin/omc"
  export PATH="$OPENMODELICAHOME/bin:$PATH"
  if [ -z "${OPENMODELICALIBRARY:-}" ] && [ -d "$OPENMODELICAHOME/lib/omlibrary" ]; then
    export OPENMODELICALIBRARY="$OPENMODELICAHOME/lib/omlibrary"
  fi
else
  say "OpenModelica: no omc (no $omc_installer, none on PATH or in \$OPENMODELICAHOME/bin): its tests will skip"
fi

cd "$PYCTRL_ROOT/build"
say "ctest"
ctest --output-on-failure --no-tests=error
cd "$PYCTRL_ROOT"
say "pytest"
run_pytest tests -m "not openmodelica" --junitxml="$reports/pytest.xml" "$@"

# PyCtrl compiled and simulated by omc: every example's .mos script, the comparison with
# pyctrl-sim, errors, several controllers, construct-destroy-construct (tests/test_omc.py
# and every test marked openmodelica).
say "OpenModelica stage"
omc_start=$SECONDS
run_pytest tests -m openmodelica --junitxml="$reports/openmodelica.xml" "$@"
say "OpenModelica stage: $((SECONDS - omc_start)) s"

# The checks of issue 3: sanitizers, valgrind, fuzzing.  PYCTRL_QUICK=1 skips them.
if [ "${PYCTRL_QUICK:-0}" != 1 ]; then
  say "AddressSanitizer + UndefinedBehaviorSanitizer build and ctest"
  bash "$PYCTRL_ROOT/tools/sanitize.sh"
  say "valgrind memcheck"
  bash "$PYCTRL_ROOT/tools/valgrind.sh"
  say "fuzzing (${FUZZ_SECONDS:-60} s)"
  FUZZ_SECONDS=${FUZZ_SECONDS:-60} bash "$PYCTRL_ROOT/tools/fuzz.sh"
fi
