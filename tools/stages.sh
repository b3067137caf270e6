# SPDX-License-Identifier: BSD-3-Clause
# Stages that all run whatever the others gave, and one table at the end (sourced by tools/test.sh):
#
#   source tools/stages.sh
#   stage "ctest (C tests)" ctest --output-on-failure   # runs it, notes passed/FAILED and the time
#   not_run "valgrind memcheck" "PYCTRL_QUICK=1"          # a row for a stage left out, and why
#   stages_finish                                        # prints the table; exit 1 if any failed
#
# A stage's command runs with 'set -e' suspended (it is the left side of ||), so a function given
# as a stage must return its status itself (chain with && or return it).
stage_names=() stage_results=() stage_times=()
failed_stages=0
_stage_say() { printf '\033[1m[pyctrl]\033[0m %s\n' "$*" >&2; }

stage() {   # stage NAME COMMAND...
  local name=$1 rc=0 t0=$SECONDS
  shift
  _stage_say "stage: $name"
  "$@" || rc=$?
  stage_names+=("$name")
  stage_times+=("$((SECONDS - t0))")
  if [ "$rc" = 0 ]; then
    stage_results+=("passed")
  else
    stage_results+=("FAILED (exit $rc)")
    failed_stages=$((failed_stages + 1))
    _stage_say "stage $name FAILED (exit $rc); the other stages still run"
  fi
  return 0
}

not_run() {   # not_run NAME WHY
  stage_names+=("$1")
  stage_results+=("not run: $2")
  stage_times+=("-")
}

stages_finish() {
  local i t
  echo
  printf '%-44s %-26s %s\n' "stage" "result" "time"
  for i in "${!stage_names[@]}"; do
    t=${stage_times[$i]}
    [ "$t" = - ] || t=$(printf '%d:%02d' $((t / 60)) $((t % 60)))
    printf '%-44s %-26s %s\n' "${stage_names[$i]}" "${stage_results[$i]}" "$t"
  done
  echo
  if [ "$failed_stages" -gt 0 ]; then
    _stage_say "$failed_stages of ${#stage_names[@]} stage(s) FAILED"
    exit 1
  fi
  _stage_say "every stage that ran passed"
}
