#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# valgrind memcheck on libpyctrl in a C host:
#   1. pyctrl-sim: the room model, Python hysteresis, one day at 900 s;
#   2. bench_soak cycles 200: 200 create/exchange/free cycles of a handle;
#   3. tests/c/test_faulty: every faulty controller, and threads, if built.
# Python runs with PYTHONMALLOC=malloc so that memcheck sees every object.
# Python's own start-up/import allocations and its known memcheck noise are
# suppressed by tools/valgrind-python.supp.  Fails if a "definitely lost"
# block, or a memory error, has a frame in libpyctrl, libpyctrl_sim or the
# host program itself; the other findings are counted and shown.
#
# Usage: tools/valgrind.sh [BUILD_DIR]   (default build/, made by tools/setup.sh)
set -euo pipefail
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
BUILD=$(cd "${1:-${PYCTRL_BUILD:-$ROOT/build}}" && pwd)
VENV=${PYCTRL_VENV:-$ROOT/.venv}
SUPP=$ROOT/tools/valgrind-python.supp
WORK=$(mktemp -d "${TMPDIR:-/tmp}/pyctrl-valgrind.XXXXXX")
trap 'rm -rf "$WORK"' EXIT
say() { printf '\033[1m[valgrind]\033[0m %s\n' "$*" >&2; }

command -v valgrind >/dev/null || { echo "valgrind.sh: valgrind is not installed (apt-get install valgrind)" >&2; exit 2; }
SIM=$BUILD/csrc/sim/pyctrl-sim
SOAK=$BUILD/bench/bench_soak
for f in "$SIM" "$SOAK"; do
  [ -x "$f" ] || { echo "valgrind.sh: $f not built; run tools/setup.sh (or cmake --build $BUILD)" >&2; exit 2; }
done

export PYTHONMALLOC=malloc
# The build tree is used with the source tree's pyctrl package.
export PYTHONPATH="$ROOT/python:$ROOT/tests/fixtures${PYTHONPATH:+:$PYTHONPATH}"
VG=(valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite --errors-for-leak-kinds=definite
    --num-callers=50 --suppressions="$SUPP" --error-limit=no --fullpath-after=)

# check LOG NAME: the verdict on one valgrind log.
check() {
  "$VENV/bin/python" - "$1" "$2" <<'EOF'
import re, sys
log, name = sys.argv[1], sys.argv[2]
# Our frames: by object without debug info, by full source path with it
# (--fullpath-after=), or by the public/internal pyctrl_ function names.
ours = re.compile(r"libpyctrl(_sim)?\.so|\(in [^)]*/(pyctrl-sim|bench_soak|test_\w+)\)|/csrc/(lib|sim|models)/"
                  r"|/bench/soak\.c|: pyctrl_\w+ \(")
# Frames to look through for the caller: libc string/memory functions and
# valgrind's replacements of them, the loader.
plumbing = re.compile(r": _*(mem|str|wcs)\w* \(|vg_replace|vgpreload|/libc\.so|ld-linux")
records, cur = [], None
for line in open(log, errors="replace"):
    body = re.sub(r"^==\d+== ?", "", line.rstrip("\n"))
    if not body:
        if cur:
            records.append(cur)
        cur = None
        continue
    if cur is None:
        cur = [body]
    else:
        cur.append(body)
if cur:
    records.append(cur)
bad, definite, errors = [], 0, 0
for rec in records:
    head = rec[0]
    frames = [l for l in rec[1:] if re.match(r"\s*(at|by) 0x", l)]
    if not frames:
        continue
    if "definitely lost" in head:
        definite += 1
        if any(ours.search(f) for f in frames):
            bad.append(rec)
    elif "lost in loss record" not in head:
        errors += 1
        first = next((f for f in frames if not plumbing.search(f)), "")
        if ours.search(first):
            bad.append(rec)
summary = [l for rec in records for l in rec if "ERROR SUMMARY" in l or "definitely lost:" in l]
print(f"{name}: {definite} definitely-lost records, {errors} other unsuppressed error records; "
      f"{len(bad)} with a pyctrl frame", file=sys.stderr)
for l in summary:
    print(f"  {l.strip()}", file=sys.stderr)
for rec in bad:
    print("\n".join("  | " + l for l in rec), file=sys.stderr)
sys.exit(1 if bad else 0)
EOF
}

status=0
cd "$WORK"
say "pyctrl-sim room, Python hysteresis, one day at 900 s"
rc=0
"${VG[@]}" --log-file="$WORK/sim.log" "$SIM" room --controller hysteresis --settings '{"low": 20, "high": 21}' \
  --period 900 --stop-time 86400 --output "$WORK/room.csv" || rc=$?
rows=$(($(wc -l <"$WORK/room.csv") - 1))
if [ "$rc" -ne 0 ] || [ "$rows" -ne 97 ]; then
  echo "valgrind.sh: pyctrl-sim exited $rc with $rows rows (expected 0 and 97)" >&2
  tail -40 "$WORK/sim.log" >&2
  status=1
fi
check "$WORK/sim.log" "pyctrl-sim" || status=1

say "bench_soak cycles 200"
rc=0
"${VG[@]}" --log-file="$WORK/soak.log" "$SOAK" cycles 200 --limit-kib 1048576 >"$WORK/soak.json" || rc=$?
if [ "$rc" -ne 0 ] || ! grep -q '"failed": 0' "$WORK/soak.json"; then
  echo "valgrind.sh: bench_soak exited $rc: $(cat "$WORK/soak.json")" >&2
  tail -40 "$WORK/soak.log" >&2
  status=1
fi
check "$WORK/soak.log" "bench_soak cycles 200" || status=1

FAULTY=$BUILD/tests/c/test_faulty
if [ -x "$FAULTY" ]; then
  # The error paths (exceptions in __init__/exchange/close, GIL held) are
  # where a missed Py_DECREF or free would hide.
  say "test_faulty (faulty controllers, threads)"
  rc=0
  PYCTRL_TEST_NO_TIMING=1 "${VG[@]}" --log-file="$WORK/faulty.log" "$FAULTY" >"$WORK/faulty.out" 2>&1 || rc=$?
  if [ "$rc" -ne 0 ]; then
    echo "valgrind.sh: test_faulty failed under valgrind ($rc):" >&2
    grep -A3 "CHECK" "$WORK/faulty.out" | head -40 >&2
    status=1
  fi
  check "$WORK/faulty.log" "test_faulty" || status=1
fi

if [ "$status" -eq 0 ]; then say "no definite leak and no memory error in pyctrl code"; fi
exit "$status"
