"""Tests for suspension_helpers.objectives (GA-LQR and GA-CB, paper sections 4.1-4.3).

The oracles are written here, not read from the package:

* Table 2 typed from the paper; the equations of motion typed from eq. (2.1) (quarter car) and
  from the corner form of eq. (2.9) (full car, body corner displacements of eq. 2.12) with the
  PID force of docs/decisions.md §4, ``Fa = -(Kp s + Ki int(s) + Kd s')``, s = Zs - Zu, acting +Fa
  on the body corner and -Fa on the wheel;
* the paper's frequency formulas of section 4.2 (and the pitch/roll estimates documented in
  ``metrics``) typed here;
* the LQR weights of the objectives' docstring (Bryson's rule on the CB limits) typed here;
* for the LQR cost, ``scipy.integrate.solve_ivp(method="Radau")`` on the same piecewise-linear
  road and a Simpson quadrature of the dense output.

The equations of motion and the integrator are the shared oracles of ``tests/oracles.py``.

For the CB constraints the package's exact simulation supplies only the *states* at the samples
(``simulate``); every constrained quantity (accelerations, jerk, travel, tyre deflection, wheel
displacement, actuator force) is recomputed from those states with the hand-typed equations of
motion, and each threshold is then moved just above / just below the measured value.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.integrate import simpson, solve_ivp
from scipy.optimize import brentq

from oracles import CORNERS, FC, QC, fc_eom, integrate, qc_eom, road_slope
from suspension_helpers import (
    full_car,
    full_car_road,
    quarter_car,
    quarter_car_road,
    simulate,
)
from suspension_helpers import objectives as O
from suspension_helpers.objectives import kind as objectives_kind
from suspension_helpers.objectives import (
    UNSTABLE_COST,
    FullCarCB,
    FullCarLQR,
    QuarterCarCB,
    QuarterCarLQR,
)
from suspension_helpers.parameters import published_designs

EPS = 1e-6                       # relative offset of a threshold from the measured value
ALPHA = 1e4                      # paper Table 1


# limits of sections 4.2 / 4.3, typed from the paper
TRAVEL, PEAK_ACC, TYRE, WHEEL, JERK, RMS_ACC = 0.127, 4.5, 0.0508, 0.07, 18.0, 0.315
F_LOW, F_HIGH = 0.8, 1.5

# roads linear between their samples (smooth=False), so that the quantities measured here from
# the simulated states and the road samples use exactly the road the simulation used
QC_ROAD = dataclasses.replace(quarter_car_road(), smooth=False)
FC_ROAD = dataclasses.replace(full_car_road(wheelbase=FC["a"] + FC["b"]), smooth=False)

# an active quarter-car design [ks, cs, kp, ki, kd] where every quantity is well away from zero
QC_DESIGN = np.array([40000.0, 1500.0, 3000.0, 2000.0, 800.0])
FC_PUBLISHED_CB = {
    "ksf": 33786, "ksr": 28037, "csf": 1553, "csr": 1424,
    "kp_fl": 28001, "ki_fl": 7261, "kd_fl": 3587, "kp_fr": 6793, "ki_fr": 12257, "kd_fr": 6802,
    "kp_rl": 28162, "ki_rl": 11848, "kd_rl": 6694, "kp_rr": 38241, "ki_rr": 17675,
    "kd_rr": 1673}
FC_VARS = ("ksf", "ksr", "csf", "csr", *[f"{g}_{c}" for c in CORNERS for g in ("kp", "ki", "kd")])
FC_DESIGN = np.array([float(FC_PUBLISHED_CB[v]) for v in FC_VARS])


forward_slope = road_slope


def qc_rhs(x, zr, zrd, ks, cs, kp=0.0, ki=0.0, kd=0.0, p=QC):
    """The oracle's eq. (2.1), x = [zs, zs', zu, zu', int(s)] (rows; any trailing shape),
    zr and zr' of the one wheel. Returns (x', Fa)."""
    xdot, fa = qc_eom(ks, cs, kp, ki, kd, p)(x, np.asarray(zr)[None], np.asarray(zrd)[None])
    return xdot, fa[0]


def fc_rhs(x, zr, zrd, ksf, ksr, csf, csr, kp, ki, kd, p=FC):
    """The oracle's eq. (2.9); zr, zrd: (4, ...) per wheel. Returns (x', Fa (4, ...))."""
    return fc_eom(ksf, ksr, csf, csr, kp, ki, kd, p)(x, zr, zrd)


# ---------------------------------------------------------------------------------------------
# independent measurement of the CB quantities for one design

def qc_measure(design, road=QC_ROAD):
    """Every GA-CB quantity of a quarter-car design [ks, cs, kp, ki, kd] (gains None: passive)."""
    ks, cs, kp, ki, kd = design
    active = kp is not None
    system = (quarter_car(ks=ks, cs=cs, kp=kp, ki=ki, kd=kd) if active
              else quarter_car(ks=ks, cs=cs))
    names = ["zs", "zs_dot", "zu", "zu_dot"] + (["int_travel_qc"] if active else [])
    x = simulate(system, road, outputs=names).signals[0]
    if not active:
        x = np.vstack([x, np.zeros(x.shape[1])])
        kp = ki = kd = 0.0
    zr, zrd = road.z[0], forward_slope(road)[0]
    xd, fa = qc_rhs(x, zr, zrd, ks, cs, kp, ki, kd)
    # the right-hand side is linear in (x, zr, zr'): its time derivative is f(x', zr', 0)
    jerk = qc_rhs(xd, zrd, np.zeros_like(zrd), ks, cs, kp, ki, kd)[0][1]
    return {
        "rms_acc": np.sqrt(np.mean(xd[1] ** 2)),
        "travel": np.abs(x[0] - x[2]).max(),
        "peak_acc": np.abs(xd[1]).max(),
        "tyre": np.abs(x[2] - zr).max(),
        "wheel": np.abs(x[2]).max(),
        "jerk": np.abs(jerk).max(),
        "force": np.abs(fa).max(),
    }


def fc_measure(x_design, road=FC_ROAD):
    """Every GA-CB quantity of a full-car design in FC_VARS order."""
    d = dict(zip(FC_VARS, x_design))
    gains = {g: np.array([d[f"{g}_{c}"] for c in CORNERS]) for g in ("kp", "ki", "kd")}
    system = full_car(ksf=d["ksf"], ksr=d["ksr"], csf=d["csf"], csr=d["csr"], **gains)
    names = ["z", "z_dot", "theta", "theta_dot", "phi", "phi_dot"]
    for c in CORNERS:
        names += [f"zu_{c}", f"zu_{c}_dot"]
    names += [f"int_travel_{c}" for c in CORNERS]
    x = simulate(system, road, outputs=names).signals[0]
    zr, zrd = road.z, forward_slope(road)
    args = (d["ksf"], d["ksr"], d["csf"], d["csr"], gains["kp"], gains["ki"], gains["kd"])
    xd, fa = fc_rhs(x, zr, zrd, *args)
    jerk = fc_rhs(xd, zrd, np.zeros_like(zrd), *args)[0][1]
    a, b, h = FC["a"], FC["b"], FC["w"] / 2
    zb = np.array([x[0] - a * x[2] + h * x[4], x[0] - a * x[2] - h * x[4],
                   x[0] + b * x[2] + h * x[4], x[0] + b * x[2] - h * x[4]])
    zu = x[6:14:2]
    return {
        "rms_acc": np.sqrt(np.mean(xd[1] ** 2)),
        "peak_acc": np.abs(xd[1]).max(),
        "jerk": np.abs(jerk).max(),
        "travel": np.abs(zb - zu).max(axis=1),
        "tyre": np.abs(zu - zr).max(axis=1),
        "wheel": np.abs(zu).max(axis=1),
        "force": np.abs(fa).max(axis=1),
    }


# frequency formulas of section 4.2, typed here
def damped_frequency(ks, cs, ms, kt):
    rr = ks * kt / (ks + kt)
    fn = np.sqrt(rr / ms) / (2 * np.pi)
    zeta = cs / np.sqrt(4 * ks * ms)
    return fn * np.sqrt(1 - zeta ** 2)


def fc_frequencies(ksf, ksr, csf, csr, p=FC):
    L = p["a"] + p["b"]
    mf, mr = p["ms"] * p["b"] / L / 2, p["ms"] * p["a"] / L / 2
    out = {"front": damped_frequency(ksf, csf, mf, p["kt"]),
           "rear": damped_frequency(ksr, csr, mr, p["kt"])}
    rrf, rrr = ksf * p["kt"] / (ksf + p["kt"]), ksr * p["kt"] / (ksr + p["kt"])
    a, b, h = p["a"], p["b"], p["w"] / 2
    for mode, k, c, inertia in (
            ("pitch", 2 * (rrf * a ** 2 + rrr * b ** 2), 2 * (csf * a ** 2 + csr * b ** 2),
             p["iyy"]),
            ("roll", 2 * h ** 2 * (rrf + rrr), 2 * h ** 2 * (csf + csr), p["ixx"])):
        fn = np.sqrt(k / inertia) / (2 * np.pi)
        zeta = c / (2 * np.sqrt(k * inertia))
        out[mode] = fn * np.sqrt(1 - zeta ** 2)
    return out


def solve_ks(target, cs, ms, kt=QC["kt"], lo=8000.0, hi=400000.0):
    """ks giving the damped frequency ``target`` (Hz) for the given cs and corner mass."""
    return brentq(lambda k: damped_frequency(k, cs, ms, kt) - target, lo, hi, xtol=1e-12,
                  rtol=1e-15)


@pytest.fixture(scope="module")
def qc_measured():
    return qc_measure(QC_DESIGN)


@pytest.fixture(scope="module")
def fc_measured():
    return fc_measure(FC_DESIGN)


def col(ev, name):
    return ev.g[:, ev.constraint_names.index(name)]


def assert_switch(make_objective, X, gname, measured, set_limit, sign):
    """Limit at measured * (1 + EPS) (sign=+1): no penalty; at measured * (1 - EPS): penalty."""
    limit = measured * (1 + sign * EPS)
    set_limit(limit)
    ev = make_objective().evaluate(X)
    g = col(ev, gname)[0]
    # g is +-EPS * measured; agree to 1 % of that (round-off of the jerk rows is ~1e-9 relative)
    np.testing.assert_allclose(g, measured - limit, rtol=0, atol=1e-8 * abs(measured))
    if sign > 0:
        assert g < 0, (gname, g)
        assert ev.J[0] == ev.f[0]
    else:
        assert g > 0, (gname, g)
        np.testing.assert_allclose(ev.J[0] - ev.f[0], ALPHA * g, rtol=1e-6)
        assert ev.J[0] > ev.f[0]
    return ev


# ---------------------------------------------------------------------------------------------
# 1. each quarter-car constraint switches on exactly at its threshold

QC_SIMULATED_CONSTRAINTS = [("g1", "rms_acc", "rms_acc"), ("g2", "travel", "travel"),
                            ("g3", "peak_acc", "peak_acc"), ("g4", "tyre", "tyre"),
                            ("g5", "wheel", "wheel"), ("g7", "jerk", "jerk"),
                            ("g8", "force_qc", "force")]


@pytest.mark.parametrize("sign", [+1, -1], ids=["limit_above", "limit_below"])
@pytest.mark.parametrize("gname,limit_key,quantity", QC_SIMULATED_CONSTRAINTS,
                         ids=[c[0] for c in QC_SIMULATED_CONSTRAINTS])
def test_quarter_car_constraint_switches_at_threshold(monkeypatch, qc_measured, gname,
                                                      limit_key, quantity, sign):
    measured = qc_measured[quantity]
    assert measured > 0

    def make():
        return QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=ALPHA, constraints=[gname])

    ev = assert_switch(make, QC_DESIGN[None], gname, measured,
                       lambda v: monkeypatch.setitem(O.LIMITS, limit_key, v), sign)
    np.testing.assert_allclose(ev.f[0], qc_measured["rms_acc"], rtol=1e-9)


def test_quarter_car_constraints_at_default_limits_match_measurement(qc_measured):
    """All of g1-g8 with the paper's limits, against the quantities measured here."""
    ev = QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(QC_DESIGN)
    m = qc_measured
    want = {"g1": m["rms_acc"] - RMS_ACC, "g2": m["travel"] - TRAVEL,
            "g3": m["peak_acc"] - PEAK_ACC, "g4": m["tyre"] - TYRE, "g5": m["wheel"] - WHEEL,
            "g6": max(0.0, damped_frequency(*QC_DESIGN[:2], QC["ms"], QC["kt"]) - F_HIGH)
            + max(0.0, F_LOW - damped_frequency(*QC_DESIGN[:2], QC["ms"], QC["kt"])),
            "g7": m["jerk"] - JERK, "g8": m["force"] - 400.0}
    assert ev.constraint_names == list(want)
    np.testing.assert_allclose(ev.g[0], list(want.values()), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("edge,cs", [(F_HIGH, 1000.0), (F_LOW, 2600.0)], ids=["1.5Hz", "0.8Hz"])
@pytest.mark.parametrize("side", [+1, -1], ids=["inside", "outside"])
def test_quarter_car_g6_frequency_window_edges(edge, cs, side):
    """ks solved from the paper's formula so that fd sits just inside / outside the window."""
    inward = -1 if edge == F_HIGH else +1                    # direction into the window
    target = edge * (1 + side * inward * EPS)
    ks = solve_ks(target, cs, QC["ms"])
    fd = damped_frequency(ks, cs, QC["ms"], QC["kt"])
    np.testing.assert_allclose(fd, target, rtol=1e-12)
    X = np.array([[ks, cs, 2000.0, 100.0, 500.0]])
    ev = QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=ALPHA, constraints=["g6"]).evaluate(X)
    g6 = col(ev, "g6")[0]
    if side > 0:
        assert g6 == 0.0
        assert ev.J[0] == ev.f[0]
    else:
        assert g6 > 0
        np.testing.assert_allclose(g6, abs(fd - edge), rtol=1e-6)
        np.testing.assert_allclose(ev.J[0] - ev.f[0], ALPHA * g6, rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# 1. the full car's constraint groups switch on at their thresholds

FC_SIMULATED_GROUPS = [
    ("g1", "rms_acc", lambda m: m["rms_acc"]),
    ("g3", "travel", lambda m: m["travel"][1]),          # fr
    ("g4", "travel", lambda m: m["travel"][2]),          # rl
    ("g6", "peak_acc", lambda m: m["peak_acc"]),
    ("g9", "tyre", lambda m: m["tyre"][2]),              # rl
    ("g12", "wheel", lambda m: m["wheel"][1]),           # fr
    ("g17", "jerk", lambda m: m["jerk"]),
    ("g21", "force_front", lambda m: m["force"][0]),     # fl, 1000 N
    ("g24", "force_rear", lambda m: m["force"][3]),      # rr, 1500 N
]


@pytest.mark.parametrize("sign", [+1, -1], ids=["limit_above", "limit_below"])
@pytest.mark.parametrize("gname,limit_key,pick", FC_SIMULATED_GROUPS,
                         ids=[c[0] for c in FC_SIMULATED_GROUPS])
def test_full_car_constraint_switches_at_threshold(monkeypatch, fc_measured, gname, limit_key,
                                                   pick, sign):
    measured = pick(fc_measured)
    assert measured > 0

    def make():
        return FullCarCB(comfort="unweighted", road=FC_ROAD, alpha=ALPHA, constraints=[gname])

    ev = assert_switch(make, FC_DESIGN[None], gname, measured,
                       lambda v: monkeypatch.setitem(O.LIMITS, limit_key, v), sign)
    np.testing.assert_allclose(ev.f[0], fc_measured["rms_acc"], rtol=1e-9)


def test_full_car_constraints_at_default_limits_match_measurement(fc_measured):
    """All 24 with the paper's limits (1000 N front, 1500 N rear), against measurement here."""
    ev = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    m = fc_measured
    fr = fc_frequencies(*FC_DESIGN[:4])

    def window(f):
        return max(0.0, F_LOW - f) + max(0.0, f - F_HIGH)

    want = {"g1": m["rms_acc"] - RMS_ACC}
    for i in range(4):
        want[f"g{2 + i}"] = m["travel"][i] - TRAVEL
    want["g6"] = m["peak_acc"] - PEAK_ACC
    for i in range(4):
        want[f"g{7 + i}"] = m["tyre"][i] - TYRE
    for i in range(4):
        want[f"g{11 + i}"] = m["wheel"][i] - WHEEL
    want.update({"g15": window(fr["front"]), "g16": window(fr["rear"]),
                 "g17": m["jerk"] - JERK, "g18": max(0.0, fr["rear"] - fr["front"]),
                 "g19": window(fr["pitch"]), "g20": window(fr["roll"])})
    for i, limit in enumerate((1000.0, 1000.0, 1500.0, 1500.0)):
        want[f"g{21 + i}"] = m["force"][i] - limit
    assert sorted(ev.constraint_names, key=lambda s: int(s[1:])) == list(want)
    got = np.array([col(ev, k)[0] for k in want])
    np.testing.assert_allclose(got, list(want.values()), rtol=1e-9, atol=1e-12)


def test_full_car_force_limits_front_and_rear_are_separate(monkeypatch, fc_measured):
    """Moving the front limit moves g21/g22 only; the rear limit g23/g24 only."""
    base = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    monkeypatch.setitem(O.LIMITS, "force_front", 1000.0 - 7.0)
    front = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    monkeypatch.setitem(O.LIMITS, "force_front", 1000.0)
    monkeypatch.setitem(O.LIMITS, "force_rear", 1500.0 - 11.0)
    rear = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    for name, d_front, d_rear in (("g21", 7, 0), ("g22", 7, 0), ("g23", 0, 11), ("g24", 0, 11)):
        np.testing.assert_allclose(col(front, name) - col(base, name), d_front, atol=1e-9)
        np.testing.assert_allclose(col(rear, name) - col(base, name), d_rear, atol=1e-9)


REAR = (30000.0, 1400.0)         # ksr, csr used where the rear axle is held fixed


def _fc_passive(ksf, ksr, csf, csr):
    return np.array([[ksf, ksr, csf, csr]])


@pytest.mark.parametrize("side", [+1, -1], ids=["inside", "outside"])
@pytest.mark.parametrize("gname,axle,edge", [("g15", "front", F_HIGH), ("g16", "rear", F_LOW)])
def test_full_car_ride_frequency_window_edges(side, gname, axle, edge):
    L = FC["a"] + FC["b"]
    m = FC["ms"] * (FC["b"] if axle == "front" else FC["a"]) / L / 2
    inward = -1 if edge == F_HIGH else +1
    target = edge * (1 + side * inward * EPS)
    cs = 1500.0
    ks = solve_ks(target, cs, m, FC["kt"])
    X = (_fc_passive(ks, REAR[0], cs, REAR[1]) if axle == "front"
         else _fc_passive(35000.0, ks, 1000.0, cs))
    np.testing.assert_allclose(fc_frequencies(*X[0])[axle], target, rtol=1e-12)
    ev = FullCarCB(("ksf", "ksr", "csf", "csr"), comfort="unweighted", road=FC_ROAD, alpha=ALPHA,
                   constraints=[gname]).evaluate(X)
    g = col(ev, gname)[0]
    if side > 0:
        assert g == 0.0 and ev.J[0] == ev.f[0]
    else:
        assert g > 0
        np.testing.assert_allclose(g, abs(target - edge), rtol=1e-6)
        np.testing.assert_allclose(ev.J[0] - ev.f[0], ALPHA * g, rtol=1e-6)


@pytest.mark.parametrize("side", [+1, -1], ids=["front_above", "front_below"])
def test_full_car_g18_front_above_rear(side):
    fd_rear = fc_frequencies(35000.0, *REAR[:1], 1000.0, REAR[1])["rear"]
    L = FC["a"] + FC["b"]
    mf = FC["ms"] * FC["b"] / L / 2
    ksf = solve_ks(fd_rear * (1 + side * EPS), 1200.0, mf, FC["kt"])
    X = _fc_passive(ksf, REAR[0], 1200.0, REAR[1])
    fr = fc_frequencies(*X[0])
    assert (fr["front"] > fr["rear"]) == (side > 0)
    ev = FullCarCB(("ksf", "ksr", "csf", "csr"), comfort="unweighted", road=FC_ROAD, alpha=ALPHA,
                   constraints=["g18"]).evaluate(X)
    g = col(ev, "g18")[0]
    if side > 0:
        assert g == 0.0 and ev.J[0] == ev.f[0]
    else:
        np.testing.assert_allclose(g, fr["rear"] - fr["front"], rtol=1e-6)
        assert g > 0
        np.testing.assert_allclose(ev.J[0] - ev.f[0], ALPHA * g, rtol=1e-6)


@pytest.mark.parametrize("side", [+1, -1], ids=["inside", "outside"])
@pytest.mark.parametrize("gname,mode", [("g19", "pitch"), ("g20", "roll")])
@pytest.mark.parametrize("edge_key", ["freq_high", "freq_low"])
def test_full_car_pitch_roll_windows(monkeypatch, side, gname, mode, edge_key):
    """Window edge moved (monkeypatched) just past / just short of the mode's frequency."""
    X = FC_DESIGN[None]
    f = fc_frequencies(*FC_DESIGN[:4])[mode]
    # freq_high just above f keeps it inside; freq_low just below f keeps it inside
    outward = +1 if edge_key == "freq_high" else -1
    edge = f * (1 + side * outward * EPS)
    monkeypatch.setitem(O.LIMITS, edge_key, edge)
    other = "freq_low" if edge_key == "freq_high" else "freq_high"
    monkeypatch.setitem(O.LIMITS, other, 0.0 if other == "freq_low" else 1e3)
    ev = FullCarCB(comfort="unweighted", road=FC_ROAD, alpha=ALPHA, constraints=[gname]).evaluate(X)
    g = col(ev, gname)[0]
    if side > 0:
        assert g == 0.0 and ev.J[0] == ev.f[0]
    else:
        assert g > 0
        np.testing.assert_allclose(g, abs(f - edge), rtol=1e-6)
        np.testing.assert_allclose(ev.J[0] - ev.f[0], ALPHA * g, rtol=1e-6)


# ---------------------------------------------------------------------------------------------
# 1. J = f + alpha * sum(max(0, g)); alpha scaling; stage constraint sets

def _random_qc(n, seed):
    rng = np.random.default_rng(seed)
    lo, hi = QuarterCarCB(comfort="unweighted").bounds()
    return lo + (hi - lo) * rng.random((n, 5))


def test_quarter_car_bounds_are_table_1():
    lo, hi = QuarterCarCB(comfort="unweighted").bounds()
    np.testing.assert_array_equal(lo, [15000, 400, 1, 1, 1])
    np.testing.assert_array_equal(hi, [80000, 5500, 150000, 150000, 150000])


@pytest.mark.parametrize("alpha", [1e4, 8000.0, 0.5])
def test_cost_is_f_plus_alpha_times_violations(alpha):
    X = _random_qc(6, 11)
    ev = QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=alpha).evaluate(X)
    assert ev.stable.all()
    want = ev.f + alpha * np.clip(ev.g, 0, None).sum(axis=1)
    np.testing.assert_allclose(ev.J, want, rtol=1e-12)
    assert np.all(ev.J > ev.f)                # the printed g5 always binds
    Xf = np.vstack([FC_DESIGN, FC_DESIGN * np.array([1.1] * 4 + [0.7] * 12)])
    evf = FullCarCB(comfort="unweighted", road=FC_ROAD, alpha=alpha).evaluate(Xf)
    np.testing.assert_allclose(evf.J, evf.f + alpha * np.clip(evf.g, 0, None).sum(axis=1),
                               rtol=1e-12)


