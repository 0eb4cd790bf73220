"""ISO 8608 random roads and the exact stationary response on them (``random_roads``).

Oracles independent of the package's Lyapunov path: the ISO 8608 PSD itself (Welch estimates of
generated profiles), closed-form variances of the quarter car on a white road velocity (derived
below from the standard integral I4), and long time simulations with the engine, compared
within 3 standard errors by batch means over 4 seeds.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import welch

from suspension_helpers import objectives
from suspension_helpers.ga import GAOptions
from suspension_helpers.models import full_car, quarter_car
from suspension_helpers.parameters import FullCarParameters, QuarterCarParameters
from suspension_helpers import random_roads as rr

OCTAVES = 0.05 * 2.0 ** np.arange(8)          # band edges 0.05, 0.1, ..., 6.4 cycles/m
PAPER_CB = dict(ks=73462.0, cs=2578.0, kp=12225.0, ki=22241.0, kd=841.7)   # Tables 5 and 3
FIELDS = ("a_w", "acceleration", "travel", "tyre_deflection", "tyre_load")


def band_ratios(f, psd, reference):
    """Estimated over reference PSD, averaged over the bins of each octave of OCTAVES."""
    return np.array([psd[(f >= lo) & (f < hi)].mean() / reference[(f >= lo) & (f < hi)].mean()
                     for lo, hi in zip(OCTAVES[:-1], OCTAVES[1:])])


# ---------------------------------------------------------------------------------------------
# part 1: the profiles

@pytest.mark.parametrize("road_class", ["A", "D"])
def test_spatial_psd_within_20_percent_of_iso_8608_in_every_octave(road_class):
    """Welch PSD of both tracks, 4 seeds, 4 km at dx = 2.5 cm (409.6 m segments: 20 bins in
    the lowest octave), against Gd(n) in the octaves 0.05-6.4 cycles/m; other seeds per class.
    Measured: within 1.0 % (A) and 0.8 % (D)."""
    estimates = []
    for seed in range(4) if road_class == "A" else range(10, 14):
        s = rr.RandomRoadSettings(road_class=road_class, speed=10.0, dt=0.0025, length=4000.0,
                                  seed=seed)
        _, z, _ = rr.track_profiles(s)
        f, psd = welch(z, fs=1 / (s.speed * s.dt), nperseg=16384)
        estimates.append(psd.mean(axis=0))
    f, psd = f[1:], np.mean(estimates, axis=0)[1:]
    ratios = band_ratios(f, psd, rr.displacement_psd(f, road_class))
    assert np.all(np.abs(ratios - 1) < 0.2), ratios
    assert np.all(np.abs(ratios - 1) < 0.05), ratios          # what it measures


def test_road_velocity_is_white_with_the_issue_intensity():
    """Temporal Welch PSD of z_dot under the wheel = G_v = (2 pi n0)^2 Gd(n0) v, within 5 %, in
    the octaves of 1-128 Hz (inside the band's 0.2-200 Hz at 20 m/s). Measured: within 0.7 %."""
    estimates = []
    for seed in range(4):
        road = rr.quarter_car_random_road(speed=20.0, seed=seed, length=4000.0)
        f, psd = welch(road.z_dot[0], fs=1 / road.dt, nperseg=2 ** 15)
        estimates.append(psd)
    psd = np.mean(estimates, axis=0)
    for lo in 2.0 ** np.arange(7):
        ratio = psd[(f >= lo) & (f < 2 * lo)].mean() / rr.velocity_psd("C", 20.0)
        assert abs(ratio - 1) < 0.05, (lo, ratio)


def test_slope_is_the_exact_derivative_of_the_height():
    """A full car with a 1e-5 m wheelbase: the rear wheel sees the height 1e-5 m back, so the
    difference quotient must equal the mean of the two slopes to O(1e-5^2 k^2)."""
    h = 1e-5
    road = rr.full_car_random_road(wheelbase=h, length=500.0, speed=10.0, dt=0.002)
    quotient = (road.z[0] - road.z[2]) / h * road.settings.speed
    mean_velocity = (road.z_dot[0] + road.z_dot[2]) / 2
    assert np.max(np.abs(quotient - mean_velocity)) < 1e-6 * np.max(np.abs(mean_velocity))


def test_tracks_delays_start_and_seeds():
    s = rr.RandomRoadSettings(speed=10.0, dt=0.002, length=1000.0, seed=3)
    dx = s.speed * s.dt
    road = rr.full_car_random_road(s, wheelbase=155 * dx)
    assert road.wheels == ("fl", "fr", "rl", "rr") and road.smooth
    np.testing.assert_allclose(road.delays, [0, 0, 155 * s.dt, 155 * s.dt], rtol=1e-12)
    np.testing.assert_allclose(road.z[2, 155:], road.z[0, :-155], atol=1e-12)   # rear: delayed
    np.testing.assert_allclose(road.z_dot[3, 155:], road.z_dot[1, :-155], atol=1e-12)
    assert np.all(road.z[:, 0] == 0) and np.all(road.z_dot[:, 0] == 0)         # at rest at 0
    assert abs(np.corrcoef(road.z_dot[0], road.z_dot[1])[0, 1]) < 0.05         # independent
    same = rr.full_car_random_road(s.replace(coherence="identical"), wheelbase=155 * dx)
    assert np.array_equal(same.z[0], same.z[1]) and np.array_equal(same.z[0], road.z[0])
    assert np.array_equal(rr.quarter_car_random_road(s).z[0], road.z[0])      # reproducible
    assert not np.allclose(rr.quarter_car_random_road(s, seed=4).z[0], road.z[0])
    qc = rr.quarter_car_random_road(s)
    assert qc.wheels == ("qc",) and qc.t.size == 50000 and qc.dt == pytest.approx(0.002)


# ---------------------------------------------------------------------------------------------
# part 2: the exact stationary response

def closed_form_variances(p: QuarterCarParameters, ks, cs, W):
    """Quarter car with ct = 0 on a white road velocity of intensity W: var = W I with
    I = (1/2 pi) integral |H(j w)|^2 dw, H from zr_dot, by the table integral I4 (James, Nichols
    and Phillips 1947) over Delta = ms mu s^4 + (ms + mu) cs s^3 + (ms (ks + kt) + mu ks) s^2 +
    cs kt s + ks kt. Body acceleration s kt (cs s + ks) / Delta, travel -kt ms s / Delta (the
    classic result: independent of ks and kt), tyre deflection -s (ms mu s^2 + (ms + mu) cs s +
    (ms + mu) ks) / Delta. Cf. Gobbi and Mastinu, J. Sound Vib. 245 (2001)."""
    ms, mu, kt, M = p.ms, p.mu, p.kt, p.ms + p.mu
    acceleration = (kt * cs / ms ** 2 + ks ** 2 * M / (cs * ms ** 2)) / 2
    travel = M / (2 * cs)
    tyre = (mu / cs + M ** 2 * cs / (kt * ms ** 2) - 2 * M * ks * mu / (cs * kt * ms)
            + M ** 3 * ks ** 2 / (cs * kt ** 2 * ms ** 2)) / 2
    return W * acceleration, W * travel, W * tyre


@pytest.mark.parametrize("gains", [None, dict(kp=20000.0, ki=0.0, kd=1500.0)],
                         ids=["passive", "pd_ki0"])
def test_exact_variances_against_closed_form(gains):
    """Relative 1e-9. With Ki = 0 the PID is a spring kp and a damper kd beside ks, cs, and its
    integral state a read-out integrator that must be left out of the Lyapunov equation."""
    p = QuarterCarParameters.from_table(ct=0.0)
    system = quarter_car(p, ks=[20000.0, 35000.0, 80000.0], cs=[500.0, 1000.0, 4000.0],
                         **(gains or {}))
    r = rr.stationary_response(system, "C", 20.0)
    g = gains or {}
    acc, travel, tyre = closed_form_variances(p, system.designs["ks"] + g.get("kp", 0.0),
                                              system.designs["cs"] + g.get("kd", 0.0),
                                              rr.velocity_psd("C", 20.0) / 2)
    np.testing.assert_allclose(r.acceleration ** 2, acc, rtol=1e-9)
    np.testing.assert_allclose(r.travel[:, 0] ** 2, travel, rtol=1e-9)
    np.testing.assert_allclose(r.tyre_deflection[:, 0] ** 2, tyre, rtol=1e-9)
    np.testing.assert_allclose(r.tyre_load[:, 0], r.tyre_deflection[:, 0] * p.kt
                               / ((p.ms + p.mu) * 9.80665), rtol=1e-12)
    np.testing.assert_allclose(r.travel_exceedance[:, 0], [math.erfc(0.127 / (math.sqrt(2) * t))
                                                            for t in r.travel[:, 0]], rtol=1e-9)


def test_small_integral_gain_tends_to_the_read_out_integrator_case():
    ki = np.array([0.0, 1.0, 10.0])
    r = rr.stationary_response(quarter_car(kp=5000.0, ki=ki, kd=500.0), "C", 20.0)
    np.testing.assert_allclose(r.a_w[1:], r.a_w[0], rtol=1e-5)
    np.testing.assert_allclose(r.travel[1:, 0], r.travel[0, 0], rtol=1e-4)


def test_scaling_with_class_and_speed():
    """RMS ~ sqrt(Gd(n0)) (class B = 2 x class A) and ~ sqrt(v) (W = G_v / 2 is ~ v and the car
    does not depend on v): exact for w = 2, every output, to 1e-9."""
    system = quarter_car(**PAPER_CB)
    a, b = rr.stationary_response(system, "A", 10.0), rr.stationary_response(system, "B", 10.0)
    fast = rr.stationary_response(system, "A", 40.0)
    for field in FIELDS:
        np.testing.assert_allclose(getattr(b, field), 2 * getattr(a, field), rtol=1e-9)
        np.testing.assert_allclose(getattr(fast, field), 2 * getattr(a, field), rtol=1e-9)
    h = rr.stationary_response(system, "H", 10.0)
    np.testing.assert_allclose(h.travel, 128 * a.travel, rtol=1e-9)


@pytest.fixture(scope="module", params=[10.0, 20.0], ids=["10 m/s", "20 m/s"])
def long_roads(request):
    """4 seeds x 300 s of class C, band 0.01-40 cycles/m (the tyre-deflection variance above
    the band, Gd(n0) n0^2 / 40, is 0.2-0.4 % of its variance), a sample every 6 mm."""
    v = request.param
    return v, [rr.quarter_car_random_road(speed=v, length=300.0 * v, dt=0.006 / v,
                                          band=(0.01, 40.0), seed=s) for s in range(4)]


@pytest.mark.parametrize("design", [{}, PAPER_CB], ids=["passive", "paper_cb_pid"])
def test_exact_response_against_long_simulations(long_roads, design):
    """|simulated - exact| <= 3 standard errors (batch means, 10 batches of ~29 s per seed, 40
    in all), for every RMS measure and for the Gaussian exceedance at 1.5 sigma of the travel.
    Measured: RMS errors of 0.01-0.3 % against standard errors of 0.5-1.5 %; the exceedance
    (0.134) 1.0-1.6 % against 3.4-4.6 %."""
    speed, roads = long_roads
    system = quarter_car(**design)
    exact = rr.stationary_response(system, "C", speed)
    limit = 1.5 * exact.travel[0, 0]
    exact = rr.stationary_response(system, "C", speed, travel_limit=limit)
    estimate, error = rr.simulated_response(system, roads, travel_limit=limit)
    for field in FIELDS + ("travel_exceedance",):
        e, s, u = (np.ravel(getattr(r, field)) for r in (exact, estimate, error))
        assert np.all(u < (0.08 if field == "travel_exceedance" else 0.02) * e), (field, u / e)
        assert np.all(np.abs(s - e) <= 3 * u), (field, (s - e) / u)


def test_full_car_by_simulation_with_identical_tracks():
    """No exact answer on the full car (ValueError). By simulation: identical tracks excite no
    roll, so left and right corners move alike (independent ones: not), and the heave they
    excite in phase is larger."""
    p = FullCarParameters.from_table(rear_spring="38000")
    system = full_car(p)
    with pytest.raises(ValueError, match="quarter car only.*simulated_response"):
        rr.stationary_response(system, "C", 20.0)
    s = rr.RandomRoadSettings(length=3000.0)
    same, same_error = rr.simulated_response(
        system, rr.full_car_random_road(s.replace(coherence="identical"), wheelbase=p.wheelbase))
    apart, _ = rr.simulated_response(system, rr.full_car_random_road(s, wheelbase=p.wheelbase))
    np.testing.assert_allclose(same.travel[:, 0], same.travel[:, 1], rtol=1e-9)
    np.testing.assert_allclose(same.tyre_load[:, 2], same.tyre_load[:, 3], rtol=1e-9)
    assert not np.allclose(apart.travel[:, 0], apart.travel[:, 1], rtol=1e-3)
    assert same.a_w[0] > apart.a_w[0]
    assert np.all((same_error.travel > 0) & (same_error.travel < 0.05 * same.travel))


def test_unstable_designs_and_broken_translation_invariance():
    system = quarter_car(ks=[15000.0, 35000.0], cs=400.0, kp=1.0, ki=[150000.0, 1.0], kd=1.0)
    r = rr.stationary_response(system, "C", 20.0)
    assert list(r.stable) == [False, True]
    assert np.isinf(r.a_w[0]) and np.isinf(r.tyre_load[0, 0]) and np.isfinite(r.a_w[1])
    grounded = quarter_car()
    grounded.A[:, 1, 0] -= 10.0                    # a spring from the body to the ground
    with pytest.raises(ValueError, match="not invariant to a rigid translation"):
        rr.stationary_response(grounded, "C", 20.0)


# ---------------------------------------------------------------------------------------------
# the GA objective

def test_objective_cost_penalties_bounds_and_ga():
    objective = rr.QuarterCarRandomRoad(road_class="C", speed=20.0)
    lower, upper = objective.bounds()
    np.testing.assert_array_equal(lower, objectives.QuarterCarCB().bounds()[0])
    np.testing.assert_array_equal(upper, objectives.QuarterCarCB().bounds()[1])
    X = np.array([[35000.0, 1000.0, 1.0, 1.0, 1.0], [15000.0, 400.0, 1.0, 150000.0, 1.0],
                  [80000.0, 400.0, 1.0, 1.0, 1.0]])
    e = objective.evaluate(X)
    r = rr.stationary_response(objective.system(X), "C", 20.0)
    assert list(e.stable) == [True, False, True] and e.J[1] == objectives.UNSTABLE_COST
    np.testing.assert_allclose(e.f[[0, 2]], r.a_w[[0, 2]], rtol=1e-12)
    g = np.stack([r.tyre_load[:, 0] - 1 / 3, r.travel[:, 0] - 0.127 / 3], axis=1)
    np.testing.assert_allclose(e.g[[0, 2]], g[[0, 2]], rtol=1e-12)
    assert g[2, 0] > 0                              # stiff and underdamped: tyre load too high
    np.testing.assert_allclose(e.J[[0, 2]], r.a_w[[0, 2]] + 1e4 * np.maximum(g[[0, 2]], 0).sum(1))
    np.testing.assert_array_equal(objective(X), e.J)
    run = objective.optimise(GAOptions(population_size=20, max_generations=5, seed=1))
    assert np.all((run.x >= lower) & (run.x <= upper))
    assert run.fun == pytest.approx(objective(run.x)[0], rel=1e-12) and run.fun < 10


# ---------------------------------------------------------------------------------------------
# part 4: bad input

@pytest.mark.parametrize("changes, message", [
    (dict(road_class="I"), r"'road_class' must be one of the ISO 8608 classes \('A', 'B', "
                           r"'C', 'D', 'E', 'F', 'G', 'H'\); got 'I'"),
    (dict(road_class="c"), r"'road_class' .* got 'c'"),
    (dict(speed=0.0), r"'speed' must be a number in \[0.1, 70\] m/s; got 0.0"),
    (dict(speed=-5), r"'speed' must be a number in \[0.1, 70\] m/s; got -5"),
    (dict(speed=80.0, dt=1e-4), r"'speed' must be a number in \[0.1, 70\] m/s; got 80.0"),
    (dict(length=50.0), r"'length' must be a number in \[100, 1e\+06\] m \(at least the "
                        r"longest wavelength of the band, 1 / 0.01 cycles/m\); got 50.0"),
    (dict(length=400.0, band=(0.001, 10.0)), r"'length' .*\[1000, .*1 / 0.001 .*got 400.0"),
    (dict(seed=1.5), r"'seed' must be an integer in \[0, 2\*\*32 - 1\] \(a bool is not an "
                     r"integer\); got 1.5"),
    (dict(seed=True), r"'seed' .* got True"),
    (dict(seed="7"), r"'seed' .* got '7'"),
    (dict(seed=-1), r"'seed' .* got -1"),
    (dict(coherence="correlated"), r"'coherence' must be one of \('independent', "
                                   r"'identical'\); got 'correlated'"),
    (dict(coherence=None), r"'coherence' .* got None"),
    (dict(dt=0.002), r"'speed' x 'dt' = 0.04 m must be at most 1 / \(4 x 10 cycles/m\) = "
                     r"0.025 m"),
    (dict(band=(1.0, 0.5)), r"'band' must be \(lowest, highest\) cycles/m .*got \(1.0, 0.5\)"),
    (dict(lead_in=0.0), r"'lead_in' must be a number in \[0.1, 1000\] m; got 0.0"),
    (dict(length=1e5, dt=1e-3), r"give 5000000 samples; at most 2,000,000"),
    (dict(horizon=10.0), r"unknown road parameter\(s\) \['horizon'\]"),
])
def test_bad_road_settings(changes, message):
    with pytest.raises(ValueError, match=message):
        rr.quarter_car_random_road(**changes)


def test_bad_arguments_of_the_responses_and_the_objective():
    system = quarter_car()
    with pytest.raises(ValueError, match=r"'road_class' .* got 'Z'"):
        rr.stationary_response(system, "Z", 20.0)
    with pytest.raises(ValueError, match=r"'speed' must be a number in \[0.1, 70\] m/s; got 0"):
        rr.stationary_response(system, "C", 0)
    with pytest.raises(ValueError, match=r"'travel_limit' must be a number in \[0.0001, 1\] m"):
        rr.stationary_response(system, "C", 20.0, travel_limit=-1.0)
    road = rr.quarter_car_random_road(length=100.0)
    with pytest.raises(ValueError, match=r"'batches' must be an integer >= 2; got 1"):
        rr.simulated_response(system, road, batches=1)
    with pytest.raises(ValueError, match=r"'warm_up' \(10 s\) leaves fewer than"):
        rr.simulated_response(system, road, warm_up=10.0, batches=10 ** 6)
    with pytest.raises(ValueError, match=r"'wheelbase' must be a finite number > 0 m; got 0"):
        rr.full_car_random_road(wheelbase=0)
    with pytest.raises(ValueError, match=r"'road_class' .* got 'X'"):
        rr.QuarterCarRandomRoad(road_class="X")
    with pytest.raises(ValueError, match=r"'tyre_load_limit' must be a number in \[0.01, 10\];"):
        rr.QuarterCarRandomRoad(tyre_load_limit=0)
    with pytest.raises(ValueError, match=r"variables must be distinct names"):
        rr.QuarterCarRandomRoad(variables=("ks", "ct"))
