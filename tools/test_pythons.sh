#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The build and the quick test stage on every supported CPython minor version, each in its own venv.
#
#   bash tools/test_pythons.sh                 # every supported version (pyproject.toml's classifiers)
#   bash tools/test_pythons.sh 3.9 3.13        # only these minor versions
#   bash tools/test_pythons.sh /opt/py/bin/python3.12   # an interpreter given by its path
#   bash tools/test_pythons.sh --list [...]    # only say which interpreter each version would use
#
# A minor version X.Y is looked for as the newest ~/.pyenv/versions/X.Y.*/bin/pythonX.Y (or under
# $PYENV_ROOT), then as pythonX.Y on PATH. For each interpreter, in build/pythons/X.Y/:
#   venv/   a new virtual environment, with pip install '.[test]' (pyctrl built by scikit-build-core)
#   build/  a CMake build of the C parts and their tests against that Python; then ctest
#   then    pytest on the installed pyctrl, the quick selection: -m "not openmodelica and not slow"
#           (tests/conftest.py says which modules are slow; tools/test.sh runs them on the main Python)
#   log.txt everything the steps printed; pytest.xml the JUnit report
# fmusim: $PYCTRL_FMUSIM, on PATH, or installed once into build/fmusim by ../shared/tools/fmusim/install.sh.
# PYCTRL_PYTHONS_JOBS versions run at once (default 2: the machines have 2 cores; each version's
# compiles use one). Extra pytest arguments: PYCTRL_PYTHONS_PYTEST="-x ...".
# A version that is not found counts as failed. Ends with a table version -> result and exits 1
# if any version failed.
set -uo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
OUT="$ROOT/build/pythons"
JOBS=${PYCTRL_PYTHONS_JOBS:-2}
say() { printf '[pythons] %s\n' "$*" >&2; }

# The supported minor versions, from the one place that states them (pyproject.toml).
supported() {
  sed -n 's/^[[:space:]]*"Programming Language :: Python :: \(3\.[0-9][0-9]*\)",\{0,1\}$/\1/p' "$ROOT/pyproject.toml"
}

# find_python X.Y: the interpreter's path on stdout, or nothing.
find_python() {
  local ver=$1 best="" cand
  local pyenv=${PYENV_ROOT:-$HOME/.pyenv}
  # Newest patch release first: sort -V on the version folder names.
  for cand in $(ls -d "$pyenv"/versions/"$ver".* 2>/dev/null | sort -V -r); do
    case "$(basename "$cand")" in
      "$ver".[0-9]|"$ver".[0-9][0-9]) ;;     # X.Y.Z only, not 3.12.1t or 3.13-dev
      *) continue ;;
    esac
    if [ -x "$cand/bin/python$ver" ]; then best="$cand/bin/python$ver"; break; fi
  done
  if [ -z "$best" ] && command -v "python$ver" >/dev/null 2>&1; then
    best=$(command -v "python$ver")
  fi
  [ -n "$best" ] && echo "$best"
}

# with_signals COMMAND...: COMMAND with SIGINT and SIGQUIT at their defaults. A shell started in the
# background by a non-interactive shell has them ignored, bash cannot undo that (trap cannot reset a
# signal ignored on entry), and children inherit it: the Ctrl-C tests would then see no signal.
with_signals() {
  "$PY" -c 'import os, signal, sys
for s in (signal.SIGINT, signal.SIGQUIT):
    signal.signal(s, signal.SIG_DFL)
os.execvp(sys.argv[1], sys.argv[1:])' "$@"
}

# run_one LABEL PYTHON: the whole stage for one interpreter; its status is the last step's.
run_one() {
  local label=$1 py=$2 dir="$OUT/$1" step t0=$SECONDS
  rm -rf "$dir/venv" "$dir/build" "$dir/log.txt" "$dir/pytest.xml" "$dir/result" "$dir/seconds"
  mkdir -p "$dir"
  exec >"$dir/log.txt" 2>&1
  # The caller's tools/devenv.sh variables would point this run at another build of pyctrl.
  unset PYTHONPATH PYCTRL_LIB_DIR PYCTRL_SIM PYCTRL_INCLUDE_DIR PYCTRL_MODELICA_DIR VIRTUAL_ENV
  export CMAKE_BUILD_PARALLEL_LEVEL=1 MAKEFLAGS=-j1 PIP_DISABLE_PIP_VERSION_CHECK=1
  fail() { echo "$1" >"$dir/result"; echo $((SECONDS - t0)) >"$dir/seconds"; echo "[pythons] $label: FAILED at $1"; exit 1; }
  echo "[pythons] $label: $py ($("$py" -c 'import sys; print(sys.version.split()[0])'))"
  step=venv
  "$py" -m venv "$dir/venv" || fail $step
  export PATH="$dir/venv/bin:$PATH"
  step="pip install .[test]"
  echo "[pythons] $label: $step"
  "$dir/venv/bin/python" -m pip install -q "$ROOT[test]" || fail "$step"
  step="cmake build"
  echo "[pythons] $label: $step"
  cmake -S "$ROOT" -B "$dir/build" -DPython_EXECUTABLE="$dir/venv/bin/python" || fail "$step"
  cmake --build "$dir/build" || fail "$step"
  step=ctest
  echo "[pythons] $label: $step"
  PY="$dir/venv/bin/python"
  (cd "$dir/build" && with_signals ctest --output-on-failure --no-tests=error) || fail $step
  step=pytest
  echo "[pythons] $label: $step"
  # From inside $dir, so that pytest's and hypothesis' caches of two versions never meet; the
  # installed pyctrl is the one imported (the source tree's python/ is not on sys.path).
  # shellcheck disable=SC2086  # PYCTRL_PYTHONS_PYTEST is a list of words
  (cd "$dir" && with_signals "$dir/venv/bin/python" -m pytest -p no:cacheprovider --rootdir="$ROOT" "$ROOT/tests" \
      -m "not openmodelica and not slow" --junitxml="$dir/pytest.xml" ${PYCTRL_PYTHONS_PYTEST:-}) \
    || fail $step
  echo passed >"$dir/result"
  echo $((SECONDS - t0)) >"$dir/seconds"
  echo "[pythons] $label: passed in $((SECONDS - t0)) s"
}

