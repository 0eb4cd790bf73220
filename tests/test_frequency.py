"""Tests for suspension_helpers.frequency against independent oracles:

* a time simulation (``simulate``) of a smoothly ramped sine road: the steady-state amplitude
  and phase of the travel;
* the quarter car's transfer function typed here from eq. (2.1), solved by hand (Cramer's rule)
  per frequency, passive and PID (docs/decisions.md §4: Fa = -(kp s + ki int s + kd s'), +Fa on the
  body, -Fa on the wheel);
* the invariant points of classical quarter-car theory, found numerically as the frequency
  where the curves of very different dampers meet;
* the ISO 2631-1 Annex A formula (``comfort.weighting_magnitude``) for the weighted output;
* the full car's left/right (and, with a = b, front/rear) symmetry and its wheel-hop point;
* validation of the arguments.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from suspension_helpers import FullCarParameters, QuarterCarParameters, full_car, quarter_car
from suspension_helpers import simulate
from suspension_helpers.comfort import weighting_magnitude
from suspension_helpers.frequency import frequency_response, invariant_points, transmissibility
from suspension_helpers.roads import RoadInput

TABLE2 = QuarterCarParameters.from_table()
# distinct values, none equal to Table 2's, so that index and sign errors show
QC = QuarterCarParameters(ms=360.0, mu=47.0, ks=31000.0, cs=1300.0, kt=210000.0, ct=9.0)
PID = dict(kp=12225.0, ki=22241.0, kd=841.7)
CS_SWEEP = np.array([100.0, 300.0, 1000.0, 3000.0, 10000.0, 30000.0])


# ---------------------------------------------------------------------------------------------
# time simulation of a sine road

def ramped_sine_road(f, amplitude=0.01, dt=5e-4, settle=14.0):
    """z = amplitude * r(t) sin(2 pi f t), r a half-cosine ramp over max(2 s, 3 periods):
    z and its slope start at 0; z_dot is the exact derivative."""
    ramp = max(2.0, 3.0 / f)
    t = np.arange(int(round((ramp + settle) / dt)) + 1) * dt
    w = 2 * np.pi * f
    inside = t < ramp
    r = np.where(inside, 0.5 * (1 - np.cos(np.pi * t / ramp)), 1.0)
    r_dot = np.where(inside, 0.5 * np.pi / ramp * np.sin(np.pi * t / ramp), 0.0)
    z = amplitude * r * np.sin(w * t)
    z_dot = amplitude * (r_dot * np.sin(w * t) + r * w * np.cos(w * t))
    return RoadInput(t, z[None], z_dot[None], ("qc",), np.zeros(1), float(t[-1]),
                     settings=None, smooth=True)


def steady_state_phasor(t, y, f, span=2.0):
    """Complex amplitude Y of y ~ Re(Y e^{j w t}) + c, least squares over the last whole
    periods covering at least ``span`` s."""
    periods = np.ceil(span * f)
    keep = t >= t[-1] - periods / f
    w = 2 * np.pi * f
    basis = np.column_stack([np.cos(w * t[keep]), np.sin(w * t[keep]), np.ones(keep.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, y[keep], rcond=None)
    return a - 1j * b


@pytest.mark.parametrize("f", [0.5, 1.4, 5.0, 10.0])
def test_frequency_response_equals_steady_state_of_simulation(f):
    system = quarter_car(TABLE2, cs=[1000.0, 1000.0], kp=[0.0, PID["kp"]],
                         ki=[0.0, PID["ki"]], kd=[0.0, PID["kd"]])
    amplitude = 0.01
    road = ramped_sine_road(f, amplitude)
    sim = simulate(system, road, outputs=["travel_qc"])
    H = frequency_response(system, ["travel_qc"], [f], "qc")[:, 0, 0]
    for i in range(system.n_designs):
        Y = steady_state_phasor(road.t, sim["travel_qc"][i], f)
        # z = A sin(w t) = Re(-j A e^{j w t}): the road's phasor is -j A
        got = Y / (-1j * amplitude)
        assert abs(got) == pytest.approx(abs(H[i]), rel=1e-3)
        assert abs(np.angle(got / H[i])) < 1e-3


# ---------------------------------------------------------------------------------------------
# analytic quarter car, eq. (2.1)

def analytic_quarter_car(p, f, cs, kp=0.0, ki=0.0, kd=0.0):
    """Zs, Zu per unit road displacement, from
    ms s^2 Zs = -K (Zs - Zu),  mu s^2 Zu = K (Zs - Zu) - (ct s + kt)(Zu - Zr),
    K = ks + cs s + kp + ki / s + kd s (spring, damper and PID on the travel), s = j w,
    solved by Cramer's rule."""
    s = 2j * np.pi * np.asarray(f, dtype=float)
    K = p.ks + cs * s + kp + ki / s + kd * s
    tyre = p.ct * s + p.kt
    a11, a12 = p.ms * s**2 + K, -K
    a21, a22 = -K, p.mu * s**2 + K + tyre
    det = a11 * a22 - a12 * a21
    zs = (0.0 * a22 - a12 * tyre) / det
    zu = (a11 * tyre - a21 * 0.0) / det
    return zs, zu


