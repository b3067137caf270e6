#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# Runs the atheris fuzz harnesses of tests/fuzz/ for a bounded time each:
#   fuzz_targets.py  target + settings parsing through pyctrl_new (C and Python)
#   fuzz_outputs.py  output conversion: the C fast paths and _embed.coerce
# FUZZ_SECONDS (default 60) is the total, split evenly.  Fails if a harness
# crashes or finds an input that breaks a property; the input is kept in
# $FUZZ_ARTIFACTS (default build/fuzz/) to reproduce with
#   python tests/fuzz/<harness>.py <file>
# Needs atheris in the venv (pip install atheris) and a build of libpyctrl:
# PYCTRL_LIB_DIR if set, else build/ (tools/setup.sh), else the installed one.
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
VENV=${PYCTRL_VENV:-$ROOT/.venv}
TOTAL=${FUZZ_SECONDS:-60}
ARTIFACTS=${FUZZ_ARTIFACTS:-$ROOT/build/fuzz}
HARNESSES=(fuzz_targets fuzz_outputs)
say() { printf '\033[1m[fuzz]\033[0m %s\n' "$*" >&2; }

"$VENV/bin/python" -c 'import atheris' 2>/dev/null ||
  { echo "fuzz.sh: atheris is not installed in $VENV (pip install atheris)" >&2; exit 2; }
if [ -z "${PYCTRL_LIB_DIR:-}" ] && [ -f "$ROOT/build/csrc/lib/libpyctrl.so" ]; then
  export PYCTRL_LIB_DIR=$ROOT/build/csrc/lib:$ROOT/build/csrc/sim
fi
export PYTHONPATH="$ROOT/python:$ROOT/tests/fixtures${PYTHONPATH:+:$PYTHONPATH}"
per=$((TOTAL / ${#HARNESSES[@]}))
[ "$per" -ge 1 ] || per=1
mkdir -p "$ARTIFACTS"
WORK=$(mktemp -d "${TMPDIR:-/tmp}/pyctrl-fuzz.XXXXXX")
trap 'rm -rf "$WORK"' EXIT

status=0
for h in "${HARNESSES[@]}"; do
  say "$h for ${per} s"
  mkdir -p "$WORK/$h-corpus"
  # The controllers print and their close() errors go to stderr: keep the
  # log out of the way and show its end only if the harness failed.
  # -timeout: an input taking 10 s is a hang (the harnesses never sleep).
  if (cd "$WORK" && "$VENV/bin/python" "$ROOT/tests/fuzz/$h.py" -max_total_time="$per" -timeout=10 \
        -rss_limit_mb=2048 -artifact_prefix="$ARTIFACTS/$h-" "$WORK/$h-corpus") >"$WORK/$h.log" 2>&1; then
    grep -E "^Done [0-9]+ runs" "$WORK/$h.log" | sed "s/^/  $h: /" >&2 || true
  else
    status=1
    echo "fuzz.sh: $h failed; its input is in $ARTIFACTS/. End of its log:" >&2
    grep -v -E "^#[0-9]+|^INFO:" "$WORK/$h.log" | tail -40 >&2
  fi
done
[ "$status" -eq 0 ] && say "no crash"
exit "$status"