def test_random_designs_constraints_match_measurement():
    """g1-g8 of random designs against the quantities measured here (not the code's own)."""
    X = _random_qc(3, 5)
    ev = QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(X)
    for i, x in enumerate(X):
        m = qc_measure(x)
        fd = damped_frequency(x[0], x[1], QC["ms"], QC["kt"])
        want = [m["rms_acc"] - RMS_ACC, m["travel"] - TRAVEL, m["peak_acc"] - PEAK_ACC,
                m["tyre"] - TYRE, m["wheel"] - WHEEL,
                max(0.0, F_LOW - fd) + max(0.0, fd - F_HIGH), m["jerk"] - JERK,
                m["force"] - 400.0]
        np.testing.assert_allclose(ev.g[i], want, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ev.f[i], m["rms_acc"], rtol=1e-9)
        np.testing.assert_allclose(ev.J[i], m["rms_acc"] + ALPHA * np.clip(want, 0, None).sum(),
                                   rtol=1e-9)


def test_alpha_scales_the_penalty_and_zero_alpha_gives_f():
    X = _random_qc(4, 2)
    e1 = QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=1e4).evaluate(X)
    e2 = QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=3e4).evaluate(X)
    e0 = QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=0.0).evaluate(X)
    np.testing.assert_array_equal(e1.f, e2.f)
    np.testing.assert_allclose(e2.J - e2.f, 3 * (e1.J - e1.f), rtol=1e-10)
    np.testing.assert_array_equal(e0.J, e0.f)
    np.testing.assert_array_equal(e0.f, e1.f)
    ef = FullCarCB(comfort="unweighted", road=FC_ROAD, alpha=0.0).evaluate(FC_DESIGN)
    np.testing.assert_array_equal(ef.J, ef.f)