@pytest.mark.parametrize("p", [TABLE2, QC], ids=["table2", "distinct"])
@pytest.mark.parametrize("gains", [{}, PID], ids=["passive", "pid"])
def test_frequency_response_equals_analytic_quarter_car(p, gains):
    f = np.geomspace(0.05, 80.0, 157)
    system = quarter_car(p, **gains)
    names = ["zs", "zu", "travel_qc", "tyre_deflection_qc", "zs_acc", "zu_acc"]
    H = frequency_response(system, names, f, "qc")
    assert H.shape == (1, len(names), f.size)
    zs, zu = analytic_quarter_car(p, f, p.cs, **gains)
    s = 2j * np.pi * f
    want = [zs, zu, zs - zu, zu - 1.0, s**2 * zs, s**2 * zu]
    for k, name in enumerate(names):
        np.testing.assert_allclose(H[0, k], want[k], rtol=1e-10, err_msg=name)


def test_frequency_response_is_vectorised_over_designs():
    cs = np.array([400.0, 1500.0, 5000.0])
    kp = np.array([0.0, 5e4, 1.2e5])
    system = quarter_car(QC, cs=cs, kp=kp, ki=1000.0, kd=200.0)
    f = np.array([0.3, 1.1, 8.0, 40.0])
    H = frequency_response(system, "travel_qc", f, "qc")
    assert H.shape == (3, 1, 4)
    for i in range(3):
        zs, zu = analytic_quarter_car(QC, f, cs[i], kp[i], 1000.0, 200.0)
        np.testing.assert_allclose(H[i, 0], zs - zu, rtol=1e-10)
    assert np.ptp(np.abs(H[:, 0, 1])) > 0.1 * np.abs(H[0, 0, 1])    # designs differ


# ---------------------------------------------------------------------------------------------
# invariant points

def meeting_point(p, key, f_guess, cs=CS_SWEEP):
    """Frequency near ``f_guess`` where the transmissibilities of very different dampers meet:
    the minimum of the spread of log|H| over the dampers (a crossing for the body
    acceleration, a touching point for the travel)."""
    system = quarter_car(p, cs=cs)

    def spread(f):
        return np.ptp(np.log(transmissibility(system, [f], "qc", weighted=False)[key]))

    result = minimize_scalar(spread, bounds=(0.85 * f_guess, 1.05 * f_guess),
                             method="bounded", options={"xatol": 1e-10 * f_guess})
    return result.x


def test_invariant_points_of_the_quarter_car():
    for p in (TABLE2.replace(ct=0.0), QC.replace(ct=0.0)):
        points = invariant_points(p)
        assert set(points) == {"body acceleration", "travel"}
        # the classical values, derived in the docstring of invariant_points
        want = {"body acceleration": p.kt / p.ms, "travel": (p.ms + p.mu) / p.ms}
        sweep = quarter_car(p, cs=CS_SWEEP)
        for key, (f0, value) in points.items():
            assert value == pytest.approx(want[key], rel=1e-9)
            # numerically: where the curves of very different dampers meet
            assert meeting_point(p, key, f0) == pytest.approx(f0, rel=1e-6)
            t = transmissibility(sweep, [f0, 0.8 * f0], "qc", weighted=False)[key]
            np.testing.assert_allclose(t[:, 0], value, rtol=1e-6)          # whatever Cs
            assert np.ptp(t[:, 1]) > 0.2 * t[:, 1].mean()                  # elsewhere not
            # the weighted body acceleration is invariant too (the weighting does not see Cs)
            tw = transmissibility(sweep, [f0], "qc")[key][:, 0]
            np.testing.assert_allclose(tw, tw[0], rtol=1e-6)


def test_invariant_points_with_the_papers_tyre_damping():
    p = TABLE2                                   # ct = 2 N s/m
    points = invariant_points(p)
    assert points["body acceleration"][0] == pytest.approx(9.0317, abs=1e-4)
    assert points["travel"][0] == pytest.approx(3.3301, abs=1e-4)
    sweep = quarter_car(p, cs=CS_SWEEP)
    for key, (f0, value) in points.items():
        t = transmissibility(sweep, [f0], "qc", weighted=False)[key][:, 0]
        np.testing.assert_allclose(t, value, rtol=0.01)
        assert meeting_point(p, key, f0) == pytest.approx(f0, rel=0.01)


# ---------------------------------------------------------------------------------------------
# weighting

