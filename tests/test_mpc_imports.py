# SPDX-License-Identifier: BSD-3-Clause
"""What an MPC run's process pays before its first exchange, and that the code written out to
avoid it computes what the library it replaces does."""
import json
import subprocess
import sys

import numpy as np
import pytest

from pyctrl.mpc.qp import _first_order


def test_market_mpc_does_not_import_scipy_signal_or_optimize():
    # Each MPC run is a process of its own; these two cost it about 0.8 s of CPU and neither is
    # needed to run the controller (the LM fit imports scipy.optimize when it fits).
    code = ("import sys, json; import pyctrl.controllers.market_mpc; "
            "print(json.dumps([m for m in ('scipy.signal', 'scipy.optimize') if m in sys.modules]))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout.strip().splitlines()[-1]) == []


def test_first_order_filter_is_lfilter_to_the_last_bit():
    from scipy.signal import lfilter

    rng = np.random.default_rng(7)
    for _ in range(2000):
        a = -10 ** rng.uniform(-6, -1)
        theta0 = rng.uniform(20.0, 70.0)
        x = rng.normal(0.0, 1.0, int(rng.integers(1, 200))) * 10 ** rng.uniform(-3, 1)
        want, _ = lfilter([1.0], [1.0, -(1.0 + a)], x, zi=[(1.0 + a) * theta0])
        got = _first_order(x, 1.0 + a, theta0)
        assert np.array_equal(got, want), (a, theta0, len(x))


def test_identification_still_fits_after_the_lazy_import():
    from pyctrl.mpc import AggregatedModel, identify

    m = AggregatedModel(-0.004, 2.0e-5)
    rng = np.random.default_rng(3)
    n = 300
    theta_out = rng.uniform(0.0, 10.0, n)
    u = rng.uniform(0.0, 40e3, n)
    theta = m.simulate(55.0, theta_out, u)
    fit = identify(theta, theta_out, u, kind="one_step")
    assert fit.a == pytest.approx(m.a, rel=1e-6) and fit.c == pytest.approx(m.c, rel=1e-6)
