# SPDX-License-Identifier: BSD-3-Clause
"""Perfect predictions for the MPC, read from a neighbourhood scenario directory.

The scenario directory (DIR/scenario.json and DIR/profiles.bin or profiles.csv, one row per
60 s, values held over [time, time + 60)) is written once by ``pyctrl
neighborhood scenario``; the plant reads the same files, so the MPC's
predictions are exact.  The MPC needs, per 15-minute step i of its horizon,
the mean outdoor temperature, the total household power P_occ,i and the total
available PV power P_PV,i of the neighbourhood (equations (4) and (9)).  The
draw variant of MarketMPC (not in the paper) also reads the heat of the DHW
draws, :meth:`Predictions.draws`: the scenario's ``dhw`` columns (l/min of
water at T_MIX = 45 degC) as heat above the cold water, W.

Block means come from cumulative sums, so a horizon costs a few vector
operations whatever N.  Beyond the end of the scenario the last row is held.
:func:`write_scenario` writes a directory in the same format, for tests and
benchmarks that run without the generator.
"""
import json
from pathlib import Path

import numpy as np

from .. import _profiles
from ..errors import SettingsError

STEP = 60.0
#: degC, the plant's default mixing-valve and cold-water temperatures (csrc/models/neighborhood):
#: a draw of 1 l/min at T_MIX takes (T_MIX - T_COLD) * 4186 / 60 W of heat from its tank.
T_MIX = 45.0
T_COLD = 10.0
DRAW_W_PER_LPM = (T_MIX - T_COLD) * 4186.0 / 60.0


class Predictions:
    """The neighbourhood totals of a scenario, as block means over MPC steps.

    Parameters
    ----------
    scenario : path
        The scenario directory.
    period : float
        The MPC step, s (a multiple of the scenario's 60 s step).
    horizon : int
        The largest N that :meth:`horizon` will be asked for.
    """

    def __init__(self, scenario, period=900.0, horizon=96):
        d = Path(scenario)
        meta_path = d / "scenario.json"
        if not meta_path.is_file() or not any((d / f).is_file() for f in (_profiles.BIN, _profiles.CSV)):
            missing = "scenario.json" if not meta_path.is_file() else f"{_profiles.BIN} or {_profiles.CSV}"
            raise SettingsError(f"scenario directory {str(d)!r} has no {missing} "
                                "(write one with 'pyctrl neighborhood scenario')")
        csv_path = d / (_profiles.BIN if (d / _profiles.BIN).is_file() else _profiles.CSV)
        try:
            meta = json.loads(meta_path.read_text())
        except ValueError as e:
            raise SettingsError(f"{meta_path}: not valid JSON ({e})") from None
        self.meta = meta
        step = float(meta.get("step", STEP))
        self.n_dwellings = int(meta["n_dwellings"])
        self.start = float(meta["start"])
        self.stop = float(meta["stop"])
        per = period / step
        if abs(per - round(per)) > 1e-9 or per < 1:
            raise SettingsError(f"MPC period {period} s is not a multiple of the scenario step {step} s")
        self.per = int(round(per))
        self.step = step
        try:
            header = _profiles.names(d)
        except ValueError as e:
            raise SettingsError(str(e)) from None
        col = {name: i for i, name in enumerate(header)}
        n = self.n_dwellings
        want = ["time", "T_out"] + [f"P_load[{k}]" for k in range(1, n + 1)] + \
               [f"P_pv_avail[{k}]" for k in range(1, n + 1)]
        missing = [w for w in want if w not in col]
        if missing:
            raise SettingsError(f"{csv_path}: missing column(s) {', '.join(missing[:5])}")
        draw_cols = [f"dhw[{k}]" for k in range(1, n + 1)]
        self.has_draws = all(w in col for w in draw_cols)
        if self.has_draws:
            want += draw_cols
        data = _profiles.read(d, columns=want)[1]
        self.time = data[:, 0]
        if len(self.time) == 0 or self.time[0] != self.start:
            raise SettingsError(f"{csv_path}: first row must be at start={self.start} s")
        T_out = data[:, 1]
        P_occ = data[:, 2:2 + n].sum(axis=1)
        P_pv = data[:, 2 + n:2 + 2 * n].sum(axis=1)
        # Pad with the last row so any horizon started before stop is covered.
        pad = self.per * (horizon + 1)
        draws = (data[:, 2 + 2 * n:2 + 3 * n].sum(axis=1) * DRAW_W_PER_LPM if self.has_draws
                 else np.zeros(len(T_out)))
        series = np.vstack([T_out, P_occ, P_pv, draws])
        series = np.concatenate([series, np.repeat(series[:, -1:], pad, axis=1)], axis=1)
        self._cs = np.concatenate([np.zeros((4, 1)), np.cumsum(series, axis=1)], axis=1)
        self._rows = series.shape[1]
        self._offsets = {}

    def horizon(self, t, N):
        """(T_out, P_occ, P_pv) means over the N steps from ``t``, each an array of N floats.

        The 60 s row holding ``t`` starts the first step (t is a sample time
        of the plant, so it falls on a row).
        """
        means = self._means(t, N)
        return means[0], means[1], means[2]

    def draws(self, t, N):
        """The heat of the DHW draws of all dwellings, W, as means over the N steps from ``t``
        (zeros if the scenario has no ``dhw`` columns)."""
        return self._means(t, N)[3]

    def _means(self, t, N):
        i0 = int(np.floor((t - self.start) / self.step + 1e-9))
        i0 = min(max(i0, 0), len(self.time) - 1)
        off = self._offsets.get(N)
        if off is None:
            off = self._offsets[N] = self.per * np.arange(N + 1)
        idx = i0 + off
        if idx[-1] >= self._rows + 1:
            raise ValueError(f"Predictions: horizon N={N} exceeds the one they were built for")
        s = self._cs[:, idx]
        return (s[:, 1:] - s[:, :-1]) / self.per


