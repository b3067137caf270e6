# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl.neighborhood.feeder: the C backward-forward sweep of the IEEE
34-node LV feeder, through cffi on libpyctrl_sim.

The expected values come from an independent solution written here from the
reference's own data (../shared/reference/neighborhood.md: branch list,
cable R/X, loop impedance 2(R+jX)L/3, PQ injections at unity power factor,
230 V source), solved by damped fixed point on the node equations rather
than by a sweep, so a wrong impedance, topology or current law in the C code
shows up as a mismatch.
"""
import numpy as np
import pytest

from pyctrl.neighborhood.feeder import N_NODES, feeder_solution, feeder_voltages

# The reference's branch list, verbatim.
BRANCHES = """2<-1:48:Al120, 3<-2:16:Al120, 4<-3:16:Al120, 5<-4:40:Al120, 6<-4:32:Al120, 7<-6:16:Al120,
8<-7:16:Al120, 26<-8:16:Al120, 9<-26:16:Al120, 10<-26:16:Al120, 11<-9:16:Al120,
12<-11:16:Al120, 13<-10:32:Al120, 14<-10:32:Al120, 15<-14:16:Al120, 16<-15:32:Al120,
28<-16:32:Al70, 29<-16:32:Al70, 27<-29:16:Al70, 17<-27:32:Al70, 18<-27:32:Al70,
34<-18:16:Al70, 30<-17:16:Al70, 31<-17:32:Al70, 19<-31:48:Al35, 20<-31:48:Al35,
32<-19:16:Al35, 21<-32:32:Al35, 22<-32:32:Al35, 33<-22:16:Al35, 23<-20:16:Al35,
24<-23:16:Al35, 25<-24:16:Al35"""
CABLES = {"Al120": (0.269, 0.071), "Al70": (0.461, 0.072), "Al35": (0.923, 0.074)}  # ohm/km R, X


def _branches():
    out = []
    for item in BRANCHES.replace("\n", " ").split(","):
        link, length, cable = item.strip().split(":")
        child, parent = (int(s) for s in link.split("<-"))
        r, x = CABLES[cable]
        out.append((child, parent, float(length), 2.0 * (r + 1j * x) * float(length) / 3000.0))
    return out


def _reference_solution(p):
    """Node voltages by nodal analysis: Y V = I(V), iterated with a direct
    solve of the bus admittance matrix (node 1 held at 230 V)."""
    n = N_NODES
    y = np.zeros((n, n), dtype=complex)
    for child, parent, _, z in _branches():
        a, b = child - 1, parent - 1
        y[a, a] += 1 / z
        y[b, b] += 1 / z
        y[a, b] -= 1 / z
        y[b, a] -= 1 / z
    v = np.full(n, 230.0 + 0j)
    for _ in range(200):
        i_inj = np.conj(p / v)                       # current injected at each node
        rhs = i_inj[1:] - y[1:, 0] * 230.0
        v_new = np.concatenate([[230.0], np.linalg.solve(y[1:, 1:], rhs)])
        if np.max(np.abs(v_new - v)) < 1e-12:
            break
        v = v_new
    i_branch = {child: (v[parent - 1] - v[child - 1]) / z for child, parent, _, z in _branches()}
    loss = sum(abs(i_branch[c]) ** 2 * z.real for c, _, _, z in _branches())
    return np.abs(v), i_branch, loss


def _path_length(node):
    parent = {c: (p, length) for c, p, length, _ in _branches()}
    total = 0.0
    while node != 1:
        node, length = parent[node][0], total + parent[node][1]
        total = length
    return total


def test_reference_topology_facts():
    # Facts the reference states about its own list (guards the copy above).
    assert sum(length for _, _, length, _ in _branches()) == 824
    assert max(range(2, 35), key=_path_length) == 33 and _path_length(33) == 480
    children = {c for c, _, _, _ in _branches()}
    parents = {p for _, p, _, _ in _branches()}
    assert children == set(range(2, 35))
    assert sorted(children - parents) == [5, 12, 13, 21, 25, 28, 30, 33, 34]


def test_zero_injection_is_230_everywhere():
    sol = feeder_solution(np.zeros(N_NODES))
    assert np.array_equal(sol.voltages, np.full(N_NODES, 230.0))
    assert np.all(sol.currents == 0.0) and sol.loss_w == 0.0


@pytest.mark.parametrize("case", ["export", "consumption", "mixed"])
def test_matches_nodal_analysis(case):
    rng = np.random.default_rng(7)
    p = np.zeros(N_NODES)
    if case == "export":
        p[1:] = rng.uniform(1000.0, 4000.0, N_NODES - 1)
    elif case == "consumption":
        p[1:] = -rng.uniform(200.0, 3000.0, N_NODES - 1)
    else:
        p[1:] = rng.uniform(-3000.0, 4000.0, N_NODES - 1)
    v_ref, i_ref, loss_ref = _reference_solution(p)
    sol = feeder_solution(p)
    np.testing.assert_allclose(sol.voltages, v_ref, rtol=0, atol=1e-6)
    for child, current in i_ref.items():
        assert sol.currents[child - 1] == pytest.approx(abs(current), rel=1e-6, abs=1e-6)
    assert sol.loss_w == pytest.approx(loss_ref, rel=1e-6)
    assert sol.loss_w > 0.0


def test_export_raises_the_far_end_and_more_export_raises_it_more():
    far = 33 - 1
    previous = 230.0
    for kw in (0.5, 1.0, 2.0, 3.0):
        p = np.zeros(N_NODES)
        p[1:] = kw * 1000.0
        v = feeder_voltages(p)
        assert v[far] > previous
        # the voltage rises away from the head along the path to node 33
        path = [33, 22, 32, 19, 31, 17, 27, 29, 16, 15, 14, 10, 26, 8, 7, 6, 4, 3, 2, 1]
        assert all(v[a - 1] > v[b - 1] for a, b in zip(path, path[1:]))
        previous = v[far]
    # consumption lowers it
    assert feeder_voltages(np.r_[0.0, np.full(N_NODES - 1, -2000.0)])[far] < 230.0


def test_losses_are_non_negative_and_grow_with_current():
    rng = np.random.default_rng(3)
    for _ in range(20):
        p = np.r_[0.0, rng.uniform(-4000.0, 4000.0, N_NODES - 1)]
        low, high = feeder_solution(p).loss_w, feeder_solution(2.0 * p).loss_w
        assert 0.0 <= low < high


def test_the_case_study_export_lifts_the_far_end_above_253_v():
    # 33 dwellings each exporting 3.5 kW (a sunny noon): the overvoltage the
    # case study is about.
    v = feeder_voltages(np.r_[0.0, np.full(N_NODES - 1, 3500.0)])
    assert v.max() > 253.0 and v.argmax() + 1 in (25, 33)


def test_bad_input_is_refused_with_the_reason():
    with pytest.raises(ValueError, match="expected 34 injections"):
        feeder_voltages(np.zeros(33))
    p = np.zeros(N_NODES)
    p[5] = np.nan
    with pytest.raises(ValueError, match="node 6"):
        feeder_voltages(p)
    # far more consumption than the cables carry: the sweep reports collapse
    with pytest.raises(RuntimeError, match="voltage collapse|did not converge"):
        feeder_voltages(np.r_[0.0, np.full(N_NODES - 1, -1e6)])
