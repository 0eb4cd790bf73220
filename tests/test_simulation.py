"""Tests for suspension_helpers.simulation against independent oracles (``tests/oracles.py``):

* the equations of motion typed from the paper, integrated by Radau at rtol 1e-9 over the same
  piecewise-linear road;
* static equilibria solved by hand; symmetry (no roll from identical left and right inputs);
* a plain per-sample recurrence on the same discretisation (the block method is the same
  recurrence evaluated in another order), and batched against single-design calls.
"""
from __future__ import annotations

import dataclasses
import subprocess
import sys
import warnings

import numpy as np
import pytest

from oracles import (CORNERS, FC, QC, fc_eom, integrate, integrate_continuous, qc_eom,
                     road_acceleration, sample_signals)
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
from suspension_helpers import metrics, objectives, simulation
from suspension_helpers.models import MIN_DECAY_RATE
from suspension_helpers.roads import RoadInput

LOWER = np.array([15000.0, 400.0, 1.0, 1.0, 1.0])          # paper Table 1: [Ks Cs Kp Ki Kd]
UPPER = np.array([80000.0, 5500.0, 150000.0, 150000.0, 150000.0])

# A short double bump (1 s per bump, dt = 2 ms) so that the oracle stays fast.
ORACLE_ROAD = RoadSettings(length=2.5, speed=2.5, spacing=1.25, start=0.5, horizon=5.0,
                           dt=0.002)


def max_rel_error(got, want):
    scale = np.abs(want).max()
    assert scale > 0
    return np.abs(got - want).max() / scale


def qc_oracle_case(gains, continuous):
    """Model, road and the wanted signals of the quarter car from the oracle: Radau on the
    continuous bump (``continuous``), or on the road linear between its samples."""
    system = quarter_car() if gains is None else quarter_car(kp=gains[0], ki=gains[1],
                                                             kd=gains[2])
    f = qc_eom() if gains is None else qc_eom(kp=gains[0], ki=gains[1], kd=gains[2])
    road, X, xdot, jerk, F, zr = _oracle(f, 5, quarter_car_road(ORACLE_ROAD), continuous)
    want = {"zs": X[0], "zs_dot": X[1], "zu": X[2], "zu_dot": X[3],
            "travel_qc": X[0] - X[2], "tyre_deflection_qc": X[2] - zr[0],
            "zs_acc": xdot[1], "zu_acc": xdot[3], "zs_jerk": jerk[1], "zu_jerk": jerk[3],
            "zr_qc": zr[0]}
    if gains is not None:
        want.update(force_qc=F[0], int_travel_qc=X[4])
    return system, road, want


def fc_oracle_case(gains, continuous):
    """Model, road and the wanted signals of the full car (see ``qc_oracle_case``)."""
    system = full_car() if gains is None else full_car(kp=gains[0], ki=gains[1], kd=gains[2])
    f = fc_eom() if gains is None else fc_eom(kp=gains[0], ki=gains[1], kd=gains[2])
    road = full_car_road(ORACLE_ROAD, wheelbase=FC["a"] + FC["b"])
    road, X, xdot, jerk, F, zr = _oracle(f, 18, road, continuous)
    a, b, h = FC["a"], FC["b"], FC["w"] / 2
    Z, th, ph = X[0], X[2], X[4]
    body = {"fl": Z - a * th + h * ph, "fr": Z - a * th - h * ph,
            "rl": Z + b * th + h * ph, "rr": Z + b * th - h * ph}
    want = {"z": Z, "theta": th, "phi": ph, "z_dot": X[1], "z_acc": xdot[1],
            "theta_acc": xdot[3], "phi_acc": xdot[5], "z_jerk": jerk[1], "theta_jerk": jerk[3],
            "phi_jerk": jerk[5]}
    for i, c in enumerate(CORNERS):
        zu = X[6 + 2 * i]
        want.update({f"zu_{c}": zu, f"zu_{c}_acc": xdot[7 + 2 * i],
                     f"zu_{c}_jerk": jerk[7 + 2 * i], f"zs_{c}": body[c],
                     f"travel_{c}": body[c] - zu, f"tyre_deflection_{c}": zu - zr[i]})
        if gains is not None:
            want.update({f"force_{c}": F[i], f"int_travel_{c}": X[14 + i]})
    return system, road, want


