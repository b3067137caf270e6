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
# Every stage runs even when one before it failed; the end is one table of the stages with their
# result and duration, and the exit status is 1 if any failed.
set -euo pipefail
trap 'say "set-up failed (above): no test stage ran"' EXIT
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
trap - EXIT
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

# Every stage runs, whatever the ones before it gave (tools/stages.sh): the table at the end says
# how each went, and the exit status is 1 if any failed.
source "$PYCTRL_ROOT/tools/stages.sh"

# omc, before any pytest: tests outside the OpenModelica stage may need it as well.
omc_installer="$(dirname "$PYCTRL_ROOT")/shared/tools/openmodelica/install.sh"
install_omc() {
  # The prefix must be absolute: install.sh checks omc from a temporary folder.
  omc_prefix=$(bash "$omc_installer" "$PYCTRL_ROOT/build/openmodelica")
}
if [ -f "$omc_installer" ]; then
  stage "OpenModelica install (build/openmodelica)" install_omc
  if [ -n "${omc_prefix:-}" ]; then
    export PATH="$omc_prefix/bin:$PATH"
    export OPENMODELICALIBRARY="$omc_prefix/lib/omlibrary"
  fi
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

# fmusim (the FMI standard's reference importer) and the Modelica Buildings library, for
# tests/test_fmusim.py and the Buildings drop-in's tests, from ../shared/tools when it is beside
# the clone; otherwise the tests look for them themselves (PYCTRL_FMUSIM or PATH,
# PYCTRL_BUILDINGS_DIR) and skip with the reason, unless PYCTRL_REQUIRE_FMUSIM=1 or
# PYCTRL_REQUIRE_OPENMODELICA=1 (.ci/run) makes that a failure.
fmusim_installer="$(dirname "$PYCTRL_ROOT")/shared/tools/fmusim/install.sh"
install_fmusim() {
  PYCTRL_FMUSIM="$(bash "$fmusim_installer" "$PYCTRL_ROOT/build/fmusim")/bin/fmusim"
  export PYCTRL_FMUSIM
}
if [ -z "${PYCTRL_FMUSIM:-}" ] && [ -f "$fmusim_installer" ]; then
  stage "fmusim install (build/fmusim)" install_fmusim
fi
buildings_installer="$(dirname "$PYCTRL_ROOT")/shared/tools/buildings/install.sh"
install_buildings() {
  PYCTRL_BUILDINGS_DIR=$(bash "$buildings_installer" "$PYCTRL_ROOT/build/buildings")
  export PYCTRL_BUILDINGS_DIR
}
if [ -z "${PYCTRL_BUILDINGS_DIR:-}" ] && [ -f "$buildings_installer" ]; then
  stage "Modelica Buildings library install (build/buildings)" install_buildings
fi

run_ctest() { (cd "$PYCTRL_ROOT/build" && ctest --output-on-failure --no-tests=error); }
stage "ctest (C tests)" run_ctest
cd "$PYCTRL_ROOT"
stage "pytest (not openmodelica)" run_pytest tests -m "not openmodelica" --junitxml="$reports/pytest.xml" "$@"

# PyCtrl compiled and simulated by omc: every example's .mos script, the comparison with
# pyctrl-sim, errors, several controllers, construct-destroy-construct (tests/test_omc.py
# and every test marked openmodelica).
stage "OpenModelica stage (pytest -m openmodelica)" \
  run_pytest tests -m openmodelica --junitxml="$reports/openmodelica.xml" "$@"

# The checks of issue 3: sanitizers, valgrind, fuzzing.  PYCTRL_QUICK=1 skips them.
if [ "${PYCTRL_QUICK:-0}" != 1 ]; then
  stage "AddressSanitizer + UBSan build and ctest" bash "$PYCTRL_ROOT/tools/sanitize.sh"
  stage "valgrind memcheck" bash "$PYCTRL_ROOT/tools/valgrind.sh"
  stage "fuzzing (${FUZZ_SECONDS:-60} s)" env FUZZ_SECONDS="${FUZZ_SECONDS:-60}" bash "$PYCTRL_ROOT/tools/fuzz.sh"
else
  for s in "AddressSanitizer + UBSan build and ctest" "valgrind memcheck" "fuzzing"; do
    not_run "$s" "PYCTRL_QUICK=1"
  done
fi

stages_finish