# junit_counts PYTHON REPORT: passed/skipped/failed of a JUnit report.
junit_counts() {
  "$1" -c '
import sys
import xml.etree.ElementTree as ET
root = ET.parse(sys.argv[1]).getroot()
suites = [root] if root.tag == "testsuite" else list(root.iter("testsuite"))
n = {k: sum(int(s.get(k, 0)) for s in suites) for k in ("tests", "skipped", "failures", "errors")}
print("%d/%d/%d" % (n["tests"] - n["skipped"] - n["failures"] - n["errors"], n["skipped"], n["failures"] + n["errors"]))
' "$2"
}

# All in one function, read whole before it runs: editing this file during a run cannot derail it.
main() {
  list_only=0
  if [ "${1:-}" = --list ]; then list_only=1; shift; fi
  if [ $# -gt 0 ]; then wanted=("$@"); else mapfile -t wanted < <(supported); fi
  [ "${#wanted[@]}" -gt 0 ] || { say "no versions: none given and no Python classifiers in pyproject.toml"; return 1; }

  labels=()
  declare -A python_of=() result_of=() seconds_of=()
  for w in "${wanted[@]}"; do
    case "$w" in
      */*) py=$w; label=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])' 2>/dev/null) || label=$w ;;
      *) label=$w; py=$(find_python "$w") ;;
    esac
    labels+=("$label")
    python_of[$label]=$py
  done

  if [ "$list_only" = 1 ]; then   # --list: each version and the interpreter it would use, nothing run
    for label in "${labels[@]}"; do printf '%s %s\n' "$label" "${python_of[$label]:-not-found}"; done
    return 0
  fi

  mkdir -p "$OUT"
  start=$SECONDS
  # fmusim (tests/test_fmusim.py) once, before the versions run side by side: two of its installers
  # unpacking into build/fmusim at once would race.
  if [ -z "${PYCTRL_FMUSIM:-}" ] && ! command -v fmusim >/dev/null 2>&1; then
    installer="$(dirname "$ROOT")/shared/tools/fmusim/install.sh"
    if [ -f "$installer" ] && prefix=$(bash "$installer" "$ROOT/build/fmusim"); then
      export PYCTRL_FMUSIM="$prefix/bin/fmusim"
    fi
  fi
  declare -A pid_of=()
  running=0
  for label in "${labels[@]}"; do
    py=${python_of[$label]}
    if [ -z "$py" ] || [ ! -x "$py" ]; then
      result_of[$label]="not found"; seconds_of[$label]=0
      say "$label: no interpreter found (~/.pyenv/versions/$label.*, python$label on PATH)"
      continue
    fi
    while [ "$running" -ge "$JOBS" ]; do wait -n; running=$((running - 1)); done
    say "$label: $py -> $OUT/$label/log.txt"
    (run_one "$label" "$py") &
    pid_of[$label]=$!
    running=$((running + 1))
  done

  failed=0
  for label in "${labels[@]}"; do
    [ -n "${pid_of[$label]:-}" ] || { failed=1; continue; }
    wait "${pid_of[$label]}" 2>/dev/null
    r=$(cat "$OUT/$label/result" 2>/dev/null || echo "died")
    [ "$r" = passed ] || { r="FAILED: $r"; failed=1; }
    result_of[$label]=$r
    seconds_of[$label]=$(cat "$OUT/$label/seconds" 2>/dev/null || echo "?")
  done

  # The table: each version's interpreter, result, wall time and its pytest counts (JUnit report).
  printf '\n%-8s %-20s %-30s %7s  %s\n' version python result seconds "pytest passed/skipped/failed" >&2
  for label in "${labels[@]}"; do
    counts=-
    if [ -f "$OUT/$label/pytest.xml" ]; then
      counts=$(junit_counts "${python_of[$label]}" "$OUT/$label/pytest.xml") || counts="unreadable"
    fi
    full=$("${python_of[$label]:-false}" -c 'import sys; print(sys.version.split()[0])' 2>/dev/null || echo -)
    printf '%-8s %-20s %-30s %7s  %s\n' "$label" "$full" "${result_of[$label]}" "${seconds_of[$label]}" "$counts" >&2
  done
  say "total: $((SECONDS - start)) s wall for ${#labels[@]} versions, $JOBS at a time"
  return "$failed"
}

main "$@"
exit $?