@pytest.mark.parametrize("model, wheel", [("quarter", "qc"), ("full", "fl"), ("full", "rr")])
def test_weighted_body_acceleration_is_unweighted_times_wk(model, wheel):
    f = np.geomspace(0.1, 80.0, 61)
    system = (quarter_car(QC, cs=[800.0, 2500.0], kp=[0.0, 3e4]) if model == "quarter"
              else full_car(kp=[1e4, 2e4, 3e4, 4e4], ki=500.0, kd=300.0))
    plain = transmissibility(system, f, wheel, weighted=False)
    weighted = transmissibility(system, f, wheel)
    np.testing.assert_allclose(weighted["body acceleration"],
                               plain["body acceleration"] * weighting_magnitude("Wk", f),
                               rtol=1e-9)
    for key in ("travel", "tyre deflection"):                       # not weighted
        np.testing.assert_allclose(weighted[key], plain[key], rtol=1e-12)


# ---------------------------------------------------------------------------------------------
# full car

def test_full_car_left_right_and_front_rear_symmetry():
    f = np.geomspace(0.2, 50.0, 41)
    p = FullCarParameters.from_table(rear_spring="38000")
    for system in (full_car(p), full_car(p, kp=2e4, ki=3e3, kd=500.0)):
        t = {c: transmissibility(system, f, c) for c in system.corners}
        for left, right in (("fl", "fr"), ("rl", "rr")):
            for key in t[left]:
                np.testing.assert_allclose(t[left][key], t[right][key], rtol=1e-9)
        # front and rear differ (a != b, different springs): the comparison can fail
        assert np.max(np.abs(t["fl"]["travel"] / t["rl"]["travel"] - 1)) > 0.05
    # with a = b and equal front and rear suspensions all four corners agree
    sym = p.replace(a=1.5, b=1.5, ksr=p.ksf, csr=p.csf)
    t = {c: transmissibility(full_car(sym), f, c) for c in ("fl", "fr", "rl", "rr")}
    for c in ("fr", "rl", "rr"):
        for key in t["fl"]:
            np.testing.assert_allclose(t[c][key], t["fl"][key], rtol=1e-9)


def test_full_car_corner_acceleration_at_wheel_hop():
    """ct = 0, w = sqrt(kt/mu): the tyre pushes the body with exactly kt Zr at that corner,
    so the corner point accelerates by kt (1/ms + arm_pitch^2/Iyy + arm_roll^2/Ixx) Zr."""
    p = FullCarParameters.from_table(ct=0.0)
    f0 = np.sqrt(p.kt / p.mu) / (2 * np.pi)
    system = full_car(p, csf=[500.0, 3000.0], csr=[700.0, 2000.0])
    arms = {"fl": p.a, "fr": p.a, "rl": p.b, "rr": p.b}
    for c in system.corners:
        t = transmissibility(system, [f0], c, weighted=False)["body acceleration"][:, 0]
        want = p.kt * (1 / p.ms + arms[c] ** 2 / p.iyy + (p.w / 2) ** 2 / p.ixx)
        np.testing.assert_allclose(t, want, rtol=1e-8)


# ---------------------------------------------------------------------------------------------
# validation

@pytest.mark.parametrize("f", [[1.0, 0.0], [-2.0], [np.nan, 1.0], [np.inf], [], "x"])
def test_bad_frequencies(f):
    with pytest.raises(ValueError, match="'f'"):
        frequency_response(quarter_car(), ["travel_qc"], f, "qc")
    with pytest.raises(ValueError, match="'f'"):
        transmissibility(quarter_car(), f, "qc")


def test_unknown_output_and_wheel():
    with pytest.raises(ValueError, match=r"unknown output\(s\) \['travel_fl'\].*travel_qc"):
        frequency_response(quarter_car(), ["zs", "travel_fl"], [1.0], "qc")
    with pytest.raises(ValueError, match=r"unknown wheel 'fl'; allowed: \['qc'\]"):
        frequency_response(quarter_car(), ["zs"], [1.0], "fl")
    with pytest.raises(ValueError, match=r"unknown wheel 'qc'; allowed: \['fl', 'fr', 'rl'"):
        transmissibility(full_car(), [1.0], "qc")


def test_unstable_designs_are_listed():
    p = TABLE2.replace(ct=0.0)
    system = quarter_car(p, cs=[1000.0, 0.0, 1000.0, 0.0])   # undamped designs 1 and 3
    with pytest.raises(ValueError, match=r"unstable design\(s\) \[1, 3\]"):
        frequency_response(system, ["zs"], [1.0], "qc")
    active = quarter_car(TABLE2, ki=[0.0, 1e6], kp=0.0, kd=0.0)
    assert active.stable().tolist() == [True, False]
    with pytest.raises(ValueError, match=r"unstable design\(s\) \[1\]"):
        transmissibility(active, [1.0], "qc")
    assert frequency_response(active.design(0), ["zs"], [1.0], "qc").shape == (1, 1, 1)