def test_stage_constraint_sets():
    passive = QuarterCarCB(("ks", "cs"), comfort="unweighted", road=QC_ROAD)
    ev = passive.evaluate([[35000.0, 1000.0]])
    assert ev.constraint_names == ["g1", "g2", "g3", "g4", "g5"]
    assert ev.g.shape == (1, 5)
    # the passive stage's g1-g5 are those of the passive car, measured here
    m = qc_measure((35000.0, 1000.0, None, None, None))
    np.testing.assert_allclose(ev.g[0], [m["rms_acc"] - RMS_ACC, m["travel"] - TRAVEL,
                                         m["peak_acc"] - PEAK_ACC, m["tyre"] - TYRE,
                                         m["wheel"] - WHEEL], rtol=1e-9, atol=1e-12)
    gains = QuarterCarCB(("kp", "ki", "kd"), comfort="unweighted", road=QC_ROAD)
    ev = gains.evaluate([[227.13, 1.2, 5878.56]])
    assert ev.constraint_names == [f"g{i}" for i in range(1, 9)]
    # the gains stage keeps Table 2's springs and dampers
    m = qc_measure((QC["ks"], QC["cs"], 227.13, 1.2, 5878.56))
    np.testing.assert_allclose(col(ev, "g2")[0], m["travel"] - TRAVEL, rtol=1e-9)
    np.testing.assert_allclose(col(ev, "g8")[0], m["force"] - 400.0, rtol=1e-9)
    assert QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(QC_DESIGN).constraint_names == [
        f"g{i}" for i in range(1, 9)]
    full = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    assert sorted(full.constraint_names) == sorted(f"g{i}" for i in range(1, 25))
    assert full.g.shape == (1, 24)
    fp = FullCarCB(("ksf", "ksr", "csf", "csr"), comfort="unweighted", road=FC_ROAD).evaluate([[35000, 38000, 1000,
                                                                          1100]])
    assert len(fp.constraint_names) == 24
    # a passive car has no actuator force: g21-g24 sit at minus their limits
    np.testing.assert_allclose([col(fp, f"g{i}")[0] for i in range(21, 25)],
                               [-1000, -1000, -1500, -1500])


# ---------------------------------------------------------------------------------------------
# 2. wheel_constraint

def test_wheel_constraint_printed_road_off():
    X = _random_qc(4, 8)
    printed = QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(X)
    road = QuarterCarCB(comfort="unweighted", road=QC_ROAD, wheel_constraint="road").evaluate(X)
    off = QuarterCarCB(comfort="unweighted", road=QC_ROAD, wheel_constraint="off").evaluate(X)
    zr_max = np.abs(QC_ROAD.z).max()
    for i, x in enumerate(X):
        m = qc_measure(x)
        g5p, g5r = col(printed, "g5")[i], col(road, "g5")[i]
        np.testing.assert_allclose(g5p, m["wheel"] - WHEEL, rtol=1e-9)
        np.testing.assert_allclose(g5r, m["tyre"] - WHEEL, rtol=1e-9)
        # the wheel climbs the 0.1 m bump: |max|Zu| - H| <= max|Zu - Zr|, so g5 ~ 0.03
        assert abs(g5p - (zr_max - WHEEL)) <= m["tyre"] + 1e-12
        assert 0.02 < g5p < 0.04
        assert g5r < 0                               # small tyre deflection: never binds
        assert col(off, "g5")[i] < 0
    np.testing.assert_allclose(printed.J - off.J, ALPHA * col(printed, "g5"), rtol=1e-9)
    np.testing.assert_allclose(road.J, off.J, rtol=1e-12)    # here g5 'road' does not bind
    assert np.all(printed.J - printed.f >= ALPHA * 0.02)


