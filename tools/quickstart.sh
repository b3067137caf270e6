#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: install and build pyctrl, then run the paper's case study —
# every DHW control strategy (reference, Clock_DHW, VGrid_var, MPC12, MPC24)
# on the 33-dwelling neighbourhood in the winter and summer periods — and
# place them in the loss-benefit space, for ONE occupant seed (seed 0) and the MPCs at
# k = 0 and 8 only (k = 2, 4, 6 lie between; with the upper bound not binding they are the same
# run), so that the main job stays under 5 minutes on 2 cores.  The statistics over seeds (means with 95 %
# intervals, the paper's claims on paired differences) need several seeds:
#   pyctrl neighborhood sweep --seeds 0-9 --output DIR     (or bench/seed_sweep.py)
#
#   bash tools/quickstart.sh [OUTPUT_DIR]          (default out/)
#   PYCTRL_WEATHER=/path/uccle.mos bash tools/quickstart.sh   (real weather; default: synthetic)
#
# Output: OUT/case_study/summary.md, summary.csv, loss_benefit_winter.png,
# loss_benefit_summer.png, neighbourhood_day.png, one folder per run; and the
# HysteresisRoom week of the core demo in OUT/hysteresis_room*.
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

weather=()
if [ -n "${PYCTRL_WEATHER:-}" ]; then weather=(--weather "$PYCTRL_WEATHER"); fi
say "case study: every strategy, both periods, seed 0 only, MPC k = 0 and 8 (${PYCTRL_WEATHER:-synthetic weather})"
pyctrl neighborhood sweep --seed 0 --ks 0,8 --output "$out/case_study" "${weather[@]}"
pyctrl neighborhood plot-day "$out/case_study/winter/Reference" --output "$out/case_study/neighbourhood_day.png"
echo
cat "$out/case_study/summary.md"
echo
say "results in $out/case_study (summary.md, loss_benefit_winter.png, loss_benefit_summer.png)"
say "one seed only: for means and 95 % intervals over seeds, and the paper's claims tested, run"
say "  pyctrl neighborhood sweep --seeds 0-9 --output DIR   (DIR/stats.md)"