def write_scenario(directory, start, T_out, P_load, P_pv_avail, *, step=60.0, period="synthetic",
                   seed=0, extra=None, dhw=None):
    """Write a scenario directory (scenario.json, profiles.csv) from arrays.

    ``T_out`` has one value per row; ``P_load`` and ``P_pv_avail`` are
    (rows, n_dwellings).  Columns this helper is not given (irradiance,
    dhw, T_set, Q_int) are written as zeros, so the files follow the full
    format.  Returns the directory as a Path.
    """
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    T_out = np.asarray(T_out, float)
    P_load = np.asarray(P_load, float)
    P_pv_avail = np.asarray(P_pv_avail, float)
    rows, n = P_load.shape
    time = start + step * np.arange(rows)
    zeros = np.zeros((rows, n))
    cols = [("time", time[:, None]), ("T_out", T_out[:, None]), ("I_sol_s", np.zeros((rows, 1))),
            ("P_pv_avail", P_pv_avail), ("P_load", P_load),
            ("dhw", zeros if dhw is None else np.asarray(dhw, float)), ("T_set", zeros + 20.0),
            ("Q_int", zeros)]
    header, blocks = [], []
    for name, block in cols:
        header += [name] if block.shape[1] == 1 and name in ("time", "T_out", "I_sol_s") else \
            [f"{name}[{k}]" for k in range(1, n + 1)]
        blocks.append(block)
    table = np.hstack(blocks)
    from .._atomic import replacing, write_text

    with replacing(d / "profiles.csv", "w") as f:
        f.write(",".join(header) + "\n")
        for row in table:
            f.write(",".join(repr(float(v)) for v in row) + "\n")
    meta = {"format": 1, "period": period, "start": float(start), "stop": float(start + step * rows),
            "step": float(step), "n_dwellings": n, "seed": seed, "weather": "synthetic",
            "latitude": 50.8, "longitude": 4.36}
    meta.update(extra or {})
    write_text(d / "scenario.json", json.dumps(meta, indent=1))
    return d
