"""Tests for suspension_helpers.metrics against hand numbers and hand-made signals."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from suspension_helpers import (
    FullCarParameters,
    QuarterCarParameters,
    full_car,
    full_car_road,
    quarter_car,
    quarter_car_road,
    simulate,
)
from suspension_helpers import metrics, report
from suspension_helpers.roads import RoadInput
from suspension_helpers.simulation import SimulationResult


# ---------------------------------------------------------------------------------------------
# the paper's frequency formulas (section 4.2)

def test_quarter_car_table2_hand_numbers():
    # RR = 35000 * 190000 / 225000; fn = sqrt(RR / 375) / (2 pi); zeta = 1000 / sqrt(4*35000*375)
    assert metrics.ride_rate(35000, 190000) == pytest.approx(29555.6, abs=0.05)
    assert metrics.ride_frequency(35000, 190000, 375) == pytest.approx(1.4129, abs=5e-5)
    assert metrics.damping_ratio(1000, 35000, 375) == pytest.approx(0.1380, abs=5e-5)
    fd = metrics.damped_frequency(1.412940, 0.138013)
    assert fd == pytest.approx(1.412940 * math.sqrt(1 - 0.138013 ** 2), rel=1e-12)
    assert fd == pytest.approx(1.3994, abs=5e-5)
    out = metrics.quarter_car_frequencies(QuarterCarParameters.from_table())
    assert out["ride_rate"] == pytest.approx(29555.556, abs=1e-3)
    assert out["ride_frequency"] == pytest.approx(1.41294, abs=1e-5)
    assert out["damping_ratio"] == pytest.approx(0.138013, abs=1e-6)
    assert out["damped_frequency"] == pytest.approx(1.39942, abs=1e-5)


def test_frequency_formulas_vectorised_and_overdamped():
    ks = np.array([15000.0, 35000.0, 73462.0])
    out = metrics.quarter_car_frequencies(QuarterCarParameters.from_table(), ks=ks,
                                          cs=[400.0, 1000.0, 2578.0])
    rr = ks * 190000 / (ks + 190000)
    np.testing.assert_allclose(out["ride_rate"], rr, rtol=1e-15)
    np.testing.assert_allclose(out["ride_frequency"], np.sqrt(rr / 375) / (2 * np.pi),
                               rtol=1e-15)
    # docs/decisions.md §7: Table 5's Ks = 73462 gives a ride frequency near 1.89 Hz
    assert out["ride_frequency"][2] == pytest.approx(1.89, abs=0.01)
    # critically damped and beyond: no oscillation
    assert metrics.damped_frequency(1.4, 1.0) == 0.0
    assert metrics.damped_frequency(1.4, 2.5) == 0.0
    np.testing.assert_allclose(metrics.damped_frequency(1.0, [0.0, 0.6, 1.2]), [1.0, 0.8, 0.0])


@pytest.mark.parametrize("rear_spring, f_rear", [("3800", 0.5278), ("38000", 1.5389)])
def test_full_car_frequencies_with_axle_load_share(rear_spring, f_rear):
    p = FullCarParameters.from_table(rear_spring=rear_spring)
    out = metrics.full_car_frequencies(p)
    mf = 1500 * 1.7 / 3.1 / 2                               # 411.29 kg, docs/decisions.md §2
    mr = 1500 * 1.4 / 3.1 / 2                               # 338.71 kg
    assert metrics.corner_sprung_masses(p) == pytest.approx((mf, mr), rel=1e-15)
    assert mf == pytest.approx(411.29, abs=0.01) and mr == pytest.approx(338.71, abs=0.01)
    ksr = float(rear_spring)
    rrf = 35000 * 190000 / 225000
    rrr = ksr * 190000 / (ksr + 190000)
    assert out["front_ride_rate"] == pytest.approx(rrf, rel=1e-14)
    assert out["rear_ride_rate"] == pytest.approx(rrr, rel=1e-14)
    assert out["front_ride_frequency"] == pytest.approx(1.3492, abs=1e-4)   # docs/decisions.md §2: ~1.35
    assert out["rear_ride_frequency"] == pytest.approx(f_rear, abs=1e-4)    # ~0.53 / ~1.54
    assert out["front_damping_ratio"] == pytest.approx(1000 / math.sqrt(4 * 35000 * mf),
                                                       rel=1e-13)
    assert out["rear_damping_ratio"] == pytest.approx(1100 / math.sqrt(4 * ksr * mr),
                                                      rel=1e-13)
    zf = out["front_damping_ratio"]
    assert out["front_damped_frequency"] == pytest.approx(
        out["front_ride_frequency"] * math.sqrt(1 - zf ** 2), rel=1e-13)
    # pitch and roll (the module's stated single-mode formulas)
    k_pitch = 2 * (rrf * 1.4 ** 2 + rrr * 1.7 ** 2)
    k_roll = 2 * 1.5 ** 2 * (rrf + rrr)
    assert out["pitch_frequency"] == pytest.approx(math.sqrt(k_pitch / 2100) / (2 * math.pi),
                                                   rel=1e-13)
    assert out["roll_frequency"] == pytest.approx(math.sqrt(k_roll / 460) / (2 * math.pi),
                                                  rel=1e-13)
    c_pitch = 2 * (1000 * 1.4 ** 2 + 1100 * 1.7 ** 2)
    assert out["pitch_damping_ratio"] == pytest.approx(
        c_pitch / (2 * math.sqrt(k_pitch * 2100)), rel=1e-13)
    c_roll = 2 * 1.5 ** 2 * (1000 + 1100)
    assert out["roll_damping_ratio"] == pytest.approx(c_roll / (2 * math.sqrt(k_roll * 460)),
                                                      rel=1e-13)


def test_full_car_frequencies_design_overrides():
    p = FullCarParameters.from_table()
    out = metrics.full_car_frequencies(p, ksf=[33786.0, 50000.0], ksr=28037.0, csf=1553.0,
                                       csr=1424.0)
    mf, mr = metrics.corner_sprung_masses(p)
    rrf = np.array([33786.0, 50000.0]) * 190000 / (np.array([33786.0, 50000.0]) + 190000)
    np.testing.assert_allclose(out["front_ride_frequency"], np.sqrt(rrf / mf) / (2 * np.pi),
                               rtol=1e-14)
    assert out["rear_damping_ratio"] == pytest.approx(1424 / math.sqrt(4 * 28037 * mr))


# ---------------------------------------------------------------------------------------------
# response metrics on hand-made signals

def make_result(signals, dt, end_of_input, stable=None, names=("y",)):
    signals = np.asarray(signals, float)
    if signals.ndim == 1:
        signals = signals[None, None, :]
    elif signals.ndim == 2:
        signals = signals[:, None, :]
    N, _, T = signals.shape
    t = np.arange(T) * dt
    road = RoadInput(t, np.zeros((1, T)), np.zeros((1, T)), ("qc",), np.zeros(1),
                     float(end_of_input))
    stable = np.ones(N, bool) if stable is None else np.asarray(stable, bool)
    return SimulationResult(t, list(names), signals, stable, road, None)


def test_settling_time_exponential_decay():
    """y = exp(-(t - t0)/tau) after t0 (peak 1 at t0): inside 2 % from t0 + tau ln 50."""
    dt, t0, tau = 0.001, 2.0, 0.8
    t = np.arange(int(20 / dt) + 1) * dt
    y = np.where(t >= t0, np.exp(-(t - t0) / tau), 0.0)
    res = make_result(y, dt, end_of_input=t0)
    # from the start (the default): t0 + tau ln 50, wherever the input ends
    ts = metrics.settling_time(res, "y")[0]
    assert t0 + tau * math.log(50) <= ts <= t0 + tau * math.log(50) + dt + 1e-9
    later = make_result(y, dt, end_of_input=t0 + 1.0)
    assert metrics.settling_time(later, "y")[0] == ts
    # from the end of the input (the earlier definition)
    ts = metrics.settling_time(res, "y", since="end_of_input")[0]
    want = tau * math.log(50)
    assert want <= ts <= want + dt + 1e-9
    ts5 = metrics.settling_time(res, "y", band=0.05, since="end_of_input")[0]
    assert tau * math.log(20) <= ts5 <= tau * math.log(20) + dt + 1e-9
    # counted from the end of the input: a later end shortens it
    assert metrics.settling_time(later, "y", since="end_of_input")[0] == pytest.approx(
        ts - 1.0, abs=1e-12)
    # already inside the band when the input ends: 0
    late = make_result(y, dt, end_of_input=t0 + 10 * tau)
    assert metrics.settling_time(late, "y", since="end_of_input")[0] == 0.0


def damped_sine_crossing(sigma, omega, band):
    """Last time |exp(-sigma t) sin(omega t)| equals band * its peak, found analytically."""
    def y(t):
        return math.exp(-sigma * t) * math.sin(omega * t)

    t1 = math.atan2(omega, sigma) / omega                   # first extremum (the peak)
    peak = y(t1)
    limit = band * peak
    k = 0
    while abs(y(t1 + (k + 1) * math.pi / omega)) > limit:   # extrema every pi / omega
        k += 1
    tk = t1 + k * math.pi / omega
    zero = (math.floor(omega * tk / math.pi) + 1) * math.pi / omega
    return brentq(lambda s: abs(y(s)) - limit, tk, zero, xtol=1e-13), peak


def test_settling_time_damped_sine():
    sigma, omega, dt = 1.22, 2 * math.pi * 1.4, 1e-4       # ~ the Table 2 body mode
    t = np.arange(int(12 / dt) + 1) * dt
    y = np.exp(-sigma * t) * np.sin(omega * t)
    crossing, peak = damped_sine_crossing(sigma, omega, 0.02)
    assert np.abs(y).max() == pytest.approx(peak, rel=1e-6)
    res = make_result(np.vstack([y, -2.5 * y]), dt, end_of_input=0.5)
    for value in metrics.settling_time(res, "y"):           # scale and sign do not matter
        assert crossing - 1e-6 <= value <= crossing + dt + 1e-6
    for value in metrics.settling_time(res, "y", since="end_of_input"):
        assert crossing - 0.5 - 1e-6 <= value <= crossing - 0.5 + dt + 1e-6
    assert 2.5 < crossing < 3.5


def test_settling_time_infinite_when_still_outside_and_for_unstable():
    dt = 0.01
    t = np.arange(1001) * dt
    undamped = np.sin(2 * np.pi * t + 0.3)
    decayed = np.exp(-t) * np.sin(2 * np.pi * t)
    res = make_result(np.vstack([undamped, decayed, decayed]), dt, end_of_input=1.0,
                      stable=[True, True, False])
    for since in ("start", "end_of_input"):   # a hand-made result: nothing to extend
        ts = metrics.settling_time(res, "y", since=since)
        assert ts[0] == math.inf
        assert np.isfinite(ts[1]) and ts[1] > 0
        assert ts[2] == math.inf
        # a signal that grows to its peak at the very end is outside at the end too
        ramp = make_result(t, dt, end_of_input=0.0)
        assert metrics.settling_time(ramp, "y", since=since)[0] == math.inf


def test_peak_and_rms_on_known_signals():
    dt = 0.001
    t = np.arange(3000) * dt                                 # exactly 3 periods of 1 Hz
    sine = 0.7 * np.sin(2 * np.pi * t)
    square = np.where((t % 1.0) < 0.5, 2.0, -2.0)
    const = np.full(t.size, -3.0)
    res = make_result(np.vstack([sine, square, const, sine]), dt, end_of_input=0.0,
                      stable=[True, True, True, False])
    np.testing.assert_allclose(metrics.peak(res, "y")[:3], [0.7, 2.0, 3.0], rtol=1e-12)
    np.testing.assert_allclose(metrics.rms(res, "y")[:3], [0.7 / math.sqrt(2), 2.0, 3.0],
                               rtol=1e-12)
    assert metrics.peak(res, "y")[3] == math.inf and metrics.rms(res, "y")[3] == math.inf
    with pytest.raises(KeyError, match="not simulated"):
        metrics.peak(res, "zs")


# ---------------------------------------------------------------------------------------------
# response_metrics on simulated cars

def test_response_metrics_quarter_car():
    system = quarter_car(kp=[12225.0, 1.0], ki=[22241.0, 150000.0], kd=[841.7, 1.0],
                         ks=[35000.0, 15000.0], cs=[1000.0, 400.0])
    res = simulate(system, quarter_car_road())
    table = metrics.response_metrics(res)
    assert list(table["stable"]) == [True, False]
    expect = {"rms_sprung_acc": ("zs_acc", "rms"), "peak_sprung_acc": ("zs_acc", "peak"),
              "peak_jerk": ("zs_jerk", "peak"), "peak_sprung_disp": ("zs", "peak"),
              "peak_travel": ("travel_qc", "peak"),
              "peak_tyre_deflection": ("tyre_deflection_qc", "peak"),
              "peak_unsprung_disp": ("zu", "peak"), "peak_force": ("force_qc", "peak"),
              "peak_sprung_vel": ("zs_dot", "peak"), "peak_unsprung_vel": ("zu_dot", "peak"),
              "peak_unsprung_acc": ("zu_acc", "peak"), "rms_unsprung_acc": ("zu_acc", "rms")}
    for column, (name, kind) in expect.items():
        sig = res[name][0]
        want = np.abs(sig).max() if kind == "peak" else np.sqrt(np.mean(sig ** 2))
        assert table.loc[0, column] == pytest.approx(want, rel=1e-14), column
        assert table.loc[1, column] == math.inf, column
    assert table.loc[0, "settling_time"] == pytest.approx(metrics.settling_time(res, "zs")[0])


def brute_force_settling(t, y, band=0.02):
    """The first sample after which |y| never again exceeds band * its peak, by a loop."""
    y = np.abs(y)
    for k in range(y.size - 1, -1, -1):
        if y[k] > band * y.max():
            return t[k + 1]
    return 0.0


def test_settling_time_of_a_simulated_car_by_brute_force():
    """Definition checked sample by sample: from the start, and (the earlier definition)
    counted from the time the wheel leaves the last bump."""
    res = simulate(quarter_car(), quarter_car_road(horizon=15.0))
    settle = brute_force_settling(res.t, res["zs"][0])
    assert res.road.end_of_input == pytest.approx(5.5)
    assert metrics.settling_time(res, "zs")[0] == pytest.approx(settle, abs=1e-12)
    assert metrics.settling_time(res, "zs", since="end_of_input")[0] == pytest.approx(
        settle - res.road.end_of_input, abs=1e-12)
    assert settle - res.road.end_of_input > 0.5            # the body still rings at 5.5 s


def test_settling_time_extends_the_run_until_the_signal_has_settled():
    """A lightly damped design still outside the band at the end of an 8 s run: the run is
    extended (the horizon doubled, same road) and the result equals the brute-force
    settling time on a run long enough from the start; the earlier definition reports inf."""
    system = quarter_car(cs=[100.0, 1000.0])                 # zeta ~ 0.01 and Table 2
    short = simulate(system, quarter_car_road(horizon=8.0), outputs=["zs_acc"])
    assert metrics.settling_time(short, "zs_acc", since="end_of_input")[0] == math.inf
    long = simulate(system, quarter_car_road(horizon=64.0), outputs=["zs_acc"])
    want = [brute_force_settling(long.t, long["zs_acc"][i]) for i in range(2)]
    assert 8.0 < want[1] < want[0] < 64.0                   # both needed the extension
    np.testing.assert_allclose(metrics.settling_time(short, "zs_acc"), want, rtol=0,
                               atol=1e-9)


def test_settling_time_stops_at_its_limit():
    """A body damped at zeta ~ 1e-4 (time constant about 20 minutes, stable by the rule)
    rings on after the bump at a fair share of its peak acceleration: the run is extended
    to SETTLING_LIMIT, then the settling time is +inf."""
    system = quarter_car(cs=1.0, params=QuarterCarParameters.from_table(ct=0.0))
    assert system.stable()[0]
    res = simulate(system, quarter_car_road(horizon=8.0), outputs=["zs_acc"])
    assert metrics.settling_time(res, "zs_acc")[0] == math.inf
    assert metrics.SETTLING_LIMIT == 600.0


@pytest.mark.parametrize("kwargs, pattern", [
    (dict(since="end"), r"parameter 'since' must be one of \('start', 'end_of_input'\); "
                        r"got 'end'"),
    (dict(band=0.0), r"parameter 'band' must be a number in \(0, 1\); got 0.0"),
    (dict(band=1.5), r"parameter 'band' must be a number in \(0, 1\)"),
])
def test_settling_time_bad_definitions(kwargs, pattern):
    res = simulate(quarter_car(), quarter_car_road())
    with pytest.raises(ValueError, match=pattern):
        metrics.settling_time(res, "zs", **kwargs)


# ---------------------------------------------------------------------------------------------
# frequencies of the closed loop

def test_closed_loop_body_mode_of_the_passive_quarter_car_is_the_papers_frequency():
    """With zero gains the closed loop's body mode is the paper's damped ride frequency
    (section 4.2, the tyre in series) to 1 % (measured 0.65 %: the formula neglects the
    wheel's own motion); with Kp only, it follows the stiffness Ks + Kp (to 2 %, measured
    1.7 % at Kp = 150000, where the wheel mode comes nearer)."""
    p = QuarterCarParameters.from_table()
    kp = np.array([0.0, 20000.0, 50000.0, 150000.0])
    f, zeta = metrics.body_modes(quarter_car(p, kp=kp, ki=0.0, kd=0.0))["body"]
    passive = metrics.body_modes(quarter_car(p))["body"][0][0]
    assert f[0] == pytest.approx(passive, rel=1e-12)        # Ki = 0: a read-out integrator
    want = [float(metrics.quarter_car_frequencies(p, ks=p.ks + k)["damped_frequency"])
            for k in kp]
    assert f[0] == pytest.approx(want[0], rel=0.01)
    np.testing.assert_allclose(f, want, rtol=0.02)
    assert np.all(np.diff(f) > 0) and np.all(np.diff(zeta) < 0)   # stiffer, less damped


def test_closed_loop_corner_modes_of_the_passive_full_car_are_the_papers_frequencies():
    """Each corner's ride mode with zero gains: the paper's front and rear frequencies (axle
    share of the body mass, tyre in series) to 2 % (measured 0.6-1.5 %), both rear springs."""
    for rear in ("3800", "38000"):
        p = FullCarParameters.from_table(rear_spring=rear)
        modes = metrics.body_modes(full_car(p))
        formula = metrics.full_car_frequencies(p)
        for c, axle in (("fl", "front"), ("fr", "front"), ("rl", "rear"), ("rr", "rear")):
            assert modes[c][0][0] == pytest.approx(
                float(formula[f"{axle}_damped_frequency"]), rel=0.02), (rear, c)


def test_closed_loop_pitch_and_roll_of_a_decoupled_passive_car():
    """With RRf a = RRr b heave and pitch decouple, and with a stiff tyre the ride rates are
    the springs: the pitch and roll modes are then the single-mode formulas of
    ``metrics.full_car_frequencies`` (undamped, to 1 %)."""
    base = FullCarParameters.from_table(kt=2e6, ct=0.0)
    ksf = 35000.0
    rrf = ksf * base.kt / (ksf + base.kt)
    rrr = rrf * base.a / base.b
    p = base.replace(ksf=ksf, ksr=rrr * base.kt / (base.kt - rrr), csf=0.0, csr=0.0)
    modes = metrics.body_modes(full_car(p))
    formula = metrics.full_car_frequencies(p)
    for mode in ("pitch", "roll"):
        f, zeta = modes[mode]
        assert zeta[0] == pytest.approx(0.0, abs=1e-9)
        assert f[0] == pytest.approx(float(formula[f"{mode}_frequency"]), rel=0.01), mode
    assert modes["heave"][0][0] == pytest.approx(float(formula["front_frequency"] if
                                                     "front_frequency" in formula else
                                                     formula["front_ride_frequency"]),
                                                 rel=0.01)


def test_response_metrics_full_car_columns():
    p = FullCarParameters.from_table(rear_spring="38000")
    res = simulate(full_car(p), full_car_road(horizon=12.0, wheelbase=p.wheelbase))
    table = metrics.response_metrics(res)
    for c in ("fl", "fr", "rl", "rr"):
        for kind, name in (("travel", f"travel_{c}"), ("tyre_deflection",
                                                        f"tyre_deflection_{c}"),
                           ("unsprung_disp", f"zu_{c}"), ("force", f"force_{c}")):
            assert table.loc[0, f"peak_{kind}_{c}"] == pytest.approx(
                np.abs(res[name][0]).max(), rel=1e-14)
    assert table.loc[0, "peak_roll"] == pytest.approx(np.abs(res["phi"][0]).max(), rel=1e-14)
    assert table.loc[0, "peak_pitch"] == pytest.approx(np.abs(res["theta"][0]).max(),
                                                       rel=1e-14)
    assert table.loc[0, "rms_sprung_acc"] == pytest.approx(
        np.sqrt(np.mean(res["z_acc"][0] ** 2)), rel=1e-14)
    for col, name in (("peak_sprung_vel", "z_dot"), ("peak_pitch_acc", "theta_acc"),
                      ("peak_roll_rate", "phi_dot"), ("peak_roll_acc", "phi_acc")):
        assert table.loc[0, col] == pytest.approx(np.abs(res[name][0]).max(), rel=1e-14), col
    for col in table.columns.drop("stable"):                # every column has a readable label
        assert report.metric_label(col)[0]
    for col, name in (("settling_time", "z"), ("settling_time_pitch", "theta"),
                      ("settling_time_roll", "phi")):
        assert table.loc[0, col] == metrics.settling_time(res, name)[0]
        assert 0 <= table.loc[0, col] < math.inf


# ---------------------------------------------------------------------------------------------
# the linear model's range on the bump (issue 22 item 4)

def test_results_outside_the_linear_model_on_the_bump_are_flagged_with_how_far():
    """The paper's road: Table 2's car stays well within (travel 7 % of its limit, the wheel
    never near lifting). A 0.3 m bump 1 m long at 10 m/s throws it: travel 2.8 times the
    0.127 m limit, the wheel 11 times its static tyre deflection above the road (checked here
    from the simulated signals and the static load (ms + mu) g / kt); a stiff PID's force
    is far above the paper's 400 N. The report says so, one sentence per design."""
    from suspension_helpers import RoadSettings, objectives, quarter_car_road, report, simulate
    from suspension_helpers.parameters import GRAVITY

    designs = {"passive": {}, "stiff PID": {"kp": 150000.0, "kd": 3000.0}}
    calm = metrics.compare_designs(objectives.QuarterCarCB(), designs)
    assert calm["within_model"].all() and (calm[["travel_to_limit", "tyre_rise_to_static"]] < 0.1).all().all()
    assert report.outside_model_on_the_bump(calm) == []

    road = quarter_car_road(RoadSettings(height=0.3, length=1.0, speed=10.0))
    objective = objectives.QuarterCarCB(road=road)
    rough = metrics.compare_designs(objective, designs)
    assert not rough["within_model"].any()
    passive = simulate(objective.system(objective.design_vector({})), road)
    p = objective.params
    rise = passive["tyre_deflection_qc"][0].max() / ((p.ms + p.mu) * GRAVITY / p.kt)
    assert rough.loc["passive", "tyre_rise_to_static"] == pytest.approx(rise, rel=1e-12) and rise > 10
    assert rough.loc["passive", "travel_to_limit"] == pytest.approx(
        np.abs(passive["travel_qc"][0]).max() / 0.127, rel=1e-12)
    assert rough.loc["stiff PID", "force_to_limit"] > 50
    sentences = report.outside_model_on_the_bump(rough, "On the quarter car,")
    assert len(sentences) == 2 and sentences[1].startswith("On the quarter car, stiff PID leaves the "
                                                           "linear model's range on the bump: ")
    assert "times the paper's limit" in sentences[1] and "a real tyre leaves it" in sentences[0]