def _oracle(f, n, road, continuous):
    """The road as the simulation sees it, the oracle's states and their derivatives."""
    if continuous:
        X, zr, zr_dot = integrate_continuous(f, n, road)
        xdot, F = f(X, zr, zr_dot)
        jerk = f(xdot, zr_dot, road_acceleration(road))[0]
        return road, X, xdot, jerk, F, zr
    road = dataclasses.replace(road, smooth=False)  # linear between samples
    _, X = integrate(f, n, road)
    xdot, jerk, F = sample_signals(f, X, road)
    return road, X, xdot, jerk, F, road.z


ORACLE_CASES = {
    "quarter passive": (qc_oracle_case, None),
    "quarter pid_mid": (qc_oracle_case, (12225.0, 22241.0, 841.7)),      # paper Table 3, GA-CB
    "quarter pid_upper_bound": (qc_oracle_case, (150000.0, 150000.0, 150000.0)),
    "full passive": (fc_oracle_case, None),
    # different gains per corner, one gain of each kind at the paper's upper bound 150000
    "full pid_mixed": (fc_oracle_case, ([28001.0, 6793.0, 28162.0, 150000.0],
                                        [7261.0, 12257.0, 150000.0, 17675.0],
                                        [3587.0, 150000.0, 6694.0, 1673.0])),
}


def assert_signals_match(system, road, want, tolerance):
    assert system.stable()[0]
    res = simulate(system, road)
    errors = {name: max_rel_error(res[name][0], sig) for name, sig in want.items()}
    bad = {k: v for k, v in errors.items() if not v < tolerance}
    assert not bad, bad
    return res


@pytest.mark.parametrize("case", list(ORACLE_CASES))
def test_every_signal_matches_the_stiff_integrator_on_the_continuous_bump(case):
    """Issue 10: every signal, jerk and wheel acceleration included, within 0.1 % of its peak
    of Radau on the continuous cosine bump (measured: 1.2e-4 at worst, the wheels' jerk; every
    other signal 1.2e-5 or better), at the default 2 ms step."""
    make, gains = ORACLE_CASES[case]
    system, road, want = make(gains, continuous=True)
    res = assert_signals_match(system, road, want, 1e-3)
    if gains is None:
        for c in system.corners:
            assert np.all(res[f"force_{c}"] == 0)


@pytest.mark.parametrize("case", list(ORACLE_CASES))
def test_a_road_given_by_its_samples_matches_the_stiff_integrator(case):
    """A road that is not smooth (``smooth=False``: linear between samples, as the cleat) is
    simulated exactly: within 1e-6 of each peak of Radau on the same piecewise-linear road
    (measured 1.5e-7 at worst, the jerk, which the oracle forms at the samples)."""
    make, gains = ORACLE_CASES[case]
    system, road, want = make(gains, continuous=False)
    assert_signals_match(system, road, want, 1e-6)


# ---------------------------------------------------------------------------------------------
# the block method is the plain recurrence evaluated in another order

def per_sample_loop(system, road, names):
    """``x[k+1] = Ad x[k] + Bd u[k]``, ``y[k] = C x[k] + D u[k]``, one sample at a time, on
    the same discrete problem (zero rows for the designs that fail the stability rule)."""
    stable, (Ad, Bd, C, D, U) = simulation.discrete_problem(system, road, names)
    x = np.zeros(Ad.shape[:2])
    Y = np.zeros((system.n_designs, len(names), road.t.size))
    for k in range(road.t.size):
        Y[stable, :, k] = np.einsum("npi,ni->np", C, x) + D @ U[k]
        x = np.einsum("nij,nj->ni", Ad, x) + Bd @ U[k]
    final = np.zeros((system.n_designs, system.n_states))
    final[stable] = x[:, :system.n_states]
    return Y, final


def gain_corners(model, high):
    """Designs at the corners of the gain cube [1, high]^3, with the stiffest suspension."""
    corners = np.array([(a, b, c) for a in (1.0, high) for b in (1.0, high) for c in (1.0, high)])
    if model == "quarter":
        return quarter_car(ks=80000.0, cs=5500.0, kp=corners[:, 0], ki=corners[:, 1],
                           kd=corners[:, 2]), quarter_car_road(horizon=8.0)
    return (full_car(kp=np.repeat(corners[:, :1], 4, 1), ki=np.repeat(corners[:, 1:2], 4, 1),
                     kd=np.repeat(corners[:, 2:], 4, 1)), full_car_road(horizon=8.0))