def test_wheel_constraint_off_never_binds(monkeypatch):
    monkeypatch.setitem(O.LIMITS, "wheel", 1e-6)
    ev = QuarterCarCB(comfort="unweighted", road=QC_ROAD, wheel_constraint="off", constraints=["g5"]).evaluate(
        QC_DESIGN)
    assert col(ev, "g5")[0] <= 0 and ev.J[0] == ev.f[0]
    evf = FullCarCB(comfort="unweighted", road=FC_ROAD, wheel_constraint="off",
                    constraints=["g11", "g12", "g13", "g14"]).evaluate(FC_DESIGN)
    assert np.all(evf.g <= 0) and evf.J[0] == evf.f[0]


def test_full_car_wheel_constraints(fc_measured):
    printed = FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(FC_DESIGN)
    road = FullCarCB(comfort="unweighted", road=FC_ROAD, wheel_constraint="road").evaluate(FC_DESIGN)
    for i in range(4):
        np.testing.assert_allclose(col(printed, f"g{11 + i}")[0],
                                   fc_measured["wheel"][i] - WHEEL, rtol=1e-9)
        np.testing.assert_allclose(col(road, f"g{11 + i}")[0],
                                   fc_measured["tyre"][i] - WHEEL, rtol=1e-9)
        assert 0.02 < col(printed, f"g{11 + i}")[0] < 0.04


@pytest.mark.parametrize("cls", [QuarterCarCB, FullCarCB])
@pytest.mark.parametrize("bad", ["Printed", "none", "", 3])
def test_bad_wheel_constraint_is_rejected(cls, bad):
    with pytest.raises(ValueError, match="wheel_constraint"):
        cls(wheel_constraint=bad)


# ---------------------------------------------------------------------------------------------
# 3. LQR cost against a solve_ivp oracle

def integrate_oracle(rhs, n_states, road, sub=4):
    """Radau over the piecewise-linear road (``oracles.integrate``), ``sub`` points a sample."""
    return integrate(rhs, n_states, road, sub=sub)


def lqr_parts(rhs, tf, x, road, weights_fn):
    """1/2 q_i int y_i^2 dt for each weighted quantity, Simpson on the fine grid."""
    slope = forward_slope(road)
    k = np.clip(np.floor(tf / road.dt + 1e-9).astype(int), 0, road.t.size - 2)
    zr = road.z[:, k] + slope[:, k] * (tf - road.t[k])
    xd, fa = rhs(x, zr, slope[:, k])
    return {name: 0.5 * q * simpson(y ** 2, x=tf) for name, q, y in weights_fn(x, xd, zr, fa)}


def qc_weights(x, xd, zr, fa):
    # objectives docstring: Q = diag(1/0.315^2, 1/0.127^2, 1/0.0508^2), R = 1/400^2
    return [("zs_acc", 1 / 0.315 ** 2, xd[1]), ("travel_qc", 1 / 0.127 ** 2, x[0] - x[2]),
            ("tyre_deflection_qc", 1 / 0.0508 ** 2, x[2] - zr[0]),
            ("force_qc", 1 / 400.0 ** 2, fa)]


LQR_QC_ROAD = dataclasses.replace(quarter_car_road(horizon=6.0), smooth=False)
LQR_FC_ROAD = dataclasses.replace(full_car_road(wheelbase=FC["a"] + FC["b"], horizon=7.5),
                                  smooth=False)
QC_LQR_CASES = {"table3_ga_lqr": (227.13, 1.20, 5878.56),
                "table3_ga_cb_gains": (12225.0, 22241.0, 841.7),
                "mid": (5000.0, 500.0, 2000.0)}
LQR_TOLERANCE = 5e-3


@pytest.fixture(scope="module")
def qc_lqr_oracle():
    """All quarter-car cases integrated at once (a block-diagonal system, 5 states each)."""
    cases = list(QC_LQR_CASES.values())

    def rhs_all(x, zr, zrd):
        out = [qc_rhs(x[5 * i:5 * i + 5], zr[0], zrd[0], QC["ks"], QC["cs"], *gains)
               for i, gains in enumerate(cases)]
        return np.concatenate([o[0] for o in out]), np.array([o[1] for o in out])

    tf, x = integrate_oracle(rhs_all, 5 * len(cases), LQR_QC_ROAD)
    result = {}
    for i, (name, gains) in enumerate(QC_LQR_CASES.items()):
        def rhs(xx, zr, zrd, gains=gains):
            return qc_rhs(xx, zr[0], zrd[0], QC["ks"], QC["cs"], *gains)
        result[name] = lqr_parts(rhs, tf, x[5 * i:5 * i + 5], LQR_QC_ROAD, qc_weights)
    return result


@pytest.mark.parametrize("case", list(QC_LQR_CASES))
def test_quarter_car_lqr_cost_matches_oracle(case, qc_lqr_oracle):
    want = qc_lqr_oracle[case]
    ev = QuarterCarLQR(road=LQR_QC_ROAD).evaluate([list(QC_LQR_CASES[case])])
    total = sum(want.values())
    assert abs(ev.J[0] / total - 1) < LQR_TOLERANCE, (ev.J[0], total)
    np.testing.assert_array_equal(ev.J, ev.f)
    assert sorted(ev.constraint_names) == sorted(f"J[{k}]" for k in want)
    for name, value in want.items():
        got = ev.g[0, ev.constraint_names.index(f"J[{name}]")]
        assert abs(got / value - 1) < LQR_TOLERANCE, (name, got, value)


def test_quarter_car_lqr_custom_weights_are_used():
    kp, ki, kd = QC_LQR_CASES["mid"]
    w = {"zs_acc": 10.0, "travel_qc": 100000.0, "tyre_deflection_qc": 10.0, "force_qc": 0.0}
    base = QuarterCarLQR(road=LQR_QC_ROAD).evaluate([[kp, ki, kd]])
    ev = QuarterCarLQR(road=LQR_QC_ROAD, weights=w).evaluate([[kp, ki, kd]])
    default = {"zs_acc": 1 / 0.315 ** 2, "travel_qc": 1 / 0.127 ** 2,
               "tyre_deflection_qc": 1 / 0.0508 ** 2, "force_qc": 1 / 400.0 ** 2}
    for name, q in w.items():
        k_new = ev.constraint_names.index(f"J[{name}]")
        k_old = base.constraint_names.index(f"J[{name}]")
        np.testing.assert_allclose(ev.g[0, k_new], base.g[0, k_old] * q / default[name],
                                   rtol=1e-10)
    np.testing.assert_allclose(ev.J[0], ev.g[0].sum(), rtol=1e-12)


def test_full_car_lqr_cost_matches_oracle():
    d = published_designs()["full_car"]["ga_lqr"]
    g = {k: np.array([d[f"{k}_{c}"] for c in CORNERS], float) for k in ("kp", "ki", "kd")}

    def rhs(x, zr, zrd):
        return fc_rhs(x, zr, zrd, FC["ksf"], FC["ksr"], FC["csf"], FC["csr"], g["kp"],
                      g["ki"], g["kd"])

    def weights(x, xd, zr, fa):
        a, b, h = FC["a"], FC["b"], FC["w"] / 2
        zb = [x[0] - a * x[2] + h * x[4], x[0] - a * x[2] - h * x[4],
              x[0] + b * x[2] + h * x[4], x[0] + b * x[2] - h * x[4]]
        out = [("z_acc", 1 / 0.315 ** 2, xd[1])]
        for i, c in enumerate(CORNERS):
            zu = x[6 + 2 * i]
            out += [(f"travel_{c}", 1 / 0.127 ** 2, zb[i] - zu),
                    (f"tyre_deflection_{c}", 1 / 0.0508 ** 2, zu - zr[i]),
                    (f"force_{c}", 1 / (1000.0 if c[0] == "f" else 1500.0) ** 2, fa[i])]
        return out

    tf, x = integrate_oracle(rhs, 18, LQR_FC_ROAD)
    want = lqr_parts(rhs, tf, x, LQR_FC_ROAD, weights)
    obj = FullCarLQR(road=LQR_FC_ROAD)
    ev = obj.evaluate(obj.design_vector(d))
    total = sum(want.values())
    assert abs(ev.J[0] / total - 1) < LQR_TOLERANCE, (ev.J[0], total)
    assert len(want) == 13 and sorted(ev.constraint_names) == sorted(f"J[{k}]" for k in want)
    for name, value in want.items():
        got = ev.g[0, ev.constraint_names.index(f"J[{name}]")]
        assert abs(got / value - 1) < LQR_TOLERANCE, (name, got, value)


# ---------------------------------------------------------------------------------------------
# 4. unstable designs

QC_UNSTABLE = np.array([15000.0, 400.0, 1.0, 150000.0, 1.0])      # inside Table 1's bounds
FC_UNSTABLE = np.array([15000.0, 15000.0, 400.0, 400.0] + [1.0, 150000.0, 1.0] * 4)


def _hand_eigs_qc(x):
    ks, cs, kp, ki, kd = x
    jac = np.column_stack([qc_rhs(e, 0.0, 0.0, ks, cs, kp, ki, kd)[0] for e in np.eye(5)])
    return np.linalg.eigvals(jac)


def test_unstable_design_is_really_unstable_by_hand():
    assert _hand_eigs_qc(QC_UNSTABLE).real.max() > 0
    assert _hand_eigs_qc(QC_DESIGN).real.max() < 0
    d = dict(zip(FC_VARS, FC_UNSTABLE))
    gains = [np.array([d[f"{k}_{c}"] for c in CORNERS]) for k in ("kp", "ki", "kd")]
    jac = np.column_stack([fc_rhs(e, np.zeros(4), np.zeros(4), *FC_UNSTABLE[:4], *gains)[0]
                           for e in np.eye(18)])
    assert np.linalg.eigvals(jac).real.max() > 0


def _no_warnings(fn):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = fn()
    assert not caught, [str(w.message) for w in caught]
    return out


