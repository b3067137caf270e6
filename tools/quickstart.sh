#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: install and build pyctrl, then run the paper's case study —
# every DHW control strategy (reference, Clock_DHW, VGrid_var, MPC12, MPC24)
# on the 33-dwelling neighbourhood, on the real Uccle TMYx weather shipped with pyctrl, in both
# window sets: the paper's dates (winter, summer) and the windows chosen by over-production
# (peak-spring, peak-summer: `pyctrl neighborhood windows --weather uccle`) — and place them in the
# loss-benefit space, for ONE occupant seed (seed 0), the rules at dT = 2, 6 and 10 K and the MPCs at
# k = 0 and 8 only (the other values lie between), 44 runs, so that it stays near 5 minutes on 2 cores.  The statistics over seeds
# (means with 95 % intervals, the paper's claims on paired differences) need several seeds:
#   pyctrl neighborhood sweep --seeds 0-9 --weather uccle --periods winter,summer,peak-spring,peak-summer --output DIR
#
#   bash tools/quickstart.sh [OUTPUT_DIR]               (default out/)
#   PYCTRL_WEATHER=synthetic bash tools/quickstart.sh    (the seeded synthetic year; or any EPW/.mos file)
#   PYCTRL_PERIODS=winter,summer bash tools/quickstart.sh (one window set only)
#
# Output: OUT/case_study/summary.md, summary.csv, loss_benefit_<period>.png per window,
# neighbourhood_day.png, one folder per run; and the HysteresisRoom week of the core demo in
# OUT/hysteresis_room*.
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
out=${1:-$PYCTRL_ROOT/out}
mkdir -p "$out"

say "core demo: one week of PyCtrl.Examples.HysteresisRoom, Python and C hysteresis"
common=(room --period 900 --stop-time 604800 --settings '{"low": 20, "high": 21}')
pyctrl-sim "${common[@]}" --controller pyctrl.controllers:Hysteresis --output "$out/hysteresis_room_python.csv"
pyctrl-sim "${common[@]}" --controller pyctrl.controllers:Hysteresis --output "$out/hysteresis_room.mat"
pyctrl-sim "${common[@]}" --controller native:hysteresis --output "$out/hysteresis_room_native.csv"
"$VENV/bin/python" "$PYCTRL_ROOT/tools/show_result.py" "$out/hysteresis_room_python.csv" \
  "$out/hysteresis_room_native.csv" --plot "$out/hysteresis_room.png"

weather=${PYCTRL_WEATHER:-uccle}
periods=${PYCTRL_PERIODS:-winter,summer,peak-spring,peak-summer}
say "case study: every strategy family in $periods, seed 0 only, rules at dT = 2, 6, 10 K, MPC k = 0 and 8, weather $weather"
pyctrl neighborhood sweep --seed 0 --delta-ts 2,6,10 --ks 0,8 --periods "$periods" --weather "$weather" \
  --output "$out/case_study"
# The day plot shows the day of the highest feeder voltage (plot-day's default: where inverters
# trip) of the reference's run in the spring window chosen by over-production, else in the first
# window run.
day_run=$(ls -d "$out"/case_study/peak-spring*/Reference 2>/dev/null | head -n 1)
if [ -z "$day_run" ]; then
  day_run=$(ls -d "$out"/case_study/*/Reference 2>/dev/null | head -n 1)
fi
pyctrl neighborhood plot-day "$day_run" --output "$out/case_study/neighbourhood_day.png"
echo
cat "$out/case_study/summary.md"
echo
say "results in $out/case_study (summary.md, loss_benefit_<window>.png, neighbourhood_day.png from $day_run)"
say "one seed only: for means and 95 % intervals over seeds, and the paper's claims tested, run"
say "  pyctrl neighborhood sweep --seeds 0-9 --weather $weather --periods $periods --output DIR   (DIR/stats.md)"