@pytest.mark.parametrize("model", ["quarter", "full"])
@pytest.mark.parametrize("high, tolerance", [(150000.0, 1e-9), (1e6, 5e-8)])
def test_block_method_equals_the_per_sample_loop(model, high, tolerance):
    """To 1e-9 of each signal's peak up to Table 1's gain bound and 5e-8 at the top of the
    gains' range (1e6): the worst are the jerk rows, whose entries grow as gain squared."""
    system, road = gain_corners(model, high)
    names = list(system.outputs)
    res = simulate(system, road, outputs=names)
    want, final = per_sample_loop(system, road, names)
    stable = res.stable
    np.testing.assert_allclose(res.final_state, final, rtol=1e-9,
                               atol=1e-9 * np.abs(final).max())
    peaks = simulate_peaks(system, road, names)
    np.testing.assert_array_equal(peaks.final_state, res.final_state)
    assert stable.sum() >= 4
    scale = np.abs(want[stable]).max(axis=2)
    error = np.abs(res.signals[stable] - want[stable]).max(axis=2)
    assert np.all(error <= tolerance * scale), (error / scale).max()


@pytest.mark.parametrize("count", [1, 5, 16, 17, 100])
def test_block_starts_equal_the_plain_recurrence(count):
    rng = np.random.default_rng(count)
    N, n, q = 3, 4, 5
    S = 0.3 * rng.standard_normal((N, n, n))
    G = rng.standard_normal((N, n, q))
    inputs = rng.standard_normal((q, max(1, count // 2)))
    X = simulation.block_starts(S, G, inputs, count)
    starts = X.transpose(1, 2, 3, 0).reshape(N, n, -1)[:, :, :count]
    x = np.zeros((N, n))
    for c in range(count):
        np.testing.assert_allclose(starts[:, :, c], x, rtol=1e-12, atol=1e-12)
        u = inputs[:, c] if c < inputs.shape[1] else np.zeros(q)
        x = np.einsum("nij,nj->ni", S, x) + G @ u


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
    road = full_car_road(horizon=8.0, wheelbase=p.a + p.b)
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
        road = full_car_road(horizon=8.0)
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
    # the RMS of some outputs, leading (a view of the signals) or not (a copy), equals the
    # default's (every output) bit for bit
    for chosen in (names[:2], names[3::2][::-1]):
        part = simulate_peaks(system, road, names, rms_outputs=chosen)
        assert part.rms_names == chosen
        assert np.array_equal(part.rms, summary.rms[:, [names.index(c) for c in chosen]])
        assert np.array_equal(part.peak, summary.peak)


# ---------------------------------------------------------------------------------------------
# stability

def hand_quarter_car_eigenvalues(p, ks, cs, kp, ki, kd):
    """Eigenvalues of the closed loop from the hand-written EOM (road held at 0)."""
    f = qc_eom(ks, cs, kp, ki, kd, p={**QC, **p.as_dict()})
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
    with pytest.raises(UnstableDesignError, match="not stable"):
        simulate_frame(system, quarter_car_road())
    # the same for the full car: rear corner at the bounds' unstable corner
    fc = full_car(ksr=15000.0, csr=400.0, kp=[1000, 1000, 1, 1], ki=[1000, 1000, 150000, 150000],
                  kd=[1000, 1000, 1, 1])
    assert not fc.stable()[0]
    assert fc.eigenvalues()[0].real.max() > 0
    with pytest.raises(UnstableDesignError, match="not stable"):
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


def test_strongly_unstable_designs_give_no_overflow():
    """A closed loop growing by e^(400 t) or faster (its Ad overflows when squared) is reported
    unstable, with no warning and no floating-point error even when they are made errors."""
    system = quarter_car(ks=[30000.0] * 4)
    system.A[0, 1, 1], system.A[1, 1, 1], system.A[2, 1, 1] = 400.0, 4000.0, 1e5
    road = quarter_car_road(horizon=6.0)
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
    with pytest.raises(UnstableDesignError, match="not stable"):
        simulate_frame(system.design(2), road)


def test_positive_eigenvalue_by_construction_is_flagged():
    """The mechanism itself, on a system whose A is replaced by hand."""
    system = quarter_car()
    A = system.A.copy()
    A[0, 1, 1] = +50.0                                        # negative damping on the body
    bad = dataclasses.replace(system, A=A)
    assert bad.eigenvalues()[0].real.max() > 0
    assert not bad.stable()[0]
    res = simulate(bad, quarter_car_road(horizon=6.0))
    assert not res.stable[0] and np.all(res.signals == 0)
    with pytest.raises(UnstableDesignError, match="not stable"):
        simulate_frame(bad, quarter_car_road(horizon=6.0))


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
    road = full_car_road(horizon=8.0)
    T = road.t.size
    with pytest.raises(ValueError, match=r"'force' must have shape \(4, %d\)" % T):
        simulate(full_car(), road, force=np.zeros((4, T - 1)))
    with pytest.raises(ValueError, match="'force' must have shape"):
        simulate(full_car(), road, force=np.zeros(T))
    with pytest.raises(ValueError, match="'force' must be finite"):
        f = np.zeros((4, T))
        f[1, 3] = np.nan
        simulate(full_car(), road, force=f)
    qroad = quarter_car_road(horizon=6.0)
    with pytest.raises(ValueError, match=r"'force' must have shape \(1, "):
        simulate(quarter_car(), qroad, force=np.zeros((2, qroad.t.size)))


def test_unknown_output_names_are_rejected():
    road = quarter_car_road(horizon=6.0)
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
    road = quarter_car_road(horizon=6.0)
    with pytest.raises(ValueError, match="unknown output"):
        simulate(system, road, outputs=["zs_acceleration"])
    with pytest.raises(ValueError, match="unknown output"):
        simulate_peaks(system, road, ["zs_acceleration"])


def test_road_must_start_at_zero():
    road = quarter_car_road(horizon=6.0)
    shifted = dataclasses.replace(road, z=road.z + 0.01)
    with pytest.raises(ValueError, match="start at height 0"):
        simulate(quarter_car(), shifted)


def test_simulate_peaks_rejects_road_not_starting_at_zero():
    """Regression (fixed): simulate() refuses a road that does not start at height 0
    (the car starts at rest in static equilibrium), but simulate_peaks(), documented as "the
    same exact simulation", has no such check: it silently treats the road as z - z[:, 0]
    (the road state integrates the road velocity from 0), so peaks of displacements are
    reported relative to the starting height without any error."""
    road = quarter_car_road(horizon=6.0)
    shifted = dataclasses.replace(road, z=road.z + 0.01)
    with pytest.raises(ValueError, match="start at height 0"):
        simulate_peaks(quarter_car(), shifted, ["zs"])


def test_simulate_frame_takes_one_design():
    system = quarter_car(ks=[30000.0, 40000.0])
    with pytest.raises(ValueError, match="one design; got 2"):
        simulate_frame(system, quarter_car_road(horizon=6.0))


# ---------------------------------------------------------------------------------------------
# the one stability rule

def test_stability_rule_uses_the_documented_minimum_decay_rate():
    """A mode decaying slower than MIN_DECAY_RATE counts as not stable, a faster one as stable;
    simulate, simulate_peaks, simulate_frame and the objectives all follow the same rule."""
    system = quarter_car(kp=[1000.0, 1000.0], ki=0.0, kd=100.0)
    A = system.A.copy()
    # the integral state (a read-out with Ki = 0) made to feed back on itself
    A[0, 5, 5], A[1, 5, 5] = -0.5 * MIN_DECAY_RATE, -2.0 * MIN_DECAY_RATE
    slow = dataclasses.replace(system, A=A)
    np.testing.assert_array_equal(slow.stable(), [False, True])
    road = quarter_car_road(horizon=6.0)
    np.testing.assert_array_equal(simulate(slow, road, outputs=["zs"]).stable, [False, True])
    np.testing.assert_array_equal(simulate_peaks(slow, road, ["zs"]).stable, [False, True])
    with pytest.raises(UnstableDesignError, match="decays slower than the minimum rate"):
        simulate_frame(slow.design(0), road)


@pytest.mark.parametrize("make", [objectives.QuarterCarCB, objectives.QuarterCarLQR,
                                  objectives.FullCarCB, objectives.FullCarLQR])
def test_objectives_and_models_agree_on_stability_over_the_whole_range(make):
    """500 designs drawn over the variables' whole physical range (log-uniform gains from 0 to
    1e6): the objective's stable flag is the model's, every cost is finite, every stable
    design simulates without UnstableDesignError."""
    objective = make()
    rng = np.random.default_rng(500)
    X = np.empty((500, len(objective.variables)))
    for k, v in enumerate(objective.variables):
        low, high, _ = objectives.RANGES[objectives.kind(v)]
        X[:, k] = (10.0 ** rng.uniform(0, np.log10(high), 500) if objectives.kind(v)
                   in ("kp", "ki", "kd") else rng.uniform(low, high, 500))
    kinds = np.array([objectives.kind(v) for v in objective.variables])
    X[:50, kinds == "ki"] = 0.0                              # read-out integrators
    # soft, undamped, integral-only corners: unstable (m s'' + c s' + k s + Ki int(s) = 0
    # is Hurwitz only if c k > m Ki)
    weak = {"ks": 1000.0, "cs": 0.0, "kp": 0.0, "ki": 1e6, "kd": 0.0}
    for name, value in weak.items():
        X[50:80, kinds == name] = value
    ev = objective.evaluate(X)
    assert np.all(np.isfinite(ev.J)) and np.all(np.isfinite(ev.g))
    np.testing.assert_array_equal(ev.stable, objective.system(X).stable())
    assert 30 <= (~ev.stable).sum() <= 450                   # a real mix
    for i in np.flatnonzero(ev.stable)[:3]:
        simulate_frame(objective.system(X[i]), objective.road)


def test_importing_the_package_starts_no_process_thread_or_file(tmp_path):
    """Importing (and running a simulation) leaves the process as it was: no child process,
    no extra thread, no file in /dev/shm, no change to the C library's malloc settings."""
    script = tmp_path / "probe.py"
    script.write_text(
        "import os, threading\n"
        "shm = set(os.listdir('/dev/shm')) if os.path.isdir('/dev/shm') else set()\n"
        "threads = threading.active_count()\n"
        "import suspension_helpers as sh, multiprocessing\n"
        "sh.simulate_peaks(sh.full_car(kp=[1000.0] * 4), sh.full_car_road(), ['z'])\n"
        "assert not multiprocessing.active_children(), multiprocessing.active_children()\n"
        "assert threading.active_count() == threads, threading.enumerate()\n"
        "now = set(os.listdir('/dev/shm')) if os.path.isdir('/dev/shm') else set()\n"
        "assert now == shm, now - shm\n"
        "import suspension_helpers.simulation as s\n"
        "assert 'ctypes' not in vars(s) and 'atexit' not in vars(s)\n"
        "print('clean')\n", encoding="utf-8")
    out = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0 and out.stdout.strip() == "clean", out.stderr


@pytest.mark.parametrize("model", ["quarter", "full"])
def test_peak_summary_transition_is_the_systems_matrix_exponential(model):
    """PeakSummary.transition, the system's block of the discretisation with the road's slope
    states, equals expm(A dt) of the system alone (scipy, design by design), 0 for an unstable
    design; lyapunov_tail from it equals the tail from its own exponential."""
    import scipy.linalg

    from suspension_helpers.models import with_weighting

    rng = np.random.default_rng(11)
    if model == "quarter":
        X = random_designs(rng, 6)
        X[0] = [15000, 400, 1, 150000, 1]                    # unstable
        system = quarter_car(ks=X[:, 0], cs=X[:, 1], kp=X[:, 2], ki=X[:, 3], kd=X[:, 4])
        system, road, name = with_weighting(system, "zs_acc", "Wk"), quarter_car_road(), "zs_acc_Wk"
    else:
        X, (kp, ki, kd) = random_designs(rng, 6, per_corner=True)
        system = full_car(ksf=X[:, 0], csf=X[:, 1], kp=kp, ki=ki, kd=kd)
        road, name = full_car_road(), "z_acc"
    s = simulate_peaks(system, road, [name])
    for i in range(system.n_designs):
        if s.stable[i]:
            np.testing.assert_allclose(s.transition[i], scipy.linalg.expm(system.A[i] * road.dt),
                                       rtol=1e-12, atol=1e-14)
        else:
            assert not s.transition[i].any()
    assert not s.stable.all() or model == "full"
    own = simulation.lyapunov_tail(system, [name], np.ones(1), s.final_state, road.dt, s.stable)
    given = simulation.lyapunov_tail(system, [name], np.ones(1), s.final_state, road.dt, s.stable,
                                     s.transition)
    np.testing.assert_allclose(given, own, rtol=1e-10)
    assert np.all(given[s.stable] > 0) and not given[~s.stable].any()