@pytest.mark.parametrize("wheel", ["printed", "off"])
def test_quarter_car_cb_mixed_population(wheel):
    X = np.vstack([QC_DESIGN, QC_UNSTABLE, _random_qc(2, 4)])
    obj = QuarterCarCB(comfort="unweighted", road=QC_ROAD, wheel_constraint=wheel)
    ev = _no_warnings(lambda: obj.evaluate(X))
    np.testing.assert_array_equal(ev.stable, [True, False, True, True])
    assert ev.J[1] == UNSTABLE_COST and np.all(np.isfinite(ev.J))
    assert np.all(np.isfinite(ev.f)) and np.all(np.isfinite(ev.g))
    assert np.all(ev.J[[0, 2, 3]] < 1e6)
    alone = obj.evaluate(X[[0, 2, 3]])
    np.testing.assert_allclose(ev.J[[0, 2, 3]], alone.J, rtol=1e-12)
    np.testing.assert_allclose(obj(X), ev.J)


def test_full_car_cb_and_lqr_mixed_population():
    X = np.vstack([FC_DESIGN, FC_UNSTABLE])
    ev = _no_warnings(lambda: FullCarCB(comfort="unweighted", road=FC_ROAD).evaluate(X))
    np.testing.assert_array_equal(ev.stable, [True, False])
    assert ev.J[1] == UNSTABLE_COST and np.isfinite(ev.J).all() and np.isfinite(ev.g).all()
    # GA-LQR on the gains alone (Table 2 springs): the published GA-CB gains, and the unstable
    # gains; stability decided here from the hand-typed equations of motion
    lqr = FullCarLQR(road=FC_ROAD)
    el = _no_warnings(lambda: lqr.evaluate(X[:, 4:]))
    want = []
    for x in X:
        d = dict(zip(FC_VARS, x))
        gains = [np.array([d[f"{k}_{c}"] for c in CORNERS]) for k in ("kp", "ki", "kd")]
        jac = np.column_stack([fc_rhs(e, np.zeros(4), np.zeros(4), FC["ksf"], FC["ksr"],
                                      FC["csf"], FC["csr"], *gains)[0] for e in np.eye(18)])
        want.append(np.linalg.eigvals(jac).real.max() < 0)
    assert want == [True, False]
    np.testing.assert_array_equal(el.stable, want)
    assert el.J[1] == UNSTABLE_COST and el.J[0] < 1e6
    assert np.isfinite(el.J).all() and np.isfinite(el.g).all()


def test_quarter_car_lqr_mixed_population():
    X = np.array([[227.13, 1.2, 5878.56], QC_UNSTABLE[2:], [5000.0, 500.0, 2000.0]])
    obj = QuarterCarLQR(road=LQR_QC_ROAD)
    ev = _no_warnings(lambda: obj.evaluate(X))
    np.testing.assert_array_equal(ev.stable, [True, False, True])
    assert ev.J[1] == UNSTABLE_COST
    assert np.isfinite(ev.J).all() and np.isfinite(ev.g).all()
    np.testing.assert_allclose(ev.J[[0, 2]], obj.evaluate(X[[0, 2]]).J, rtol=1e-12)


def test_constructed_positive_eigenvalue_is_unstable(monkeypatch):
    """A system whose A has a positive real eigenvalue by construction (dataclasses.replace)."""
    obj = QuarterCarCB(("ks", "cs"), comfort="unweighted", road=QC_ROAD)

    def divergent(*args, **kwargs):
        sys_ = quarter_car(*args, **kwargs)
        A = sys_.A.copy()
        A[0, 1, 0] = +abs(A[0, 1, 0])       # design 0: sprung spring pushes away: divergent
        return dataclasses.replace(sys_, A=A)

    monkeypatch.setattr(O, "quarter_car", divergent)
    X = np.array([[35000.0, 1000.0], [40000.0, 1500.0]])
    assert divergent(ks=X[:, 0], cs=X[:, 1]).eigenvalues()[0].real.max() > 0
    ev = _no_warnings(lambda: obj.evaluate(X))
    np.testing.assert_array_equal(ev.stable, [False, True])
    assert ev.J[0] == UNSTABLE_COST and np.isfinite(ev.J[1]) and ev.J[1] < 1e6


# Regression (fixed; objectives.combine_constraints): with alpha = 0 an unstable design gives 0 * inf in
# ``alpha * np.maximum(G, 0).sum(axis=1)`` -> RuntimeWarning "invalid value encountered in
# multiply" (an error under this project's filterwarnings=error); the NaN is then replaced by
# UNSTABLE_COST, but the warning escapes.
def test_zero_alpha_with_unstable_design_does_not_warn():
    X = np.vstack([QC_UNSTABLE, QC_DESIGN])
    ev = _no_warnings(lambda: QuarterCarCB(comfort="unweighted", road=QC_ROAD, alpha=0.0).evaluate(X))
    assert ev.J[0] == UNSTABLE_COST and ev.J[1] == ev.f[1]


# Regression (fixed; objectives._LQR.evaluate): a zero LQR weight (allowed: weights must be >= 0) times the
# infinite RMS of an unstable design gives 0 * inf -> RuntimeWarning (an error under
# filterwarnings=error).
def test_zero_lqr_weight_with_unstable_design_does_not_warn():
    X = np.array([QC_UNSTABLE[2:], [227.13, 1.2, 5878.56]])
    obj = QuarterCarLQR(road=LQR_QC_ROAD, weights={"force_qc": 0.0})
    ev = _no_warnings(lambda: obj.evaluate(X))
    assert ev.J[0] == UNSTABLE_COST and np.isfinite(ev.J[1])


# ---------------------------------------------------------------------------------------------
# 5. published designs and design_vector

def test_published_designs_as_printed():
    d = published_designs()
    qc, fc = d["quarter_car"], d["full_car"]
    assert qc["ga_lqr"] == {"kp": 227.13, "ki": 1.20, "kd": 5878.56}
    assert (qc["ga_cb"]["ks"], qc["ga_cb"]["cs"]) == (73462, 2578)
    assert (qc["ga_cb"]["kp"], qc["ga_cb"]["ki"], qc["ga_cb"]["kd"]) == (12225, 22241, 841.7)
    assert fc["ga_cb"] == FC_PUBLISHED_CB
    assert fc["ga_lqr"]["kp_fl"] == 54925
    assert [fc["ga_lqr"][f"kp_{c}"] for c in CORNERS] == [54925, 77573, 75900, 44412]
    assert [fc["ga_lqr"][f"ki_{c}"] for c in CORNERS] == [14983, 28774, 35196, 61465]
    assert [fc["ga_lqr"][f"kd_{c}"] for c in CORNERS] == [4110, 6119, 1509, 1491]


def test_design_vector_orders_by_objective_variables():
    d = published_designs()
    obj = QuarterCarCB(("kd", "ks", "ki"), comfort="unweighted")
    np.testing.assert_array_equal(obj.design_vector({k: d["quarter_car"]["ga_cb"][k]
                                                     for k in ("ks", "ki", "kd")}),
                                  [841.7, 73462, 22241])
    # names a design leaves out: the vehicle's springs and dampers, zero gains
    obj = QuarterCarCB(comfort="unweighted")
    x = obj.design_vector(d["quarter_car"]["ga_lqr"])
    np.testing.assert_array_equal(x, [35000, 1000, 227.13, 1.20, 5878.56])
    np.testing.assert_array_equal(obj.design_vector({}), [35000, 1000, 0, 0, 0])
    fl = FullCarLQR()
    x = fl.design_vector(d["full_car"]["ga_lqr"])
    np.testing.assert_array_equal(x[:6], [54925, 14983, 4110, 77573, 28774, 6119])
    np.testing.assert_array_equal(x[-3:], [44412, 61465, 1491])
    assert fl.variables[:3] == ("kp_fl", "ki_fl", "kd_fl")


def test_design_vector_rejects_unknown_names_and_values_out_of_range():
    with pytest.raises(ValueError, match=r"design names unknown variable\(s\) \['ksf'\]"):
        QuarterCarCB(comfort="unweighted").design_vector({"ksf": 1.0})
    with pytest.raises(ValueError, match=r"unknown variable\(s\) \['ks'\]"):
        QuarterCarLQR().design_vector({"ks": 35000.0, "kp": 1.0})
    with pytest.raises(ValueError, match=r"design variable 'kp' must be in \[0, 1e6\] N/m; "
                                         r"got \[6.8e\+29\]"):
        QuarterCarLQR().design_vector({"kp": 6.8e29})


def test_model_keywords_and_system_of_a_design_vector():
    d = published_designs()["full_car"]["ga_cb"]
    obj = FullCarCB(comfort="unweighted")
    kw = obj.model_keywords(obj.design_vector(d))
    np.testing.assert_array_equal(kw["kp"], [[d[f"kp_{c}"] for c in CORNERS]])
    np.testing.assert_array_equal(kw["ksr"], [d["ksr"]])
    direct = full_car(**kw)
    np.testing.assert_array_equal(obj.system(obj.design_vector(d)).A, direct.A)
    gains_only = FullCarCB(("kd_rr",), comfort="unweighted").model_keywords([[5.0]])
    np.testing.assert_array_equal(gains_only["kd"], [[0, 0, 0, 5.0]])
    assert set(gains_only) == {"kp", "ki", "kd"}


def test_paper_quarter_car_cb_design_pays_g6():
    d = published_designs()["quarter_car"]["ga_cb"]
    fd = damped_frequency(73462.0, 2578.0, QC["ms"], QC["kt"])
    assert fd > F_HIGH
    assert 1.8 < fd < 1.9
    obj = QuarterCarCB(comfort="unweighted", road=QC_ROAD)
    ev = obj.evaluate(obj.design_vector(d))
    np.testing.assert_allclose(col(ev, "g6")[0], fd - F_HIGH, rtol=1e-12)
    assert ev.J[0] - ev.f[0] >= ALPHA * (fd - F_HIGH) * (1 - 1e-12)


# ---------------------------------------------------------------------------------------------
# 6. input validation

