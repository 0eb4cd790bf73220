"""Tests for suspension_helpers.simulation against independent oracles.

The oracles are written here, not taken from the package:

* the equations of motion, typed from the paper (eq. 2.1 for the quarter car, eq. 2.9 for the
  full car with the typo of eq. 2.11 corrected as in NOTES section 1) plus the PID force of
  NOTES section 4, ``Fa = -(Kp s + Ki int(s) + Kd s')`` acting +Fa on the body corner and -Fa on
  the wheel, integrated by ``scipy.integrate.solve_ivp(method="Radau")`` over the same
  piecewise-linear road, segment by segment so that every kink of the road is a step boundary;
* static equilibria solved by hand;
* symmetry (no roll from identical left and right inputs), and consistency between batched and
  single-design calls.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from suspension_helpers import (
    FullCarParameters,
    QuarterCarParameters,
    RoadSettings,
    UnstableDesignError,
    full_car,
    full_car_road,
    quarter_car,
    quarter_car_road,
    simulate,
    simulate_frame,
    simulate_peaks,
)
from suspension_helpers import metrics
from suspension_helpers.roads import RoadInput

CORNERS = ("fl", "fr", "rl", "rr")
LOWER = np.array([15000.0, 400.0, 1.0, 1.0, 1.0])          # paper Table 1: [Ks Cs Kp Ki Kd]
UPPER = np.array([80000.0, 5500.0, 150000.0, 150000.0, 150000.0])

# A short double bump (1 s per bump, dt = 2 ms) so that the oracle stays fast.
ORACLE_ROAD = RoadSettings(length=2.5, speed=2.5, spacing=1.25, start=0.5, horizon=4.0,
                           dt=0.002)


# ---------------------------------------------------------------------------------------------
# equations of motion typed from the paper (independent of suspension_helpers.models)

def qc_eom(p, kp=0.0, ki=0.0, kd=0.0):
    """Eq. (2.1) with the PID force; state [zs, zs', zu, zu', int(s)].

    Returns f(x, zr, zr_dot) -> (x', Fa).
    """
    ms, mu, ks, cs, kt, ct = p.ms, p.mu, p.ks, p.cs, p.kt, p.ct

    def f(x, zr, zr_dot):
        zs, vs, zu, vu, integral = x
        s, s_dot = zs - zu, vs - vu
        fa = -(kp * s + ki * integral + kd * s_dot)
        zs_dd = (-cs * (vs - vu) - ks * (zs - zu) + fa) / ms
        zu_dd = (cs * (vs - vu) + ks * (zs - zu) - ct * (vu - zr_dot[0]) - kt * (zu - zr[0])
                 - fa) / mu
        return np.array([vs, zs_dd, vu, zu_dd, s]), np.array([fa])

    return f


def fc_eom(p, kp=0.0, ki=0.0, kd=0.0):
    """Eq. (2.9) (typo of 2.11 corrected) with one PID per corner.

    State [Z, Z', theta, theta', phi, phi', Zu_fl, Zu_fl', ..., Zu_rr', I_fl, ..., I_rr].
    Returns f(x, zr, zr_dot) -> (x', Fa) with Fa per corner (fl, fr, rl, rr).
    """
    Ms, Mu, Ksf, Ksr, Csf, Csr = p.ms, p.mu, p.ksf, p.ksr, p.csf, p.csr
    Kt, Ct, Ixx, Iyy, a, b, w = p.kt, p.ct, p.ixx, p.iyy, p.a, p.b, p.w
    kp, ki, kd = (np.broadcast_to(np.asarray(g, float), (4,)) for g in (kp, ki, kd))

    def f(x, zr, zrd):
        Z, Zd, th, thd, ph, phd = x[:6]
        Zfl, Vfl, Zfr, Vfr, Zrl, Vrl, Zrr, Vrr = x[6:14]
        integral = x[14:18]
        # eq. (2.12): body corner displacements and velocities
        zs = np.array([Z - a * th + w / 2 * ph, Z - a * th - w / 2 * ph,
                       Z + b * th + w / 2 * ph, Z + b * th - w / 2 * ph])
        vs = np.array([Zd - a * thd + w / 2 * phd, Zd - a * thd - w / 2 * phd,
                       Zd + b * thd + w / 2 * phd, Zd + b * thd - w / 2 * phd])
        s = zs - np.array([Zfl, Zfr, Zrl, Zrr])
        s_dot = vs - np.array([Vfl, Vfr, Vrl, Vrr])
        F = -(kp * s + ki * integral + kd * s_dot)
        Ffl, Ffr, Frl, Frr = F
        Zdd = (-(2 * Ksf + 2 * Ksr) * Z - (2 * Csf + 2 * Csr) * Zd
               + (2 * a * Ksf - 2 * b * Ksr) * th + (2 * a * Csf - 2 * b * Csr) * thd
               + Ksf * Zfl + Csf * Vfl + Ksf * Zfr + Csf * Vfr
               + Ksr * Zrl + Csr * Vrl + Ksr * Zrr + Csr * Vrr
               + Ffl + Ffr + Frl + Frr) / Ms
        thdd = ((2 * a * Ksf - 2 * b * Ksr) * Z + (2 * a * Csf - 2 * b * Csr) * Zd
                - (2 * a ** 2 * Ksf + 2 * b ** 2 * Ksr) * th
                - (2 * a ** 2 * Csf + 2 * b ** 2 * Csr) * thd
                - a * Ksf * Zfl - a * Csf * Vfl - a * Ksf * Zfr - a * Csf * Vfr
                + b * Ksr * Zrl + b * Csr * Vrl + b * Ksr * Zrr + b * Csr * Vrr
                - a * Ffl - a * Ffr + b * Frl + b * Frr) / Iyy
        phdd = (-0.25 * w ** 2 * (2 * Ksf + 2 * Ksr) * ph
                - 0.25 * w ** 2 * (2 * Csf + 2 * Csr) * phd
                + 0.5 * w * Ksf * Zfl + 0.5 * w * Csf * Vfl
                - 0.5 * w * Ksf * Zfr - 0.5 * w * Csf * Vfr
                + 0.5 * w * Ksr * Zrl + 0.5 * w * Csr * Vrl
                - 0.5 * w * Ksr * Zrr - 0.5 * w * Csr * Vrr
                + 0.5 * w * (Ffl - Ffr + Frl - Frr)) / Ixx
        afl = (Ksf * Z + Csf * Zd - a * Ksf * th - a * Csf * thd
               + 0.5 * w * Ksf * ph + 0.5 * w * Csf * phd
               - (Ksf + Kt) * Zfl - (Csf + Ct) * Vfl + Kt * zr[0] + Ct * zrd[0] - Ffl) / Mu
        afr = (Ksf * Z + Csf * Zd - a * Ksf * th - a * Csf * thd
               - 0.5 * w * Ksf * ph - 0.5 * w * Csf * phd
               - (Ksf + Kt) * Zfr - (Csf + Ct) * Vfr + Kt * zr[1] + Ct * zrd[1] - Ffr) / Mu
        arl = (Ksr * Z + Csr * Zd + b * Ksr * th + b * Csr * thd
               + 0.5 * w * Ksr * ph + 0.5 * w * Csr * phd
               - (Ksr + Kt) * Zrl - (Csr + Ct) * Vrl + Kt * zr[2] + Ct * zrd[2] - Frl) / Mu
        arr = (Ksr * Z + Csr * Zd + b * Ksr * th + b * Csr * thd
               - 0.5 * w * Ksr * ph - 0.5 * w * Csr * phd
               - (Ksr + Kt) * Zrr - (Csr + Ct) * Vrr + Kt * zr[3] + Ct * zrd[3] - Frr) / Mu
        xdot = np.array([Zd, Zdd, thd, thdd, phd, phdd,
                         Vfl, afl, Vfr, afr, Vrl, arl, Vrr, arr, *s])
        return xdot, F

    return f


def integrate_oracle(f, n_states, road):
    """Integrate f over the sampled road with Radau, segment by segment.

    The road is piecewise linear between samples (np.interp of road.z); its velocity is the
    slope of each segment. Every sample where any wheel's slope changes is a segment boundary,
    so the integrator never steps across a kink. Within a segment f is affine in (x, t), and
    the right-hand side is evaluated as J x + g0 + g1 (t - t0) with J, g0, g1 read off f itself
    (exact, only faster than calling f at every stage).

    Returns the states X (T, n) and the right-limit road velocity per sample (wheels, T).
    """
    t, dt = road.t, road.dt
    n_w = road.z.shape[0]
    slope = np.zeros_like(road.z)
    slope[:, :-1] = np.diff(road.z, axis=1) / dt
    zero_w = np.zeros(n_w)
    zero_x = np.zeros(n_states)
    J = np.column_stack([f(e, zero_w, zero_w)[0] for e in np.eye(n_states)])
    change = np.flatnonzero(np.any(np.diff(slope[:, :-1], axis=1) != 0, axis=0)) + 1
    breaks = np.unique(np.concatenate([[0], change, [t.size - 1]]))
    X = np.zeros((t.size, n_states))
    x = np.zeros(n_states)
    for k0, k1 in zip(breaks[:-1], breaks[1:]):
        t0 = t[k0]
        v = slope[:, k0]
        z0 = np.array([np.interp(t0, t, road.z[i]) for i in range(n_w)])
        g0 = f(zero_x, z0, v)[0]
        g1 = f(zero_x, z0 + v, v)[0] - g0          # d/dt of the forcing (zr = z0 + v (t - t0))

        def rhs(tt, xx, g0=g0, g1=g1, t0=t0):
            return J @ xx + g0 + g1 * (tt - t0)

        sol = solve_ivp(rhs, (t[k0], t[k1]), x, method="Radau", rtol=1e-9, atol=1e-12,
                        t_eval=t[k0:k1 + 1], jac=J, max_step=dt)
        assert sol.success, sol.message
        X[k0:k1 + 1] = sol.y.T
        x = sol.y[:, -1]
    return X, slope


def oracle_signals(f, X, road, slope):
    """Derivatives, accelerations, jerks and forces at the samples, from the EOM.

    At a sample the road velocity jumps; the value used is that of the segment that starts
    there (the only difference it makes is Ct * jump / Mu, ~1e-5 of the peak acceleration).
    """
    zr = road.z
    xdot = np.empty_like(X)
    jerk = np.empty_like(X)
    forces = []
    n_w = zr.shape[0]
    for k in range(X.shape[0]):
        xdot[k], F = f(X[k], zr[:, k], slope[:, k])
        # f is linear in (x, zr, zr_dot): d/dt f = f(x', zr', 0) within a segment
        jerk[k] = f(xdot[k], slope[:, k], np.zeros(n_w))[0]
        forces.append(F)
    return xdot, jerk, np.array(forces)


def report(label, errors):
    """Print the worst error per kind of signal (shown with pytest -s)."""
    kinds = {"acc": "_acc", "jerk": "_jerk", "force": "force_"}
    worst = {}
    for name, e in errors.items():
        kind = next((k for k, tag in kinds.items() if tag in name), "displacement/travel")
        worst[kind] = max(worst.get(kind, 0.0), e)
    print(f"{label}: max error / peak vs solve_ivp: "
          + ", ".join(f"{k} {v:.1e}" for k, v in worst.items()))


def max_rel_error(got, want):
    scale = np.abs(want).max()
    assert scale > 0
    return np.abs(got - want).max() / scale


QC_CASES = {
    "passive": None,
    "pid_mid": (12225.0, 22241.0, 841.7),            # paper Table 3, GA-CB
    "pid_upper_bound": (150000.0, 150000.0, 150000.0),
}


@pytest.mark.parametrize("case", list(QC_CASES))
def test_quarter_car_matches_solve_ivp(case):
    p = QuarterCarParameters.from_table()
    gains = QC_CASES[case]
    road = quarter_car_road(ORACLE_ROAD)
    if gains is None:
        system = quarter_car(p)
        f = qc_eom(p)
    else:
        kp, ki, kd = gains
        system = quarter_car(p, kp=kp, ki=ki, kd=kd)
        f = qc_eom(p, kp, ki, kd)
    assert system.stable()[0]
    X, slope = integrate_oracle(f, 5, road)
    xdot, jerk, F = oracle_signals(f, X, road, slope)
    res = simulate(system, road)
    want = {
        "zs": X[:, 0], "zs_dot": X[:, 1], "zu": X[:, 2], "zu_dot": X[:, 3],
        "travel_qc": X[:, 0] - X[:, 2], "tyre_deflection_qc": X[:, 2] - road.z[0],
        "zs_acc": xdot[:, 1], "zu_acc": xdot[:, 3], "zs_jerk": jerk[:, 1],
        "zr_qc": road.z[0],
    }
    if gains is not None:
        want["force_qc"] = F[:, 0]
        want["int_travel_qc"] = X[:, 4]
    else:
        assert np.all(res["force_qc"] == 0)
    errors = {name: max_rel_error(res[name][0], sig) for name, sig in want.items()}
    report(f"QC {case}", errors)
    bad = {k: v for k, v in errors.items() if not v < 1e-3}
    assert not bad, bad


FC_CASES = {
    "passive": None,
    # different gains per corner, one gain of each kind at the paper's upper bound 150000
    "pid_mixed": ([28001.0, 6793.0, 28162.0, 150000.0],
                  [7261.0, 12257.0, 150000.0, 17675.0],
                  [3587.0, 150000.0, 6694.0, 1673.0]),
}


@pytest.mark.parametrize("case", list(FC_CASES))
def test_full_car_matches_solve_ivp(case):
    p = FullCarParameters.from_table()                   # Table 2 (Ksr = 3800 as printed)
    gains = FC_CASES[case]
    road = full_car_road(ORACLE_ROAD, wheelbase=p.a + p.b)
    if gains is None:
        system = full_car(p)
        f = fc_eom(p)
    else:
        system = full_car(p, kp=gains[0], ki=gains[1], kd=gains[2])
        f = fc_eom(p, *gains)
    assert system.stable()[0]
    X, slope = integrate_oracle(f, 18, road)
    xdot, jerk, F = oracle_signals(f, X, road, slope)
    res = simulate(system, road)
    a, b, h = p.a, p.b, p.w / 2
    Z, th, ph = X[:, 0], X[:, 2], X[:, 4]
    body = {"fl": Z - a * th + h * ph, "fr": Z - a * th - h * ph,
            "rl": Z + b * th + h * ph, "rr": Z + b * th - h * ph}
    want = {"z": Z, "theta": th, "phi": ph, "z_dot": X[:, 1],
            "z_acc": xdot[:, 1], "theta_acc": xdot[:, 3], "phi_acc": xdot[:, 5],
            "z_jerk": jerk[:, 1]}
    for i, c in enumerate(CORNERS):
        zu = X[:, 6 + 2 * i]
        want[f"zu_{c}"] = zu
        want[f"zu_{c}_acc"] = xdot[:, 7 + 2 * i]
        want[f"zs_{c}"] = body[c]
        want[f"travel_{c}"] = body[c] - zu
        want[f"tyre_deflection_{c}"] = zu - road.z[i]
        if gains is not None:
            want[f"force_{c}"] = F[:, i]
            want[f"int_travel_{c}"] = X[:, 14 + i]
        else:
            assert np.all(res[f"force_{c}"] == 0)
    errors = {name: max_rel_error(res[name][0], sig) for name, sig in want.items()}
    report(f"FC {case}", errors)
    bad = {k: v for k, v in errors.items() if not v < 1e-3}
    assert not bad, bad


# ---------------------------------------------------------------------------------------------
# steady states

def held_step_road(wheels, height=0.05, dt=0.01, horizon=40.0, rise=(10, 15)):
    """A road that rises linearly from 0 to ``height`` between two samples, then is held."""
    t = np.arange(int(round(horizon / dt)) + 1) * dt
    z1 = np.interp(np.arange(t.size), rise, [0.0, height])
    z = np.tile(z1, (len(wheels), 1))
    z_dot = np.zeros_like(z)
    z_dot[:, :-1] = np.diff(z, axis=1) / dt
    return RoadInput(t, z, z_dot, tuple(wheels), np.zeros(len(wheels)), float(t[rise[1]]))


def flat_road(wheels, dt=0.01, horizon=40.0):
    t = np.arange(int(round(horizon / dt)) + 1) * dt
    z = np.zeros((len(wheels), t.size))
    return RoadInput(t, z, z.copy(), tuple(wheels), np.zeros(len(wheels)), 0.0)


@pytest.mark.parametrize("gains", [None, (12225.0, 22241.0, 841.7), (1.0, 150000.0, 150000.0)])
def test_quarter_car_held_road_step_leaves_no_travel(gains):
    p = QuarterCarParameters.from_table()
    system = quarter_car(p) if gains is None else quarter_car(p, kp=gains[0], ki=gains[1],
                                                              kd=gains[2])
    road = held_step_road(("qc",), dt=0.02, horizon=200.0)   # slowest mode: ~ -0.12 1/s
    res = simulate(system, road)
    assert res.stable[0]
    assert np.abs(res["travel_qc"][0]).max() > 1e-3          # it did move
    assert abs(res["travel_qc"][0, -1]) < 1e-8
    assert abs(res["tyre_deflection_qc"][0, -1]) < 1e-8
    assert res["zs"][0, -1] == pytest.approx(0.05, abs=1e-8)
    assert res["zu"][0, -1] == pytest.approx(0.05, abs=1e-8)


def test_full_car_held_road_step_leaves_no_travel():
    p = FullCarParameters.from_table()
    road = held_step_road(CORNERS, dt=0.02, horizon=200.0)
    # PID: slowest closed-loop eigenvalue about -0.094 1/s
    for system in (full_car(p), full_car(p, kp=[20000, 10000, 5000, 30000],
                                         ki=[20000, 25000, 15000, 30000], kd=1500)):
        res = simulate(system, road)
        assert res.stable[0]
        for c in CORNERS:
            assert abs(res[f"travel_{c}"][0, -1]) < 1e-8, c
            assert abs(res[f"tyre_deflection_{c}"][0, -1]) < 1e-8, c
            assert res[f"zs_{c}"][0, -1] == pytest.approx(0.05, abs=1e-8)
        assert abs(res["theta"][0, -1]) < 1e-8 and abs(res["phi"][0, -1]) < 1e-8


def test_quarter_car_constant_force_static_travel():
    """A constant open-loop force F is internal: static travel F/Ks, no tyre deflection."""
    p = QuarterCarParameters.from_table()
    road = flat_road(("qc",))
    F = 300.0
    force = np.full(road.t.size, F)
    force[:5] = 0.0
    res = simulate(quarter_car(p), road, force=force)
    assert res["travel_qc"][0, -1] == pytest.approx(F / p.ks, rel=1e-7)
    assert abs(res["tyre_deflection_qc"][0, -1]) < 1e-9
    assert res["zs"][0, -1] == pytest.approx(F / p.ks, rel=1e-7)
    # the held force passes straight through (to rounding: the block inputs are factored)
    np.testing.assert_allclose(res["force_qc"][0, 5:], F, rtol=1e-12)
    np.testing.assert_allclose(res["force_qc"][0, :5], 0.0, atol=1e-12 * F)
    # proportional gain only adds stiffness: travel F / (Ks + Kp)
    res = simulate(quarter_car(p, kp=12225.0, ki=0.0, kd=841.7), road, force=force)
    assert res["travel_qc"][0, -1] == pytest.approx(F / (p.ks + 12225.0), rel=1e-7)
    # with integral action the travel returns to zero and the PID cancels F
    res = simulate(quarter_car(p, kp=12225.0, ki=22241.0, kd=841.7),
                   flat_road(("qc",), horizon=60.0), force=np.full(6001, F))
    assert abs(res["travel_qc"][0, -1]) < 1e-9
    assert abs(res["force_qc"][0, -1]) < 1e-6
    assert res["int_travel_qc"][0, -1] == pytest.approx(F / 22241.0, rel=1e-6)


@pytest.mark.parametrize("rear_spring", ["3800", "38000"])
def test_full_car_constant_force_static_equilibrium(rear_spring):
    """Static equilibrium under corner forces F_c, solved by hand.

    With g_c = F_c - ks_c s_c the net force of corner c on the body, body equilibrium
    (heave, pitch, roll) leaves only the warp pattern g = alpha (1, -1, -1, 1). The wheel gives
    kt zu_c = ks_c s_c - F_c = -g_c, and the body corners zs_c = s_c + zu_c must be those of a
    rigid body, i.e. have no warp: sum_c w_c zs_c = 0. Hence
    alpha = sum(w_c F_c / ks_c) / sum(1 / ks_c + 1 / kt).
    """
    p = FullCarParameters.from_table(rear_spring=rear_spring)
    F = np.array([300.0, -200.0, 150.0, 400.0])
    road = flat_road(CORNERS, horizon=60.0)
    force = np.tile(F[:, None], (1, road.t.size))
    res = simulate(full_car(p), road, force=force)
    ks = np.array([p.ksf, p.ksf, p.ksr, p.ksr])
    warp = np.array([1.0, -1.0, -1.0, 1.0])
    alpha = np.sum(warp * F / ks) / np.sum(1 / ks + 1 / p.kt)
    travel = (F - alpha * warp) / ks
    zu = -alpha * warp / p.kt
    assert abs(alpha) > 1.0                                   # the warp is really exercised
    for i, c in enumerate(CORNERS):
        assert res[f"travel_{c}"][0, -1] == pytest.approx(travel[i], rel=1e-7, abs=1e-12), c
        assert res[f"tyre_deflection_{c}"][0, -1] == pytest.approx(zu[i], rel=1e-6,
                                                                    abs=1e-12), c
        assert res[f"zs_{c}"][0, -1] == pytest.approx(travel[i] + zu[i], rel=1e-7), c
    # body pose from the corners (eq. 2.12)
    zs = travel + zu
    assert res["phi"][0, -1] == pytest.approx((zs[0] - zs[1]) / p.w, rel=1e-7)
    assert res["theta"][0, -1] == pytest.approx((zs[2] - zs[0]) / (p.a + p.b), rel=1e-7)


# ---------------------------------------------------------------------------------------------
# symmetry

@pytest.mark.parametrize("gains", [None, ([20000, 20000, 35000, 35000], [9000, 9000, 150000,
                                                                          150000],
                                          [3000, 3000, 1500, 1500])])
def test_identical_left_right_inputs_give_no_roll(gains):
    p = FullCarParameters.from_table(rear_spring="38000")
    road = full_car_road(left_right_delay=0.0, horizon=8.0, wheelbase=p.a + p.b)
    assert np.array_equal(road.z[0], road.z[1]) and np.array_equal(road.z[2], road.z[3])
    system = full_car(p) if gains is None else full_car(p, kp=gains[0], ki=gains[1],
                                                          kd=gains[2])
    res = simulate(system, road)
    heave = np.abs(res["z"][0]).max()
    assert heave > 0.01 and np.abs(res["theta"][0]).max() > 1e-3
    for roll, ref in (("phi", "z"), ("phi_dot", "z_dot"), ("phi_acc", "z_acc")):
        assert np.abs(res[roll][0]).max() <= 1e-12 * np.abs(res[ref][0]).max(), roll
    for left, right in (("fl", "fr"), ("rl", "rr")):
        scale = np.abs(res[f"travel_{left}"][0]).max()
        np.testing.assert_allclose(res[f"travel_{left}"][0], res[f"travel_{right}"][0],
                                   rtol=0, atol=1e-10 * scale)


def test_delayed_right_side_excites_roll():
    """Guard for the test above: with a left/right delay the roll is not small."""
    p = FullCarParameters.from_table(rear_spring="38000")
    res = simulate(full_car(p), full_car_road(horizon=8.0, wheelbase=p.a + p.b))
    assert np.abs(res["phi"][0]).max() > 1e-3


# ---------------------------------------------------------------------------------------------
# batched = single; simulate_peaks = simulate

def random_designs(rng, n, per_corner=False):
    X = LOWER + (UPPER - LOWER) * rng.random((n, 5))
    if not per_corner:
        return X
    gains = LOWER[2:, None, None] + (UPPER - LOWER)[2:, None, None] * rng.random((3, n, 4))
    return X, gains


def assert_same_signals(batch, single, i, rtol=1e-12):
    for name in batch.names:
        want = single[name][0]
        got = batch[name][i]
        scale = np.abs(want).max()
        assert np.abs(got - want).max() <= rtol * scale, (i, name)


def test_quarter_car_batched_equals_single_designs():
    p = QuarterCarParameters.from_table()
    X = random_designs(np.random.default_rng(7), 20)
    X[3] = [15000, 400, 1, 150000, 1]                        # unstable (see test_models)
    road = quarter_car_road(horizon=6.0)
    system = quarter_car(p, ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])
    batch = simulate(system, road)
    assert batch.signals.shape == (20, len(system.outputs), road.t.size)
    assert not batch.stable[3] and batch.stable.sum() >= 15
    for i in range(20):
        single = simulate(quarter_car(p, ks=X[i, 0], cs=X[i, 1], kp=X[i, 2], ki=X[i, 3],
                                      kd=X[i, 4]), road)
        assert single.stable[0] == batch.stable[i]
        if single.stable[0]:
            assert_same_signals(batch, single, i)
            assert_same_signals(batch, simulate(system.design(i), road), i)
        else:
            assert np.all(batch.signals[i] == 0)


def test_full_car_batched_equals_single_designs():
    p = FullCarParameters.from_table()
    X, (kp, ki, kd) = random_designs(np.random.default_rng(11), 20, per_corner=True)
    ksf, ksr = X[:, 0], LOWER[0] + (UPPER[0] - LOWER[0]) * np.random.default_rng(3).random(20)
    csf, csr = X[:, 1], LOWER[1] + (UPPER[1] - LOWER[1]) * np.random.default_rng(4).random(20)
    road = full_car_road(horizon=5.0, wheelbase=p.a + p.b)
    system = full_car(p, ksf=ksf, ksr=ksr, csf=csf, csr=csr, kp=kp, ki=ki, kd=kd)
    names = ["z", "theta", "phi", "z_acc", "z_jerk", "theta_acc", "phi_acc"] + [
        f"{s}_{c}" for c in CORNERS for s in ("zu", "travel", "tyre_deflection", "force")]
    batch = simulate(system, road, outputs=names)
    assert batch.stable.sum() >= 10
    for i in range(20):
        single = simulate(full_car(p, ksf=ksf[i], ksr=ksr[i], csf=csf[i], csr=csr[i],
                                   kp=kp[i], ki=ki[i], kd=kd[i]), road, outputs=names)
        assert single.stable[0] == batch.stable[i]
        if single.stable[0]:
            assert_same_signals(batch, single, i)


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_simulate_peaks_equals_peaks_and_rms_of_simulate(model):
    rng = np.random.default_rng(5)
    if model == "quarter":
        X = random_designs(rng, 20)
        X[0] = [15000, 400, 1, 150000, 1]                    # unstable
        system = quarter_car(ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])
        road = quarter_car_road(horizon=6.0)
        names = ["zs_acc", "zs_jerk", "travel_qc", "tyre_deflection_qc", "zu", "force_qc"]
    else:
        X, (kp, ki, kd) = random_designs(rng, 20, per_corner=True)
        system = full_car(ksf=X[:, 0], csf=X[:, 1], kp=kp, ki=ki, kd=kd)
        road = full_car_road(horizon=5.0)
        names = ["z_acc", "z_jerk", "phi", "theta_acc"] + [f"travel_{c}" for c in CORNERS] + [
            f"force_{c}" for c in CORNERS] + ["tyre_deflection_fl", "zu_fl", "zu_rr",
                                              "tyre_deflection_rr", "tyre_deflection_fr"]
    full = simulate(system, road, outputs=names)
    summary = simulate_peaks(system, road, names)
    assert np.array_equal(summary.stable, full.stable)
    ok = full.stable
    if model == "quarter":
        assert not ok[0]
    for k, name in enumerate(names):
        sig = full[name]
        peak = np.abs(sig).max(axis=1)
        rms = np.sqrt(np.mean(sig ** 2, axis=1))
        np.testing.assert_allclose(summary.peak[ok, k], peak[ok], rtol=1e-12)
        np.testing.assert_allclose(summary.rms[ok, k], rms[ok], rtol=1e-12)
        assert np.all(np.isinf(summary.peak[~ok, k])) and np.all(np.isinf(summary.rms[~ok, k]))
        p_, r_ = summary[name]
        assert np.array_equal(p_, summary.peak[:, k]) and np.array_equal(r_, summary.rms[:, k])
        # metrics.peak / metrics.rms agree, +inf for unstable designs
        np.testing.assert_allclose(metrics.peak(full, name)[ok], peak[ok], rtol=1e-15)
        np.testing.assert_allclose(metrics.rms(full, name)[ok], rms[ok], rtol=1e-15)
        assert np.all(np.isinf(metrics.peak(full, name)[~ok]))


# ---------------------------------------------------------------------------------------------
# stability

def hand_quarter_car_eigenvalues(p, ks, cs, kp, ki, kd):
    """Eigenvalues of the closed loop from the hand-written EOM (road held at 0)."""
    f = qc_eom(p.replace(ks=ks, cs=cs), kp, ki, kd)
    z = np.zeros(1)
    A = np.column_stack([f(e, z, z)[0] for e in np.eye(5)])
    return np.linalg.eigvals(A)


def test_unstable_design_within_the_paper_bounds_is_flagged():
    """Ks, Cs at their lower bounds and Ki at its upper bound, Kp = Kd = 1, is unstable.

    Reason: on the body mode m s'' + c s' + k s + Ki int(s) = 0 is Hurwitz only if
    c k > m Ki; here c k / m ~ 401 * 15001 / 375 = 16000 << Ki = 150000.
    """
    p = QuarterCarParameters.from_table()
    design = dict(ks=15000.0, cs=400.0, kp=1.0, ki=150000.0, kd=1.0)
    eig = hand_quarter_car_eigenvalues(p, **design)
    assert eig.real.max() > 1.0                               # independently unstable
    system = quarter_car(p, **design)
    assert not system.stable()[0]
    np.testing.assert_allclose(np.sort_complex(system.eigenvalues()[0]), np.sort_complex(eig),
                               rtol=1e-9)
    with pytest.raises(UnstableDesignError, match="unstable"):
        simulate_frame(system, quarter_car_road())
    # the same for the full car: rear corner at the bounds' unstable corner
    fc = full_car(ksr=15000.0, csr=400.0, kp=[1000, 1000, 1, 1], ki=[1000, 1000, 150000, 150000],
                  kd=[1000, 1000, 1, 1])
    assert not fc.stable()[0]
    assert fc.eigenvalues()[0].real.max() > 0
    with pytest.raises(UnstableDesignError, match="unstable"):
        simulate_frame(fc, full_car_road())


def test_stability_flags_agree_with_hand_eigenvalues():
    p = QuarterCarParameters.from_table()
    rng = np.random.default_rng(2)
    X = random_designs(rng, 200)
    # soft, lightly damped, little Kp and Kd, any Ki: a mix of both outcomes
    X[:, 0] = LOWER[0] + 5000 * rng.random(200)
    X[:, 1] = LOWER[1] + 1500 * rng.random(200)
    X[:, 2] = 1 + 5000 * rng.random(200)
    X[:, 4] = 1 + 2000 * rng.random(200)
    system = quarter_car(p, ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])
    want = np.array([hand_quarter_car_eigenvalues(p, *x).real.max() < 0 for x in X])
    assert 20 <= want.sum() <= 180                            # a real mix
    assert np.array_equal(system.stable(), want)


def test_stability_proved_by_norms_agrees_with_the_eigenvalues():
    """The simulations decide stability by a norm bound on powers of Ad, the eigenvalues only
    where it proves nothing: the answer equals the eigenvalues' (system.stable()) for random
    designs within the paper's bounds, stable and unstable, on both models; the bound itself
    never passes an unstable design, a read-out integrator (Ki = 0) or a decay too slow to
    show within 2^32 samples, and passes a stable matrix with a large transient growth."""
    from suspension_helpers.simulation import _discretise_stable, certified_stable, discretise

    rng = np.random.default_rng(17)
    n = 200
    qc = quarter_car(ks=rng.uniform(15000, 80000, n), cs=rng.uniform(400, 5500, n),
                     kp=rng.uniform(1, 150000, n), ki=rng.uniform(1, 150000, n),
                     kd=rng.uniform(1, 150000, n))
    fc = full_car(ksf=rng.uniform(15000, 80000, n), ksr=rng.uniform(15000, 80000, n),
                  csf=rng.uniform(400, 5500, n), csr=rng.uniform(400, 5500, n),
                  kp=rng.uniform(1, 150000, (n, 4)), ki=rng.uniform(1, 150000, (n, 4)),
                  kd=rng.uniform(1, 150000, (n, 4)))
    weak = slice(0, 20)                                     # near the bounds' unstable corner
    qc = quarter_car(ks=np.r_[np.full(20, 15000.0), qc.designs["ks"][20:]],
                     cs=np.r_[np.full(20, 400.0), qc.designs["cs"][20:]],
                     kp=np.r_[rng.uniform(1, 50, 20), qc.designs["kp"][20:]],
                     ki=np.r_[np.full(20, 150000.0), qc.designs["ki"][20:]],
                     kd=np.r_[rng.uniform(1, 50, 20), qc.designs["kd"][20:]])
    kp, ki, kd = (fc.designs[k].copy() for k in ("kp", "ki", "kd"))
    kp[weak, 2:], ki[weak, 2:], kd[weak, 2:] = rng.uniform(1, 50, (20, 2)), 150000.0, 1.0
    fc = full_car(ksf=fc.designs["ksf"], ksr=np.r_[np.full(20, 15000.0), fc.designs["ksr"][20:]],
                  csf=fc.designs["csf"], csr=np.r_[np.full(20, 400.0), fc.designs["csr"][20:]],
                  kp=kp, ki=ki, kd=kd)
    ki0 = full_car(kp=[[1e4] * 4], ki=[[0.0, 10.0, 10.0, 10.0]], kd=100.0)
    for system, fraction in ((qc, 0.9), (fc, 0.9), (ki0, 0.0)):
        want = system.stable()
        stable, Ad, _ = _discretise_stable(system.A, system.B, 0.002, system.mechanical)
        np.testing.assert_array_equal(stable, want)
        assert Ad.shape[0] == want.sum()
        proved = certified_stable(discretise(system.A, system.B, 0.002)[0], system.mechanical)
        assert not np.any(proved & ~want)
        assert proved[want].mean() >= fraction              # eigenvalues rarely needed
    assert (~qc.stable()).sum() >= 10 and (~fc.stable()).sum() >= 10
    assert not certified_stable(discretise(ki0.A, ki0.B, 0.002)[0], ki0.mechanical)[0]
    everything = np.ones(2, dtype=bool)
    synthetic = np.array([[[0.9, 1e6], [0.0, 0.9]],              # stable, growth 1e6 first
                          [[1.0 - 1e-12, 0.0], [0.0, 0.5]]])     # decays over 1e12 samples
    np.testing.assert_array_equal(certified_stable(synthetic, everything), [True, False])
    assert not certified_stable(np.array([[[1.001, 0.0], [0.0, 0.5]]]), everything[:1])[0]


def test_strongly_unstable_designs_give_no_overflow():
    """A closed loop growing by e^(400 t) or faster (its Ad overflows when squared) is reported
    unstable, with no warning and no floating-point error even when they are made errors."""
    system = quarter_car(ks=[30000.0] * 4)
    system.A[0, 1, 1], system.A[1, 1, 1], system.A[2, 1, 1] = 400.0, 4000.0, 1e5
    road = quarter_car_road(horizon=2.0)
    with np.errstate(all="raise"):
        res = simulate(system, road, outputs=["zs_acc", "travel_qc"])
        summary = simulate_peaks(system, road, ["zs_acc", "travel_qc"])
    np.testing.assert_array_equal(res.stable, [False, False, False, True])
    np.testing.assert_array_equal(summary.stable, res.stable)
    assert np.all(np.isfinite(res.signals)) and not np.any(res.signals[:3])
    assert np.all(np.isinf(summary.peak[:3])) and np.all(np.isfinite(summary.peak[3]))


def test_integrator_without_feedback_does_not_count_as_unstable():
    """Ki = 0: the integral state is a read-out (exact zero eigenvalue), the car is stable."""
    p = QuarterCarParameters.from_table()
    system = quarter_car(p, kp=1000.0, ki=0.0, kd=100.0)
    eig = hand_quarter_car_eigenvalues(p, p.ks, p.cs, 1000.0, 0.0, 100.0)
    mech = eig[np.abs(eig) > 1e-9]
    assert mech.real.max() < 0
    assert system.stable()[0]
    fc = full_car(kp=1000.0, ki=[0, 500, 0, 500], kd=100.0)
    assert fc.stable()[0]


def test_mixed_population_simulates_cleanly():
    p = QuarterCarParameters.from_table()
    X = random_designs(np.random.default_rng(9), 10)
    X[[2, 7]] = [[15000, 400, 1, 150000, 1], [16000, 420, 5, 140000, 2]]
    system = quarter_car(p, ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])
    road = quarter_car_road(horizon=6.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with np.errstate(divide="raise", over="raise", invalid="raise"):
            res = simulate(system, road)
            summary = simulate_peaks(system, road, ["zs_acc", "travel_qc"])
            table = metrics.response_metrics(res)
    stable = res.stable
    assert list(np.flatnonzero(~stable)) == [2, 7]
    assert np.all(np.isfinite(res.signals))
    assert np.all(res.signals[~stable] == 0)
    assert np.all(np.isinf(summary.peak[~stable])) and np.all(np.isfinite(summary.peak[stable]))
    assert list(table["stable"]) == list(stable)
    assert np.all(np.isinf(table.loc[~stable, "peak_travel"]))
    assert np.all(np.isfinite(table.loc[stable].drop(columns="stable").to_numpy(float)))
    frame = simulate_frame(system.design(0), road)
    assert list(frame.columns[:1]) == ["t"] and len(frame) == road.t.size
    with pytest.raises(UnstableDesignError, match="unstable"):
        simulate_frame(system.design(2), road)


def test_positive_eigenvalue_by_construction_is_flagged():
    """The mechanism itself, on a system whose A is replaced by hand."""
    system = quarter_car()
    A = system.A.copy()
    A[0, 1, 1] = +50.0                                        # negative damping on the body
    bad = dataclasses.replace(system, A=A)
    assert bad.eigenvalues()[0].real.max() > 0
    assert not bad.stable()[0]
    res = simulate(bad, quarter_car_road(horizon=2.0))
    assert not res.stable[0] and np.all(res.signals == 0)
    with pytest.raises(UnstableDesignError, match="unstable"):
        simulate_frame(bad, quarter_car_road(horizon=2.0))


# ---------------------------------------------------------------------------------------------
# bad input to the simulation

def test_road_model_mismatch_is_rejected():
    with pytest.raises(ValueError, match="do not match"):
        simulate(full_car(), quarter_car_road())
    with pytest.raises(ValueError, match="do not match"):
        simulate(quarter_car(), full_car_road())
    with pytest.raises(ValueError, match="do not match"):
        simulate_peaks(full_car(), quarter_car_road(), ["z"])


def test_wrong_force_shape_is_rejected():
    road = full_car_road(horizon=1.0)
    T = road.t.size
    with pytest.raises(ValueError, match=r"'force' must have shape \(4, %d\)" % T):
        simulate(full_car(), road, force=np.zeros((4, T - 1)))
    with pytest.raises(ValueError, match="'force' must have shape"):
        simulate(full_car(), road, force=np.zeros(T))
    with pytest.raises(ValueError, match="'force' must be finite"):
        f = np.zeros((4, T))
        f[1, 3] = np.nan
        simulate(full_car(), road, force=f)
    qroad = quarter_car_road(horizon=1.0)
    with pytest.raises(ValueError, match=r"'force' must have shape \(1, "):
        simulate(quarter_car(), qroad, force=np.zeros((2, qroad.t.size)))


def test_unknown_output_names_are_rejected():
    road = quarter_car_road(horizon=1.0)
    with pytest.raises(ValueError, match="unknown output.*'zs_acceleration'"):
        simulate(quarter_car(), road, outputs=["zs", "zs_acceleration"])
    with pytest.raises(ValueError, match="unknown output.*'travel_fl'"):
        simulate_peaks(quarter_car(), road, ["travel_fl"])
    res = simulate(quarter_car(), road, outputs=["zs"])
    with pytest.raises(KeyError, match="zu"):
        res["zu"]


def test_unknown_output_names_rejected_even_if_every_design_is_unstable():
    """Regression (fixed): simulate() validates output names only when at least one
    design is stable (output_matrices is called inside ``if idx.size``), so with an all-unstable
    population a misspelt name is silently accepted and returns zeros; simulate_peaks returns
    +inf for it."""
    system = quarter_car(ks=15000.0, cs=400.0, kp=1.0, ki=150000.0, kd=1.0)
    road = quarter_car_road(horizon=1.0)
    with pytest.raises(ValueError, match="unknown output"):
        simulate(system, road, outputs=["zs_acceleration"])
    with pytest.raises(ValueError, match="unknown output"):
        simulate_peaks(system, road, ["zs_acceleration"])


def test_road_must_start_at_zero():
    road = quarter_car_road(horizon=1.0)
    shifted = dataclasses.replace(road, z=road.z + 0.01)
    with pytest.raises(ValueError, match="start at height 0"):
        simulate(quarter_car(), shifted)


def test_simulate_peaks_rejects_road_not_starting_at_zero():
    """Regression (fixed): simulate() refuses a road that does not start at height 0
    (the car starts at rest in static equilibrium), but simulate_peaks(), documented as "the
    same exact simulation", has no such check: it silently treats the road as z - z[:, 0]
    (the road state integrates the road velocity from 0), so peaks of displacements are
    reported relative to the starting height without any error."""
    road = quarter_car_road(horizon=1.0)
    shifted = dataclasses.replace(road, z=road.z + 0.01)
    with pytest.raises(ValueError, match="start at height 0"):
        simulate_peaks(quarter_car(), shifted, ["zs"])


def test_simulate_frame_takes_one_design():
    system = quarter_car(ks=[30000.0, 40000.0])
    with pytest.raises(ValueError, match="one design; got 2"):
        simulate_frame(system, quarter_car_road(horizon=1.0))


def test_expm_batched_matches_scipy_expm():
    """The vectorised matrix exponential against scipy.linalg.expm, including stiff designs."""
    import scipy.linalg
    from suspension_helpers.simulation import expm_batched

    rng = np.random.default_rng(3)
    system = quarter_car(ks=rng.uniform(15000, 80000, 20), cs=rng.uniform(400, 5500, 20),
                         kp=rng.uniform(1, 150000, 20), ki=rng.uniform(1, 150000, 20),
                         kd=rng.uniform(1, 150000, 20))
    for dt in (0.0005, 0.002, 0.02):
        M = system.A * dt
        ours = expm_batched(M)
        theirs = np.stack([scipy.linalg.expm(m) for m in M])
        assert np.max(np.abs(ours - theirs)) <= 1e-12 * np.max(np.abs(theirs))
    assert np.array_equal(expm_batched(np.zeros((2, 3, 3))), np.broadcast_to(np.eye(3), (2, 3, 3)))


def test_two_worker_processes_give_the_same_peaks_as_one(monkeypatch):
    """A full-car population large enough to be shared by two worker processes."""
    from suspension_helpers import simulation

    rng = np.random.default_rng(11)
    n = 60
    system = full_car(ksf=rng.uniform(15000, 80000, n), kp=rng.uniform(1, 150000, (n, 4)),
                      ki=rng.uniform(1, 150000, (n, 4)), kd=rng.uniform(1, 150000, (n, 4)))
    road = full_car_road(horizon=6.0)
    names = ["z_acc", "travel_fl", "force_rr", "zu_rl"]
    monkeypatch.setattr(simulation, "MIN_WORK", 0)
    monkeypatch.setattr(simulation, "WORKERS", 1)
    one = simulate_peaks(system, road, names)
    monkeypatch.setattr(simulation, "WORKERS", 2)
    assert simulation._worker_count(n, 1e12) == 2
    two = simulate_peaks(system, road, names)
    np.testing.assert_array_equal(one.stable, two.stable)
    finite = np.isfinite(one.peak)
    np.testing.assert_allclose(two.peak[finite], one.peak[finite], rtol=1e-12)
    np.testing.assert_allclose(two.rms[np.isfinite(one.rms)], one.rms[np.isfinite(one.rms)],
                               rtol=1e-12)


def run_script(tmp_path, name, source):
    """Run ``source`` as the script ``tmp_path / name`` in a fresh Python; its stdout (it must
    exit cleanly)."""
    import subprocess
    import sys

    script = tmp_path / name
    script.write_text(source)
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=120, cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_worker_processes_do_not_rerun_the_callers_script(tmp_path):
    """spawn re-imports a __main__ with a file; the pool hides it, so unguarded code runs once."""
    stdout = run_script(
        tmp_path, "unguarded.py",
        "import numpy as np\n"
        "from suspension_helpers import full_car, full_car_road, simulate_peaks, simulation\n"
        "simulation.MIN_WORK = 0\n"
        "simulation.WORKERS = 2\n"
        "print('top level ran', flush=True)\n"
        "rng = np.random.default_rng(0)\n"
        "s = full_car(kp=rng.uniform(1, 1e5, (60, 4)), ki=1.0, kd=1.0)\n"
        "r = simulate_peaks(s, full_car_road(horizon=3.0), ['z_acc'])\n"
        "print('peaks', r.peak.shape, flush=True)\n")
    assert stdout.count("top level ran") == 1
    assert "peaks (60, 1)" in stdout


def test_a_killed_worker_process_does_not_break_later_calls(monkeypatch):
    """If a worker dies, the call finishes in this process and the next call starts new ones."""
    import os
    import signal

    from suspension_helpers import simulation

    rng = np.random.default_rng(5)
    system = full_car(kp=rng.uniform(1, 150000, (60, 4)), ki=1.0, kd=rng.uniform(1, 1e4, (60, 4)))
    road = full_car_road(horizon=3.0)
    monkeypatch.setattr(simulation, "MIN_WORK", 0)
    monkeypatch.setattr(simulation, "WORKERS", 2)
    first = simulate_peaks(system, road, ["z_acc", "travel_fl"])
    for pid in list(simulation._pool()._processes):
        os.kill(pid, signal.SIGKILL)
    again = simulate_peaks(system, road, ["z_acc", "travel_fl"])
    np.testing.assert_allclose(again.peak, first.peak, rtol=1e-12)
    third = simulate_peaks(system, road, ["z_acc", "travel_fl"])
    np.testing.assert_allclose(third.peak, first.peak, rtol=1e-12)


def test_signals_from_the_workers_are_never_overwritten_while_in_use(monkeypatch):
    """All signals of a population computed by the two workers into a shared output file equal
    those computed here; a result (or any view of it) still alive keeps its file, so later
    calls write elsewhere; once it is gone, its file is reused; unstable designs' rows, and the
    samples before a later road's first bump, are zero in a reused file too; free files
    beyond two are removed as soon as their results are gone."""
    import gc

    from suspension_helpers import simulation

    rng = np.random.default_rng(21)
    road = full_car_road(horizon=3.0)
    names = ["z_acc", "travel_fl", "tyre_deflection_rr", "force_rl", "zu_rr"]

    def population(n, unstable=()):
        kp = rng.uniform(1, 150000, (n, 4))
        ki = rng.uniform(1, 150000, (n, 4))
        kd = rng.uniform(1, 150000, (n, 4))
        ksr = np.full(n, 30000.0)
        for i in unstable:                                  # rear corners at the unstable
            ksr[i], kp[i, 2:], ki[i, 2:], kd[i, 2:] = 15000.0, 1.0, 150000.0, 1.0   # corner
        return full_car(ksr=ksr, csr=np.full(n, 400.0), kp=kp, ki=ki, kd=kd)

    def close(got, want):
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())

    monkeypatch.setattr(simulation, "MIN_WORK", 0)
    monkeypatch.setattr(simulation, "MIN_DESIGNS_PER_WORKER", 2)
    monkeypatch.setattr(simulation, "_OUTPUT_FILES", [])
    first_system, second_system = population(6), population(6, unstable=(1, 4))
    monkeypatch.setattr(simulation, "WORKERS", 1)
    want_first = simulate(first_system, road, outputs=names).signals
    want_second = simulate(second_system, road, outputs=names)
    monkeypatch.setattr(simulation, "WORKERS", 2)
    try:
        first = simulate(first_system, road, outputs=names)
        close(first.signals, want_first)
        second = simulate(second_system, road, outputs=names)   # first alive: a second file
        assert len(simulation._OUTPUT_FILES) == 2
        close(first.signals, want_first)
        assert not second.stable[1] and not second.stable[4] and second.stable.sum() == 4
        np.testing.assert_array_equal(second.stable, second_system.stable())
        keep = first.signals[3]                                 # a view keeps the file in use
        del first
        gc.collect()
        third = simulate(second_system, road, outputs=names)
        assert len(simulation._OUTPUT_FILES) == 3
        close(keep, want_first[3])
        del keep
        gc.collect()
        fourth = simulate(second_system, road, outputs=names)   # the first file, reused
        assert len(simulation._OUTPUT_FILES) == 3
        for result in (second, third, fourth):
            close(result.signals, want_second.signals)
            assert not np.any(result.signals[[1, 4]])           # unstable: zero when reused
        del second, third, fourth, result
        gc.collect()
        assert len(simulation._OUTPUT_FILES) == 2               # two free files are kept
        late = full_car_road(horizon=3.0, start=2.5)            # first bump at 1 s, not 0.5 s
        reused = simulate(first_system, late, outputs=names)
        assert len(simulation._OUTPUT_FILES) == 2
        before = late.t < 2.5 / late.settings.speed
        stale = np.abs(want_first[:, :, before]).max()       # what the file held there
        assert stale > 1e-3 and np.abs(reused.signals[:, :, before]).max() < 1e-12 * stale
        monkeypatch.setattr(simulation, "WORKERS", 1)
        close(reused.signals, simulate(first_system, late, outputs=names).signals)
    finally:
        simulation._remove_output_files()


def test_road_terms_are_the_tyre_deflections_beside_the_wheel_displacements():
    """An output that is another output minus the road under a wheel is found from the matrices;
    its offset is minus the road profile itself (independent: the road's own samples)."""
    from suspension_helpers.simulation import road_inputs, road_terms

    system = full_car(kp=[[1e4, 2e4, 3e4, 4e4]], ki=10.0, kd=100.0)
    road = full_car_road(horizon=8.0)
    names = ["tyre_deflection_fl", "zu_fl", "travel_fr", "zu_rr", "tyre_deflection_rr",
             "tyre_deflection_fr"]
    C, D = system.output_matrices(names)
    U = road_inputs(system, road)
    terms = road_terms(system, C, D, U, road.dt)
    assert sorted({row, base} == pair for row, base, _ in terms for pair in [{0, 1}, {3, 4}]) \
        == [False, False, True, True]                   # either way round: zu = tyre + zr too
    wheel = list(road.wheels)
    for row, base, signal in terms:
        corner = names[row][-2:]
        sign = -1.0 if names[row].startswith("tyre") else 1.0
        np.testing.assert_allclose(signal, sign * road.z[wheel.index(corner)], rtol=0, atol=1e-14)
    # without the wheel displacement beside it, a tyre deflection is computed as it is
    C, D = system.output_matrices(["tyre_deflection_fl", "travel_fl"])
    assert road_terms(system, C, D, U, road.dt) == []


def test_worker_inputs_through_the_pipe_when_no_shared_directory(monkeypatch, tmp_path):
    """Without a usable SHARED_DIR the workers get their arrays through the pipe: same result."""
    from suspension_helpers import simulation

    rng = np.random.default_rng(3)
    system = full_car(kp=rng.uniform(1, 1e5, (60, 4)), ki=rng.uniform(1, 1e4, (60, 4)), kd=10.0)
    road = full_car_road(horizon=4.0)
    names = ["z_acc", "tyre_deflection_fl", "zu_fl", "force_rr"]
    monkeypatch.setattr(simulation, "MIN_WORK", 0)
    monkeypatch.setattr(simulation, "WORKERS", 2)
    shared = simulate_peaks(system, road, names)
    monkeypatch.setattr(simulation, "SHARED_DIR", str(tmp_path / "missing"))
    monkeypatch.setattr(simulation, "_INPUTS", {"path": None, "buffer": None})
    piped = simulate_peaks(system, road, names)
    np.testing.assert_array_equal(piped.peak, shared.peak)
    np.testing.assert_array_equal(piped.rms, shared.rms)
    full = simulate(system, road, outputs=names)              # all signals, in this process
    ok = full.stable
    np.testing.assert_allclose(np.abs(full.signals[ok]).max(axis=2), shared.peak[ok], rtol=1e-12)


def test_the_shared_files_are_removed_when_the_process_ends(tmp_path):
    import os

    from suspension_helpers import simulation

    stdout = run_script(
        tmp_path, "uses_workers.py",
        "import os\n"
        "import numpy as np\n"
        "from suspension_helpers import full_car, full_car_road, simulate, simulate_peaks\n"
        "from suspension_helpers import simulation\n"
        "simulation.MIN_WORK = 0\n"
        "simulation.WORKERS = 2\n"
        "s = full_car(kp=np.random.default_rng(0).uniform(1, 1e5, (60, 4)), ki=1.0, kd=1.0)\n"
        "simulate_peaks(s, full_car_road(horizon=3.0), ['z_acc', 'travel_fl'])\n"
        "kept = simulate(s, full_car_road(horizon=3.0), outputs=['z_acc'])\n"
        "outputs = [f.path for f in simulation._OUTPUT_FILES]\n"
        "print('file', simulation._INPUTS['path'], os.getpid(), *outputs, flush=True)\n")
    _, path, pid, *outputs = stdout.split()
    if path != "None":                                      # the machine has a SHARED_DIR
        assert len(outputs) == 1                            # the signals went through a file
        for made in [path] + outputs:
            assert os.path.dirname(made) == simulation.SHARED_DIR
            assert pid in os.path.basename(made)
            assert not os.path.exists(made)


def test_input_factors_of_the_double_bump_and_of_a_rough_road():
    """The double bump's block inputs have rank 16 of 32 (two per sinusoid and its edges, four
    wheels); a random road has full rank and is not factored."""
    from suspension_helpers.simulation import input_factors

    road = full_car_road()
    U = np.zeros((5008, 4))
    U[:5000] = np.diff(road.z, axis=1).T / road.dt
    blocks = U.reshape(-1, 32).T
    W, Z = input_factors(blocks)
    assert W.shape == (32, 16) and Z.shape == (16, blocks.shape[1])
    assert np.abs(W @ Z - blocks).max() <= 1e-12 * np.abs(blocks).max()
    rough = np.random.default_rng(0).normal(size=(32, 400))
    assert input_factors(rough) is None
    assert input_factors(np.zeros((32, 0))) is None


@pytest.mark.parametrize("delay", [0.25, 0.3])
def test_factored_inputs_give_the_same_response(monkeypatch, delay):
    """With the factoring switched off (no singular value dropped) the signals agree to 1e-10 of
    their peaks, for PID gains up to the paper's bound."""
    from suspension_helpers import simulation

    rng = np.random.default_rng(8)
    system = full_car(kp=rng.uniform(1, 150000, (6, 4)), ki=rng.uniform(1, 150000, (6, 4)),
                      kd=rng.uniform(1, 150000, (6, 4)))
    road = full_car_road(left_right_delay=delay)
    names = ["z_acc", "z_jerk", "travel_fl", "tyre_deflection_rr", "force_rl", "theta"]
    used = []
    factor = simulation._factor
    monkeypatch.setattr(simulation, "_factor", lambda U: used.append(f := factor(U)) or f)
    monkeypatch.setattr(simulation, "_FACTORS", {})
    factored = simulate(system, road, outputs=names)
    monkeypatch.setattr(simulation, "INPUT_RANK_TOL", 0.0)
    plain = simulate(system, road, outputs=names)
    assert used[0] is not None and used[1] is None        # factored once, then not
    ok = plain.stable
    assert ok.any()
    peak = np.abs(plain.signals[ok]).max(axis=2, keepdims=True)
    assert np.max(np.abs(factored.signals[ok] - plain.signals[ok]) / peak) < 1e-10


def test_inputs_that_do_not_factor_use_the_short_block():
    """A rough (random) actuator force makes the block inputs full rank: the full car then falls
    back to blocks of 8 samples (bit for bit the explicit block=8 call), and still agrees with
    a call that forces blocks of 12 to 1e-10 of each peak."""
    rng = np.random.default_rng(2)
    system = full_car(kp=rng.uniform(1, 1e5, (3, 4)), ki=rng.uniform(1, 1e4, (3, 4)), kd=100.0)
    road = full_car_road(horizon=4.0)
    force = rng.normal(0.0, 200.0, (4, road.t.size))
    names = ["z_acc", "z_jerk", "travel_fl", "force_rr"]
    default = simulate(system, road, outputs=names, force=force)
    eight = simulate(system, road, outputs=names, force=force, block=8)
    twelve = simulate(system, road, outputs=names, force=force, block=12)
    np.testing.assert_array_equal(default.signals, eight.signals)
    ok = default.stable
    peak = np.abs(eight.signals[ok]).max(axis=2, keepdims=True)
    assert np.max(np.abs(twelve.signals[ok] - eight.signals[ok]) / peak) < 1e-10


@pytest.mark.parametrize("stride", [1, 3, 8])
def test_block_starts_and_free_response_equal_the_plain_recurrence(stride):
    """Both regroupings of x[c+1] = S x[c] + G u[c] against a step-by-step loop."""
    from suspension_helpers.simulation import block_starts, free_response

    rng = np.random.default_rng(4)
    N, n, q, nc = 3, 5, 4, 6 * stride
    S = rng.normal(size=(N, n, n))
    S /= 1.05 * np.abs(np.linalg.eigvals(S)).max(axis=1)[:, None, None]
    G = rng.normal(size=(N, n, q))
    U = rng.normal(size=(q, nc))
    x0 = rng.normal(size=(N, n))
    want = [x0]
    for c in range(nc):
        want.append(np.einsum("dij,dj->di", S, want[-1]) + np.einsum("diq,q->di", G, U[:, c]))
    want = np.array(want)                                   # (nc + 1, N, n)
    starts, last = block_starts(S, G, U, x0, stride)
    got = starts.transpose(3, 0, 1, 2).reshape(nc, N, n)    # [g, i] -> block g*stride + i
    np.testing.assert_allclose(got, want[:-1], rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(last, want[-1], rtol=1e-12, atol=1e-12)
    free = [x0]
    for _ in range(10):
        free.append(np.einsum("dij,dj->di", S, free[-1]))
    np.testing.assert_allclose(free_response(S, x0, 11), np.array(free).transpose(1, 2, 0),
                               rtol=1e-12, atol=1e-12)


def test_stale_shared_files_of_ended_processes_are_removed(monkeypatch, tmp_path):
    """A kernel killed mid-session leaves its input file; the next file made removes it, but
    not the files of live processes (this one, or another namespace's)."""
    import subprocess
    import sys

    from suspension_helpers import simulation

    monkeypatch.setattr(simulation, "SHARED_DIR", str(tmp_path))
    monkeypatch.setattr(simulation, "_INPUTS", {"path": None, "buffer": None})
    ended = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                           capture_output=True, text=True).stdout.strip()
    me, namespace = simulation._owner().split("-")
    stale = tmp_path / f"suspension-inputs-{ended}-{namespace}-abc"
    mine = tmp_path / f"suspension-inputs-{me}-{namespace}-def"
    elsewhere = tmp_path / f"suspension-inputs-{ended}-{int(namespace) + 1}-ghi"
    for f in (stale, mine, elsewhere):
        f.write_bytes(b"x")
    monkeypatch.setattr(simulation, "MIN_WORK", 0)
    monkeypatch.setattr(simulation, "WORKERS", 2)
    rng = np.random.default_rng(1)
    system = full_car(kp=rng.uniform(1, 1e5, (60, 4)), ki=1.0, kd=10.0)
    simulate_peaks(system, full_car_road(horizon=3.0), ["z_acc", "travel_fl"])
    assert not stale.exists() and mine.exists() and elsewhere.exists()
    made = simulation._INPUTS["path"]
    assert made is not None and made.startswith(str(tmp_path)) and me in made
    simulation._remove_input_file()
