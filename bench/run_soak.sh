#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The long soaks of libpyctrl (issue #3), whose figures README reports:
#   10^7 exchanges on one handle, 10^6 over 100 handles, 10^4 create/free cycles.
# Prints one JSON line per soak (bench/soak.c: resident memory after warm-up,
# its maximum and growth, microseconds per call); exits 1 if a call failed or
# memory grew by more than 1 MiB after warm-up.
# Usage: bench/run_soak.sh [BUILD_DIR]   (default build/, made by tools/setup.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=$(cd "${1:-${PYCTRL_BUILD:-$ROOT/build}}" && pwd)
SOAK=$BUILD/bench/bench_soak
[ -x "$SOAK" ] || { echo "run_soak.sh: $SOAK not built; run tools/setup.sh" >&2; exit 2; }
export PYTHONPATH="$ROOT/python${PYTHONPATH:+:$PYTHONPATH}"
status=0
for run in "one 10000000" "many 1000000" "cycles 10000"; do
  # shellcheck disable=SC2086
  "$SOAK" $run --limit-kib 1024 || status=1
done
exit "$status"