@pytest.mark.parametrize("X", [np.zeros((3, 4)), np.zeros(4), np.zeros((2, 5, 1)),
                               np.zeros((2, 6))], ids=["cols", "1d", "3d", "extra"])
def test_wrong_population_shape(X):
    with pytest.raises(ValueError, match=r"shape \(N, 5\)"):
        QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(X)


@pytest.mark.parametrize("make,n", [(lambda: QuarterCarLQR(road=LQR_QC_ROAD), 3),
                                    (lambda: FullCarLQR(road=FC_ROAD), 12),
                                    (lambda: FullCarCB(comfort="unweighted", road=FC_ROAD), 16)],
                         ids=["qc_lqr", "fc_lqr", "fc_cb"])
def test_wrong_population_shape_other_objectives(make, n):
    with pytest.raises(ValueError, match=rf"shape \(N, {n}\)"):
        make()(np.ones((2, n + 1)))


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_non_finite_design_is_rejected(bad):
    X = np.vstack([QC_DESIGN, QC_DESIGN])
    X[1, 3] = bad
    with pytest.raises(ValueError, match=r"design variable 'ki' must be in \[0, 1e6\]"):
        QuarterCarCB(comfort="unweighted", road=QC_ROAD).evaluate(X)
    with pytest.raises(ValueError, match=r"design variable 'ki' must be in"):
        QuarterCarLQR(road=LQR_QC_ROAD).evaluate([[1.0, bad, 1.0]])


@pytest.mark.parametrize("make", [QuarterCarCB, QuarterCarLQR, FullCarCB, FullCarLQR])
def test_gains_beyond_the_range_are_rejected_not_scored(make):
    """Regression: with gains of 1e24 the objectives returned NaN and inf costs; now a design
    outside the physical range is an error that names the variable and the range."""
    objective = make()
    X = objective.design_vector({})[None, :].repeat(2, axis=0)
    k = [objectives_kind(v) for v in objective.variables].index("kp")
    X[1, k] = 1e24
    with pytest.raises(ValueError, match=r"design variable '%s' must be in \[0, 1e6\] N/m; "
                                         r"got \[1e\+24\]" % objective.variables[k]):
        objective(X)


def test_unknown_and_duplicate_variables():
    with pytest.raises(ValueError, match="variables.*'kq'"):
        QuarterCarCB(("ks", "kq"), comfort="unweighted")
    with pytest.raises(ValueError, match="distinct.*'kp', 'kp'"):
        QuarterCarCB(("kp", "kp"), comfort="unweighted")
    with pytest.raises(ValueError, match="variables"):
        QuarterCarCB((), comfort="unweighted")
    with pytest.raises(ValueError, match="variables.*'ksx'"):
        FullCarCB(("ksf", "ksx"), comfort="unweighted")
    with pytest.raises(ValueError, match="distinct"):
        FullCarCB(("ksf", "ksf"), comfort="unweighted")


# Regression (fixed; FullCarCB.__init__): a duplicated variable is reported as
# "variables must be distinct names from (...); got []" -- the list printed is the (empty) list
# of unknown names, so the message does not say which name is duplicated and reads as if no
# variables were given. (QuarterCarCB prints the variables it got.)
def test_full_car_duplicate_variable_message_names_the_duplicate():
    with pytest.raises(ValueError) as info:
        FullCarCB(("ksf", "kp_fl", "kp_fl"), comfort="unweighted")
    assert "kp_fl" in str(info.value).split("; got")[-1]


@pytest.mark.parametrize("cls", [QuarterCarCB, FullCarCB])
@pytest.mark.parametrize("alpha", [-1.0, np.nan, np.inf])
def test_bad_alpha(cls, alpha):
    with pytest.raises(ValueError, match="'alpha'"):
        cls(alpha=alpha)


def test_unknown_constraint_names():
    with pytest.raises(ValueError, match=r"unknown constraint.*'g9'"):
        QuarterCarCB(comfort="unweighted", constraints=["g1", "g9"])
    with pytest.raises(ValueError, match=r"unknown constraint.*'g25'"):
        FullCarCB(comfort="unweighted", constraints=["g25"])


def test_lqr_weight_validation():
    with pytest.raises(ValueError, match=r"unknown LQR weight.*'zs_jerk'"):
        QuarterCarLQR(weights={"zs_jerk": 1.0})
    with pytest.raises(ValueError, match=r"unknown LQR weight.*'force_qc'"):
        FullCarLQR(weights={"force_qc": 1.0})
    with pytest.raises(ValueError, match=r"'travel_qc' must be a number in \[0, 1e12\]"):
        QuarterCarLQR(weights={"travel_qc": -1.0})
    with pytest.raises(ValueError, match=r"'force_rl' must be a number in \[0, 1e12\]"):
        FullCarLQR(weights={"force_rl": -1e-6})
    with pytest.raises(ValueError, match=r"'zs_acc' must be a number in"):
        QuarterCarLQR(weights={"zs_acc": np.nan})
    with pytest.raises(ValueError, match=r"'lqr_weights' must be a dict"):
        QuarterCarLQR(weights=[1.0])


@pytest.mark.parametrize("bounds, pattern", [
    ({"kq": [1, 2]}, r"'bounds' names unknown variable\(s\) \['kq'\]"),
    ({"kp": [5, 1]}, r"'bounds' for 'kp' must be \[low, high\] with low < high, both in "
                     r"\[0, 1e6\] N/m; got \[5, 1\]"),
    ({"kp": [1, 1e30]}, r"'bounds' for 'kp' must be .*; got \[1, 1e\+30\]"),
    ({"ks": [1, 2, 3]}, r"'bounds' for 'ks' must be \[low, high\]"),
    ({"kd": "wide"}, r"'bounds' for 'kd' must be \[low, high\]"),
    ([1, 150000], r"'bounds' must be a dict of variable -> \[low, high\]"),
])
def test_bad_bounds_are_rejected_when_the_objective_is_made(bounds, pattern):
    with pytest.raises(ValueError, match=pattern):
        QuarterCarCB(comfort="unweighted", bounds=bounds)


def test_bounds_override_by_kind_and_by_name():
    lo, hi = FullCarLQR(bounds={"ki": [1, 500], "ki_rr": [2, 600]}).bounds()
    names = FullCarLQR().variables
    assert [lo[names.index(f"ki_{c}")] for c in CORNERS] == [1, 1, 1, 2]
    assert [hi[names.index(f"ki_{c}")] for c in CORNERS] == [500, 500, 500, 600]
    assert hi[names.index("kp_fl")] == 150000


QC_STAGES = {"1 passive": ["ks", "cs"], "2 PID": ["kp", "ki", "kd"],
             "3 all": ["ks", "cs", "kp", "ki", "kd"]}


@pytest.mark.parametrize("bounds, passive, pid", [
    ({"kp": [0, 1000]}, {}, {"kp": [0, 1000]}),
    ({"ks": [10000, 20000]}, {"ks": [10000, 20000]}, {}),
    ({"ks": [20000, 30000], "kd": [1, 100]}, {"ks": [20000, 30000]}, {"kd": [1, 100]}),
])
def test_bounds_of_a_staged_run_go_to_the_stages_that_have_the_variable(bounds, passive, pid):
    """Notebooks 03 and 06 (issue 22): one `bounds` override, each stage its own entries;
    every stage's objective is then made with them, and the combined stage takes them all."""
    by_stage = O.stage_bounds(bounds, QC_STAGES)
    assert by_stage == {"1 passive": passive, "2 PID": pid, "3 all": bounds}
    for stage, variables in QC_STAGES.items():
        lo, hi = QuarterCarCB(variables, bounds=by_stage[stage]).bounds()
        for v, low, high in zip(variables, lo, hi):
            assert [low, high] == list(bounds.get(v, O.BOUNDS[v])), (stage, v)


@pytest.mark.parametrize("bounds, pattern", [
    # the real cause, not "unknown variable kp" from the passive stage
    ({"ks": [1000, 1.0e12], "kp": [1, 1.0e12]}, r"'bounds' for 'ks' must be \[low, high\] with "
                                               r"low < high, both in \[100, 1e7\] N/m"),
    ({"kp": [1, 1.0e12]}, r"'bounds' for 'kp' must be .* both in \[0, 1e6\] N/m"),
    ({"ksf": [20000, 30000]}, r"'bounds' names unknown variable\(s\) \['ksf'\]"),
])
def test_bounds_of_a_staged_run_refused_only_for_their_real_cause(bounds, pattern):
    with pytest.raises(ValueError, match=pattern):
        O.stage_bounds(bounds, QC_STAGES)


def test_full_car_stage_bounds_by_kind_reach_every_corner():
    variables = FullCarCB.allowed
    by_stage = O.stage_bounds({"kp": [1, 50000], "ks": [20000, 60000]},
                            {"passive": variables[:4], "all": variables})
    assert by_stage["passive"] == {"ks": [20000, 60000]}
    lo, hi = FullCarCB(variables, bounds=by_stage["all"]).bounds()
    assert [hi[variables.index(f"kp_{c}")] for c in CORNERS] == [50000] * 4
    assert hi[variables.index("ksr")] == 60000 and lo[variables.index("csf")] == O.BOUNDS["cs"][0]


# ---------------------------------------------------------------------------------------------
# 7. the objectives that mean what the paper says (issue 10): weighted comfort, closed-loop
#    frequencies, the horizon-free LQR cost, the two variants

