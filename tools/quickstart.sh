#!/usr/bin/env bash
# SPDX-License-Identifier: BSD-3-Clause
# The main job: install and build pyctrl, then simulate one week of the
# HysteresisRoom with the Python hysteresis controller through libpyctrl
# (and with the C one, for comparison), and show the result.
# Output: out/hysteresis_room_python.csv, out/hysteresis_room_native.csv,
#         out/hysteresis_room.mat, out/hysteresis_room.png
set -euo pipefail
source "$(dirname "${BASH_SOURCE[0]}")/setup.sh"
out=${1:-$PYCTRL_ROOT/out}
mkdir -p "$out"
common=(room --period 900 --stop-time 604800)
say "simulating one week, Python controller pyctrl.controllers:Hysteresis"
pyctrl-sim "${common[@]}" --controller pyctrl.controllers:Hysteresis \
  --settings '{"low": 20, "high": 21}' --output "$out/hysteresis_room_python.csv"
pyctrl-sim "${common[@]}" --controller pyctrl.controllers:Hysteresis \
  --settings '{"low": 20, "high": 21}' --output "$out/hysteresis_room.mat"
say "simulating one week, C controller native:hysteresis"
pyctrl-sim "${common[@]}" --controller native:hysteresis \
  --settings '{"low": 20, "high": 21}' --output "$out/hysteresis_room_native.csv"
"$VENV/bin/python" "$PYCTRL_ROOT/tools/show_result.py" "$out/hysteresis_room_python.csv" \
  "$out/hysteresis_room_native.csv" --plot "$out/hysteresis_room.png"