def test_weighted_comfort_is_the_iso_weighted_rms_of_the_acceleration():
    """f (and g1) default to the RMS of the Wk-weighted acceleration: the ISO filter appended
    to the model. Checked against ``comfort.filter_signal`` applied to the simulated
    acceleration samples (a first-order hold on them, so not exact between samples: agreement
    to 1e-4, measured 3e-6); ``comfort="unweighted"`` is the plain RMS."""
    from suspension_helpers import comfort, metrics

    for obj, unweighted, name in ((QuarterCarCB(), QuarterCarCB(comfort="unweighted"), "zs_acc"),
                                  (FullCarCB(), FullCarCB(comfort="unweighted"), "z_acc")):
        X = np.vstack([obj.design_vector({}), obj.design_vector(
            published_designs()["quarter_car" if name == "zs_acc" else "full_car"]["ga_cb"])])
        res = simulate(obj.system(X), obj.road, outputs=[name])
        weighted = comfort.rms(comfort.filter_signal("Wk", res[name], obj.road.dt))
        np.testing.assert_allclose(obj.evaluate(X).f, weighted, rtol=1e-4)
        np.testing.assert_allclose(unweighted.evaluate(X).f, metrics.rms(res, name), rtol=1e-12)
        assert np.all(weighted < 0.6 * metrics.rms(res, name))   # the slow bump is weighted down


def _damped(k, c, m, kt=None):
    """The paper's section 4.2 formulas, typed here: ride rate k kt/(k + kt) (or k alone for
    pitch and roll stiffness), fn = sqrt(RR/m)/2pi, zeta = c/sqrt(4 k m), fd = fn sqrt(1 - zeta^2)
    (0 for zeta >= 1)."""
    rr = k if kt is None else k * kt / (k + kt)
    fn = np.sqrt(rr / m) / (2 * np.pi)
    zeta = c / np.sqrt(4 * (k if kt is None else k) * m) if kt is not None else c / (2 * np.sqrt(rr * m))
    return fn * np.sqrt(max(0.0, 1 - zeta ** 2))


def test_closed_loop_frequencies_are_the_equivalent_suspension():
    """``frequencies="closed_loop"``: g6 (quarter car) and g15-g20 (full car) take the section
    4.2 formulas on the closed loop's equivalent suspension, each corner's Ks + Kp and Cs + Kd
    (docs/decisions.md §6); typed here from the formulas. With zero gains they are the printed
    variant's; a stiff PID (Kp 150000) moves the body out of the window, which the printed
    variant (the passive Ks) cannot see."""
    closed = QuarterCarCB(frequencies="closed_loop", constraints=["g6"], alpha=1.0)
    printed = QuarterCarCB(constraints=["g6"], alpha=1.0)
    X = np.array([[35000.0, 1000.0, 0.0, 0.0, 0.0], [35000.0, 1000.0, 150000.0, 1.0, 1.0],
                  [50000.0, 2000.0, 3000.0, 5000.0, 900.0]])
    window = lambda f: max(0.0, F_LOW - f) + max(0.0, f - F_HIGH)   # noqa: E731
    for x, g in zip(X, col(closed.evaluate(X), "g6")):
        assert g == pytest.approx(window(_damped(x[0] + x[2], x[1] + x[4], QC["ms"], QC["kt"])),
                                  rel=1e-12, abs=1e-15)
    assert col(printed.evaluate(X), "g6")[0] == col(closed.evaluate(X), "g6")[0] == 0.0
    assert col(printed.evaluate(X), "g6")[1] == 0.0          # the passive Ks is in the window
    assert col(closed.evaluate(X), "g6")[1] > 0.9             # Ks + Kp: 3.4 Hz

    full = FullCarCB(frequencies="closed_loop", constraints=["g15", "g16", "g18", "g19", "g20"],
                     alpha=1.0)
    d = FC_PUBLISHED_CB
    mf, mr = FC["ms"] * FC["b"] / (FC["a"] + FC["b"]) / 2, FC["ms"] * FC["a"] / (FC["a"] + FC["b"]) / 2
    ks = {c: (d["ksf"] if c[0] == "f" else d["ksr"]) + d[f"kp_{c}"] for c in CORNERS}
    cs = {c: (d["csf"] if c[0] == "f" else d["csr"]) + d[f"kd_{c}"] for c in CORNERS}
    fd = {c: _damped(ks[c], cs[c], mf if c[0] == "f" else mr, FC["kt"]) for c in CORNERS}
    rr = {c: ks[c] * FC["kt"] / (ks[c] + FC["kt"]) for c in CORNERS}
    arm = {"fl": FC["a"], "fr": FC["a"], "rl": FC["b"], "rr": FC["b"]}
    pitch = _damped(sum(rr[c] * arm[c] ** 2 for c in CORNERS), sum(cs[c] * arm[c] ** 2 for c in CORNERS), FC["iyy"])
    roll = _damped(sum(rr[c] * (FC["w"] / 2) ** 2 for c in CORNERS),
                   sum(cs[c] * (FC["w"] / 2) ** 2 for c in CORNERS), FC["ixx"])
    ev = full.evaluate(full.design_vector(d)[None])
    assert col(ev, "g15")[0] == pytest.approx(window(fd["fl"]) + window(fd["fr"]), abs=1e-12)
    assert col(ev, "g16")[0] == pytest.approx(window(fd["rl"]) + window(fd["rr"]), abs=1e-12)
    assert col(ev, "g18")[0] == pytest.approx(max(0, fd["rl"] - fd["fl"]) + max(0, fd["rr"] - fd["fr"]),
                                              abs=1e-12)
    assert col(ev, "g19")[0] == pytest.approx(window(pitch), abs=1e-12)
    assert col(ev, "g20")[0] == pytest.approx(window(roll), abs=1e-12)


def test_closed_loop_frequencies_move_smoothly_where_mode_picking_jumps():
    """The physical g6 must not jump under a small change of the design (issue: the quarter
    car's physical optimum met the window "by a fluke of mode picking": -5 % or +4 % on the
    damper moved the picked mode to 2.79 or 2.01 Hz). Over a sweep of the damper in 0.1 %
    steps around that design, the equivalent-suspension frequency never moves by more than
    0.05 Hz a step, while the closed loop's picked body mode (metrics.body_modes) jumps."""
    from suspension_helpers import metrics

    objective = QuarterCarCB(variant="physical")
    cs = 5297.87 * np.exp(np.linspace(np.log(0.9), np.log(1.1), 200))
    X = np.column_stack([np.full(cs.size, 15000.0), cs, np.ones(cs.size), np.ones(cs.size),
                         np.ones(cs.size)])
    system = objective.system(X)
    smooth = metrics.closed_loop_frequencies(system)["body"]
    picked = metrics.body_modes(system)["body"][0]
    assert np.abs(np.diff(smooth)).max() < 0.05
    assert np.abs(np.diff(picked)).max() > 0.5           # the picking this replaces


def test_mode_margins_against_the_characteristic_polynomial():
    """models.mode_margins on the passive quarter car: the roots of its characteristic
    polynomial det(M s^2 + C s + K) = 0, expanded by hand here (an oracle independent of the
    state-space assembly and of numpy's eig on it), give the same slowest decay rate and
    smallest damping ratio; a PID integral mode decays at about Ki / (Ks + Kp), as the
    thresholds' comment says."""
    from suspension_helpers.models import mode_margins

    ms, mu, ks, cs, kt, ct = (QC[k] for k in ("ms", "mu", "ks", "cs", "kt", "ct"))
    roots = np.roots([ms * mu, ms * (cs + ct) + mu * cs, ms * (ks + kt) + mu * ks + cs * ct,
                      cs * kt + ct * ks, ks * kt])
    m = mode_margins(quarter_car())
    assert m["decay_rate"][0] == pytest.approx(np.min(-roots.real), rel=1e-9)
    assert m["damping_ratio"][0] == pytest.approx(np.min(-roots.real / np.abs(roots)), rel=1e-9)
    assert not m["near_boundary"][0]
    for ki, kp in ((1.0, 1.0), (350.0, 1000.0), (30.0, 20000.0)):
        decay = mode_margins(quarter_car(kp=kp, ki=ki, kd=500.0))["decay_rate"][0]
        assert decay == pytest.approx(ki / (ks + kp), rel=0.02)


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_every_design_failing_the_stability_rule_is_near_the_boundary(model):
    """mode_margins flags near_boundary from the decay rates alone: every design that fails
    the stability rule (system.stable(), its own eigenvalue solve) is among them, over random
    designs within Table 1's bounds and some made unstable on purpose (soft, lightly damped
    and Ki far above Kp and Kd)."""
    from suspension_helpers.models import MIN_DAMPING_RATIO, MIN_MODE_DECAY_RATE, mode_margins

    rng = np.random.default_rng(3)
    n = 60
    ki = rng.uniform(1, 150000, (n, 4))
    kp, kd = rng.uniform(1, 150000, (n, 4)), rng.uniform(1, 150000, (n, 4))
    ks, cs = rng.uniform(15000, 80000, n), rng.uniform(400, 5500, n)
    ks[:10], cs[:10], kp[:10], ki[:10], kd[:10] = 15000, 400, 1, 150000, 1   # these lose stability
    if model == "quarter":
        system = quarter_car(ks=ks, cs=cs, kp=kp[:, 0], ki=ki[:, 0], kd=kd[:, 0])
    else:
        system = full_car(ksf=ks, ksr=ks, csf=cs, csr=cs, kp=kp, ki=ki, kd=kd)
    m = mode_margins(system)
    stable = system.stable()
    assert (~stable).sum() >= 3
    assert np.all(m["near_boundary"][~stable])
    expected = ~stable | (m["decay_rate"] < MIN_MODE_DECAY_RATE) | (m["damping_ratio"] < MIN_DAMPING_RATIO)
    assert np.array_equal(m["near_boundary"], expected)


def test_mode_constraints_in_the_physical_variant_only():
    """g_damping and g_decay (MODE_CONSTRAINTS) join the physical variant's constraints, at
    their thresholds (damping ratio 0.1, decay rate 0.01 /s), and the printed variant's list is
    the paper's; the printed quarter-car GA-CB optimum of the earlier references (a 2.48 Hz
    body mode with damping ratio 4e-5) violates g_damping by about 0.1; on the LQR cost a
    violation adds MODE_PENALTY times it."""
    from suspension_helpers.models import MIN_DAMPING_RATIO, MIN_MODE_DECAY_RATE

    assert (MIN_DAMPING_RATIO, MIN_MODE_DECAY_RATE) == (0.1, 0.01)
    assert "g_damping" not in QuarterCarCB().constraints
    physical = QuarterCarCB(variant="physical")
    assert physical.constraints[-2:] == ["g_damping", "g_decay"]
    assert FullCarCB(variant="physical").constraints[-2:] == ["g_damping", "g_decay"]
    ringing = np.array([[40245.1, 400.0, 150000.0, 97675.1, 1.0]])
    assert col(physical.evaluate(ringing), "g_damping")[0] == pytest.approx(0.1, abs=1e-3)
    lqr_printed, lqr_physical = QuarterCarLQR(cost_horizon="infinite"), QuarterCarLQR(variant="physical")
    creeping = np.array([[1.0, 1.0, 12008.7]])                # Ki = 1: decays at 2.9e-5 /s
    ev = lqr_physical.evaluate(creeping)
    g_decay = ev.g[0, ev.constraint_names.index("g_decay")]
    assert g_decay == pytest.approx(0.01 - 1 / 35001, rel=1e-3)
    assert ev.J[0] == pytest.approx(lqr_printed(creeping)[0] + O.MODE_PENALTY * g_decay, rel=1e-9)
    assert ev.f[0] == pytest.approx(lqr_printed(creeping)[0], rel=1e-12)


@pytest.mark.parametrize("design", [[40245.1, 400.0, 150000.0, 97675.1, 1.0],   # rings on
                                    [35000.0, 1000.0, 0.0, 0.0, 0.0]])         # passive
def test_physical_comfort_counts_the_whole_response(design):
    """With cost_horizon="infinite" (the physical variant) f is the Wk-weighted acceleration's
    energy over the whole response, the 10 s run and its exact tail, over the run's samples.
    The tail from 10 s on must equal a simulation from 10 s to 300 s plus the tail from 300 s
    on (nothing for the passive car; for the ringing design, whose mode decays at 6.7e-4 /s,
    two thirds of its energy is still to come at 300 s)."""
    from suspension_helpers.models import with_weighting

    short = QuarterCarCB(variant="physical")
    run_only = QuarterCarCB(variant="physical", cost_horizon="run")
    x = np.array([design])
    settings = short.road.settings.replace(horizon=300.0)
    long_road = quarter_car_road(settings)
    weighted = with_weighting(short.system(x), "zs_acc", "Wk")
    energy = float(np.sum(simulate(weighted, long_road, outputs=["zs_acc_Wk"])["zs_acc_Wk"] ** 2))
    n = short.road.t.size
    f_whole, f_run = short.evaluate(x).f[0], run_only.evaluate(x).f[0]
    assert f_whole >= f_run
    tail_after_300 = QuarterCarCB(variant="physical", road=long_road).evaluate(x).f[0] ** 2 * long_road.t.size - energy
    assert f_whole ** 2 * n == pytest.approx(energy + tail_after_300, rel=1e-6)
    if design[2] == 0.0:
        assert f_whole == pytest.approx(f_run, rel=1e-3)      # the passive car has settled by 10 s
    else:
        assert f_whole > 1.2 * f_run                           # nearly half the energy comes later


@pytest.mark.parametrize("make, design", [
    (QuarterCarLQR, {"kp": 5000.0, "ki": 500.0, "kd": 2000.0}),
    (QuarterCarLQR, {"kp": 12225.0, "ki": 22241.0, "kd": 841.7}),
    (FullCarLQR, published_designs()["full_car"]["ga_lqr"]),
])
def test_horizon_free_lqr_cost_equals_a_long_simulation(make, design):
    """``cost_horizon="infinite"``: the run's cost plus the exact tail ``dt x_T' P x_T`` equals
    the cost summed over a 200 s run (the modes of these designs have decayed by then) to
    1e-6; the tail is what the 10 s cost leaves out."""
    short = make(cost_horizon="infinite")
    x = short.design_vector(design)
    settings = short.road.settings.replace(horizon=200.0)
    road = (quarter_car_road(settings) if make is QuarterCarLQR
            else full_car_road(settings, wheelbase=FC["a"] + FC["b"]))
    long = make(road=road)
    assert short(x)[0] == pytest.approx(long(x)[0], rel=1e-6)
    assert make()(x)[0] < short(x)[0]                          # the tail is positive


def test_the_tail_pays_for_a_slow_mode():
    """An integral gain on its lower bound and little else leaves a slow mode; over the
    horizon the cost barely sees it, the horizon-free cost does."""
    x = np.array([[1.0, 1.0, 12008.7], [1.0, 1.0, 1.0]])
    run, infinite = QuarterCarLQR().evaluate(x).J, QuarterCarLQR(cost_horizon="infinite").evaluate(x).J
    assert np.all(infinite >= run)
    assert infinite[1] - run[1] > 10 * (infinite[0] - run[0])


def test_variants_set_the_options_and_explicit_options_win():
    printed, physical = QuarterCarCB(), QuarterCarCB(variant="physical")
    assert (printed.comfort, printed.wheel_constraint, printed.frequencies) == (
        "weighted", "printed", "passive")
    assert (physical.comfort, physical.wheel_constraint, physical.frequencies) == (
        "weighted", "road", "closed_loop")
    mixed = FullCarCB(variant="physical", wheel_constraint="printed", comfort="unweighted")
    assert (mixed.comfort, mixed.wheel_constraint, mixed.frequencies) == (
        "unweighted", "printed", "closed_loop")
    assert QuarterCarLQR().cost_horizon == "run"
    assert FullCarLQR(variant="physical").cost_horizon == "infinite"
    assert O.VARIANTS["printed"]["comfort"] == O.VARIANTS["physical"]["comfort"] == "weighted"


@pytest.mark.parametrize("make, kwargs, pattern", [
    (QuarterCarCB, dict(variant="paper"), r"parameter 'variant' must be one of \('printed', "
                                          r"'physical'\); got 'paper'"),
    (FullCarCB, dict(comfort="Wd"), r"parameter 'comfort' must be one of \('weighted', "
                                    r"'unweighted'\); got 'Wd'"),
    (QuarterCarCB, dict(frequencies="open_loop"), r"parameter 'frequencies' must be one of "
                                                  r"\('passive', 'closed_loop'\)"),
    (QuarterCarLQR, dict(cost_horizon=10.0), r"parameter 'cost_horizon' must be one of "
                                             r"\('run', 'infinite'\); got 10.0"),
    (FullCarLQR, dict(variant=None), r"parameter 'variant' must be one of"),
])
def test_bad_variant_and_option_names(make, kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        make(**kwargs)


# --------------------------------------------------------------------------
# the committed optima of notebooks 02, 03, 05, 06 (data/reference/)
# --------------------------------------------------------------------------

def _committed_optima():
    import json
    from pathlib import Path

    root = Path(__file__).resolve().parents[1] / "data" / "reference"
    for name, model in (("02_ga_lqr_quarter_car", "quarter"), ("03_ga_cb_quarter_car", "quarter"),
                        ("05_ga_lqr_full_car", "full"), ("06_ga_cb_full_car", "full")):
        results = json.loads((root / f"{name}.json").read_text(encoding="utf-8"))
        for label, design in results["optimised"].items():
            if label.startswith(("GA-LQR physical", "physical")):    # the printed ones are flagged
                yield pytest.param(name, model, label, design, results, id=f"{name[:2]}-{label}")


@pytest.mark.parametrize("name, model, label, design, results", list(_committed_optima()))
def test_committed_physical_optima_are_damped_decaying_and_over_by_the_horizon(
        name, model, label, design, results):
    """Every optimum of the physical variant that a notebook commits has every closed-loop mode
    damped (ratio >= 0.1) and decaying (>= 0.01 /s), and at most 1 % of its weighted
    acceleration energy after the horizon: recomputed here from the design, and the same as the
    notebook's table of modes. (The printed variant's optima are the paper's reading, flaws
    included: they are flagged in the reports, not held here.)"""
    from suspension_helpers import metrics
    from suspension_helpers.report import mode_table

    params = QuarterCarCB().params if model == "quarter" else FullCarCB().params
    if model == "full" and results["parameters"].get("rear_spring") == "38000":
        params = params.replace(ksr=38000.0)
    objective = (QuarterCarCB if model == "quarter" else FullCarCB)(params=params, variant="physical")
    table = metrics.compare_designs(objective, {label: design})
    row = mode_table(table).iloc[0]
    assert row["slowest decay rate [1/s]"] >= 0.01
    assert row["smallest damping ratio"] >= 0.1
    assert row["a_w energy after the horizon [%]"] <= 1.0
    committed = {k: v for k, v in results["modes"].items()
                 if "physical" in k and (k.startswith(label) or k.endswith(label.split(": ")[-1]))}
    assert committed, f"no row of {label} in the notebook's table of modes"
    for values in committed.values():
        assert values["near the stability boundary"] == "no"


def test_a_zero_gain_bound_is_refused_naming_bounds_when_the_gains_are_log_scaled():
    """{kp: [0, ...]} is within the physical range, but a log-scaled gene cannot start at 0:
    the physical variant's run says so, naming `bounds`, before its GA starts."""
    from suspension_helpers.ga import GAOptions

    objective = QuarterCarCB(["kp", "ki", "kd"], bounds={"kp": [0, 1000]}, variant="physical")
    with pytest.raises(ValueError, match=r"parameter 'bounds' for \['kp'\] must have a low bound "
                                         r"above 0 when the gains are searched on a log scale"):
        objective.optimise(GAOptions(population_size=4, max_generations=1, elite_count=1))
    run = objective.optimise(GAOptions(population_size=4, max_generations=1, elite_count=1, polish=False),
                             log_gains=False)
    assert 0 <= run.x[0] <= 1000
