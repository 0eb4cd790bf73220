"""ISO 8608 random roads (``random_roads``) and the exact stationary response on them
(``ride_response``).

Oracles independent of the package's Lyapunov path: the ISO 8608 PSD itself (Welch estimates of
generated profiles), closed-form variances of the quarter car on a white road velocity (derived
below from the standard integral I4), the full car's variances with the true rear delay by
frequency-domain quadrature (no Pade cascade), and long time simulations with the engine (the
rear delayed by the profile itself), compared within 3 standard errors by batch means over 4
seeds.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg
from scipy.signal import welch

from suspension_helpers import objectives
from suspension_helpers.ga import GAOptions
from suspension_helpers.models import full_car, mode_margins, quarter_car
from suspension_helpers.parameters import FullCarParameters, QuarterCarParameters
from suspension_helpers import random_roads as rr
from suspension_helpers import ride_response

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
    r = ride_response.stationary_response(system, "C", 20.0)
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
    r = ride_response.stationary_response(quarter_car(kp=5000.0, ki=ki, kd=500.0), "C", 20.0)
    np.testing.assert_allclose(r.a_w[1:], r.a_w[0], rtol=1e-5)
    np.testing.assert_allclose(r.travel[1:, 0], r.travel[0, 0], rtol=1e-4)


def test_scaling_with_class_and_speed():
    """RMS ~ sqrt(Gd(n0)) (class B = 2 x class A) and ~ sqrt(v) (W = G_v / 2 is ~ v and the car
    does not depend on v): exact for w = 2, every output, to 1e-9."""
    system = quarter_car(**PAPER_CB)
    a, b = ride_response.stationary_response(system, "A", 10.0), ride_response.stationary_response(system, "B", 10.0)
    fast = ride_response.stationary_response(system, "A", 40.0)
    for field in FIELDS:
        np.testing.assert_allclose(getattr(b, field), 2 * getattr(a, field), rtol=1e-9)
        np.testing.assert_allclose(getattr(fast, field), 2 * getattr(a, field), rtol=1e-9)
    h = ride_response.stationary_response(system, "H", 10.0)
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
    exact = ride_response.stationary_response(system, "C", speed)
    limit = 1.5 * exact.travel[0, 0]
    exact = ride_response.stationary_response(system, "C", speed, travel_limit=limit)
    estimate, error = ride_response.simulated_response(system, roads, travel_limit=limit)
    for field in FIELDS + ("travel_exceedance",):
        e, s, u = (np.ravel(getattr(r, field)) for r in (exact, estimate, error))
        assert np.all(u < (0.08 if field == "travel_exceedance" else 0.02) * e), (field, u / e)
        assert np.all(np.abs(s - e) <= 3 * u), (field, (s - e) / u)


def test_full_car_by_simulation_with_identical_tracks():
    """By simulation (the exact full car: part 3): identical tracks excite no roll, so left and
    right corners move alike (independent ones: not), and the heave they excite in phase is
    larger."""
    p = FullCarParameters.from_table(rear_spring="38000")
    system = full_car(p)
    s = rr.RandomRoadSettings(length=3000.0)
    same, same_error = ride_response.simulated_response(
        system, rr.full_car_random_road(s.replace(coherence="identical"), wheelbase=p.wheelbase))
    apart, _ = ride_response.simulated_response(system, rr.full_car_random_road(s, wheelbase=p.wheelbase))
    np.testing.assert_allclose(same.travel[:, 0], same.travel[:, 1], rtol=1e-9)
    np.testing.assert_allclose(same.tyre_load[:, 2], same.tyre_load[:, 3], rtol=1e-9)
    assert not np.allclose(apart.travel[:, 0], apart.travel[:, 1], rtol=1e-3)
    assert same.a_w[0] > apart.a_w[0]
    assert np.all((same_error.travel > 0) & (same_error.travel < 0.05 * same.travel))


def test_unstable_designs_and_broken_translation_invariance():
    system = quarter_car(ks=[15000.0, 35000.0], cs=400.0, kp=1.0, ki=[150000.0, 1.0], kd=1.0)
    r = ride_response.stationary_response(system, "C", 20.0)
    assert list(r.stable) == [False, True]
    assert np.isinf(r.a_w[0]) and np.isinf(r.tyre_load[0, 0]) and np.isfinite(r.a_w[1])
    grounded = quarter_car()
    grounded.A[:, 1, 0] -= 10.0                    # a spring from the body to the ground
    with pytest.raises(ValueError, match="not invariant to a rigid translation"):
        ride_response.stationary_response(grounded, "C", 20.0)


# ---------------------------------------------------------------------------------------------
# part 3: the full car's exact stationary response (the rear delay by Pade sections)

FULL = FullCarParameters.from_table(rear_spring="38000")
FULL_CB = dict(ksf=33786.0, ksr=28037.0, csf=1553.0, csr=1424.0,       # Tables 5 and 4, GA-CB
               kp=[28001.0, 6793.0, 28162.0, 38241.0], ki=[7261.0, 12257.0, 11848.0, 17675.0],
               kd=[3587.0, 6802.0, 6694.0, 1673.0])
FULL_PD = dict(kp=20000.0, ki=0.0, kd=800.0)          # symmetric; Ki = 0: read-out integrators


def frequency_response(A, B, C, D, f):
    """``C (i 2 pi f - A)^-1 B + D`` at the frequencies f (Hz), (F, p, m)."""
    n = A.shape[-1]
    s = 2j * np.pi * np.asarray(f, dtype=float)[:, None, None]
    return C @ np.linalg.solve(s * np.eye(n) - A, np.broadcast_to(B, (s.shape[0],) + B.shape)) + D


@pytest.mark.parametrize("speed", [5.0, 10.0, 40.0, 70.0])
def test_pade_cascade_against_the_delay(speed):
    """The realisation is prod (12 - 6 i x - x^2) / (12 + 6 i x - x^2), x = w tau / m, to 1e-10
    at 0-15 Hz and up to 1 kHz: gain 1, DC gain 1, stable, unit gramian (the block solve's P_xx
    = W I). That product's distance from e^{-i w tau} over 0-15 Hz is at most the stated phase
    error m (x - 2 atan(6x / (12 - x^2))): 1.31e-3 m at 15 Hz, 5.7e-6 m at 5 Hz, with the
    default m = ceil(2 pi 15 Hz tau)."""
    tau = 3.1 / speed
    m = ride_response.default_delay_sections(tau)
    assert m == math.ceil(2 * math.pi * 15.0 * tau) and m == {5.0: 59, 10.0: 30, 40.0: 8,
                                                              70.0: 5}[speed]
    A, B, C, D = ride_response.delay_filter(tau, m)
    assert A.shape == (2 * m, 2 * m)
    def x(f):
        return 2 * np.pi * f * tau / m

    def pade(f):
        return ((12 - 6j * x(f) - x(f) ** 2) / (12 + 6j * x(f) - x(f) ** 2)) ** m

    f = np.concatenate([np.linspace(0.0, 15.0, 61), np.geomspace(20.0, 1000.0, 15)])
    H = frequency_response(A, B, C, D, f)[:, 0, 0]
    np.testing.assert_allclose(H, pade(f), rtol=0, atol=1e-10)
    np.testing.assert_allclose(np.abs(H), 1.0, rtol=0, atol=1e-10)
    assert H[0] == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.eigvals(A).real.max() < 0
    P = scipy.linalg.solve_continuous_lyapunov(A, -B @ B.T)
    np.testing.assert_allclose(P, np.eye(2 * m), rtol=0, atol=1e-9)
    f = np.linspace(0.0, 15.0, 15001)
    phase = m * (x(f) - 2 * np.arctan2(x(f) / 2, 1 - x(f) ** 2 / 12))   # the stated error
    error = np.abs(pade(f) - np.exp(-2j * np.pi * f * tau))
    assert np.all(error <= phase + 1e-12)
    assert error.max() <= 1.31e-3 * m and error[f <= 5.0].max() <= 5.7e-6 * m


def true_delay_variances(system, names, speed, coherence):
    """Oracle without the Pade cascade: ``G_v int_0^inf sum_j |G_j(i w)|^2 df``, G_j the car's
    response to track j, front wheel plus rear wheel times e^{-i w tau} (finite at 0). Simpson's
    rule in ln f over 1e-6-0.5 Hz (the slow modes of a PID's integrators), in f over 0.5-50 Hz
    (steps of 0.01 Hz: the delay's ripple is 1 / tau), in ln f to 20 kHz, and the ends: ``1e-6
    S(1e-6)``, the 1/f^2 tail ``f S(f)``."""
    tau = system.params.wheelbase / speed
    parts = [np.geomspace(1e-6, 0.5, 801), np.linspace(0.5, 50.0, 4951),
             np.geomspace(50.0, 2e4, 1201)]
    f = np.concatenate(parts)
    C, D = system.output_matrices(names)
    lag = np.exp(-2j * np.pi * f * tau)[:, None]
    out = np.zeros((system.n_designs, len(names)))
    for i in range(system.n_designs):
        H = frequency_response(system.A[i], system.B[i][:, :4], C[i], 0.0, f)   # (F, p, 4)
        if coherence == "independent":
            S = (np.abs(H[..., 0] + H[..., 2] * lag) ** 2
                 + np.abs(H[..., 1] + H[..., 3] * lag) ** 2)
        else:
            S = np.abs(H[..., 0] + H[..., 1] + (H[..., 2] + H[..., 3]) * lag) ** 2
        S = np.split(S, np.cumsum([p.size for p in parts])[:-1])
        total = (scipy.integrate.simpson(S[0] * parts[0][:, None], x=np.log(parts[0]), axis=0)
                 + scipy.integrate.simpson(S[1], x=parts[1], axis=0)
                 + scipy.integrate.simpson(S[2] * parts[2][:, None], x=np.log(parts[2]), axis=0))
        out[i] = rr.velocity_psd("C", speed) * (total + f[0] * S[0][0] + f[-1] * S[2][-1])
    return out


def full_car_designs():
    """Passive (rear spring 3800 and 38000 N/m); a PD with Ki = 0 (read-out integrators) beside
    the GA-CB PID: two groups of kept states in one system."""
    passive = full_car(FullCarParameters.from_table(), ksr=[3800.0, 38000.0])
    both = {k: [FULL_CB[k], v] for k, v in dict(ksf=35000.0, ksr=38000.0, csf=1000.0,
                                                 csr=1100.0).items()}
    mixed = full_car(FULL, **both, kp=[[20000.0] * 4, FULL_CB["kp"]],
                     ki=[[0.0] * 4, FULL_CB["ki"]], kd=[[800.0] * 4, FULL_CB["kd"]])
    return {"passive": passive, "pd_and_pid": mixed}


@pytest.mark.parametrize("speed", [10.0, 40.0])
@pytest.mark.parametrize("coherence", rr.COHERENCES)
def test_full_car_exact_against_the_true_delay(speed, coherence):
    """Every RMS against the quadrature oracle with e^{-i w tau}: the default sections within
    3e-4, 4 times as many within 2e-6 (the error falls as m^-4). Measured, largest error of a
    design at 5-70 m/s: default 4e-6-1.7e-4, 4x 1e-7-1.5e-6 (the quadrature's own at 5 m/s)."""
    for name, system in full_car_designs().items():
        weighted, names = ride_response._body(system)
        oracle = np.sqrt(true_delay_variances(weighted, names, speed, coherence))
        m = ride_response.default_delay_sections(3.1 / speed)
        for sections, tolerance in ((None, 3e-4), (4 * m, 2e-6)):
            variance, stable = ride_response.stationary_variances(weighted, "C", speed, names, coherence,
                                                       delay_sections=sections)
            assert np.all(stable)
            error = np.abs(np.sqrt(variance) / oracle - 1)
            assert error.max() < tolerance, (name, sections, error.max())


@pytest.fixture(scope="module", params=[(10.0, "independent"), (10.0, "identical"),
                                        (20.0, "independent"), (20.0, "identical")],
                ids=lambda p: f"{p[0]:g} m-s {p[1]}")
def long_full_car_roads(request):
    """4 seeds x 300 s of class C, band 0.001-40 cycles/m (independent tracks' warp, front
    minus rear of one track against the other's, is stationary down to the longest
    wavelengths: those above 100 m hold 0.5-5 % of the travel's variance), a sample every
    6 mm; the rear delayed exactly, by the profile itself."""
    speed, coherence = request.param
    return speed, coherence, [
        rr.full_car_random_road(speed=speed, length=300.0 * speed, dt=0.006 / speed,
                                band=(0.001, 40.0), seed=s, coherence=coherence,
                                wheelbase=FULL.wheelbase) for s in range(4)]


@pytest.mark.parametrize("design", [{}, FULL_CB], ids=["passive", "ga_cb_pid"])
def test_full_car_exact_against_long_simulations(long_full_car_roads, design):
    """|simulated - exact| <= 3 standard errors (batch means, 40 batches of ~29 s), every RMS
    measure of every corner, and each standard error below 2 %. Measured: standard errors
    0.3-1.4 %, differences within 1.6 of them. The exact answer has the default Pade sections,
    the simulation the true delay."""
    speed, coherence, roads = long_full_car_roads
    system = full_car(FULL, **design)
    exact = ride_response.stationary_response(system, "C", speed, coherence=coherence)
    estimate, error = ride_response.simulated_response(system, roads)
    for field in FIELDS:
        e, s, u = (np.ravel(getattr(r, field)) for r in (exact, estimate, error))
        assert np.all(u < 0.02 * e), (field, u / e)
        assert np.all(np.abs(s - e) <= 3 * u), (field, (s - e) / u)


def test_block_solve_and_the_rigid_directions():
    """The block solve equals one dense Lyapunov solve of the reduced, projected model (1e-9).
    The reduced A has exactly two null vectors, heave and roll of road and car; a rigid pitch
    is not one (the rear heights follow the filter), and the same holds for a Ki = 0 PID."""
    for system in (full_car(FULL), full_car(FULL, **FULL_PD), full_car(FULL, **FULL_CB)):
        weighted, names = ride_response._body(system)
        C = weighted.output_matrices(names)[0]
        for coherence in rr.COHERENCES:
            keep = ~(np.all(weighted.A[0] == 0, axis=0) & weighted.mechanical)
            A, B, states, fold = ride_response._delayed(weighted, keep, np.array([0]), 3.1 / 20.0, 15,
                                             coherence)
            V = ride_response._rigid(weighted, states, [(1, 0, 0), (0, 0, 1)])
            pitch = ride_response._rigid(weighted, states, [(0, 1, 0)])
            singular = np.linalg.svd(A[0], compute_uv=False)
            assert singular[-2] < 1e-15 * singular[0] and singular[-3] > 1e-8 * singular[0]
            assert np.abs(A[0] @ V).max() < 1e-12 * singular[0]
            assert np.abs(A[0] @ pitch).max() > 1e-3 * singular[0]
            Q = np.linalg.qr(V, mode="complete")[0][:, 2:]
            W = rr.velocity_psd("C", 20.0) / 2
            P = scipy.linalg.solve_continuous_lyapunov(Q.T @ A[0] @ Q,
                                                       -W * Q.T @ B[0] @ B[0].T @ Q)
            Ck = fold(np.concatenate([C[0][:, keep], np.zeros((len(names), len(states) + 2
                                                                - keep.sum()))], axis=1)) @ Q
            dense = np.einsum("pi,ij,pj->p", Ck, P, Ck)
            block = ride_response.stationary_variances(weighted, "C", 20.0, names, coherence,
                                            delay_sections=15)[0][0]
            np.testing.assert_allclose(block, dense, rtol=1e-9)


@pytest.mark.parametrize("design", [{}, FULL_PD], ids=["passive", "pd_ki0"])
def test_full_car_left_right_symmetry_and_roll(design):
    """A car symmetric left to right: left and right corners alike under either coherence
    (1e-9). Identical tracks excite no roll (roll rate and acceleration variance 0) and drive
    the symmetric motions (heave, pitch) with the whole noise, independent ones with half:
    their variances are exactly 2x. An asymmetric PID (GA-CB) rolls on identical tracks."""
    outputs = ["z_acc", "theta_acc", "phi_acc", "phi_dot"]
    system = full_car(FULL, **design)
    same = ride_response.stationary_response(system, "C", 20.0, coherence="identical")
    apart = ride_response.stationary_response(system, "C", 20.0, coherence="independent")
    for r in (same, apart):
        for field in ("travel", "tyre_deflection", "tyre_load", "travel_exceedance"):
            value = getattr(r, field)
            np.testing.assert_allclose(value[:, [0, 2]], value[:, [1, 3]], rtol=1e-9)
    np.testing.assert_allclose(same.a_w ** 2, 2 * apart.a_w ** 2, rtol=1e-9)
    np.testing.assert_allclose(same.acceleration ** 2, 2 * apart.acceleration ** 2, rtol=1e-9)
    v_same = ride_response.stationary_variances(system, "C", 20.0, outputs, "identical")[0]
    v_apart = ride_response.stationary_variances(system, "C", 20.0, outputs, "independent")[0]
    np.testing.assert_allclose(v_same[:, :2], 2 * v_apart[:, :2], rtol=1e-9)
    assert np.all(v_apart[:, 2:] > 0)
    assert np.all(np.abs(v_same[:, 2:]) < 1e-12 * v_apart[:, 2:])     # 0 to rounding
    assert np.all(apart.travel > same.travel / np.sqrt(2))   # plus roll and warp
    asymmetric = full_car(FULL, **FULL_CB)
    r = ride_response.stationary_response(asymmetric, "C", 20.0, coherence="identical")
    assert not np.allclose(r.travel[:, 0], r.travel[:, 1], rtol=1e-2)
    assert ride_response.stationary_variances(asymmetric, "C", 20.0, ["phi_acc"], "identical")[0][0, 0] > 0


@pytest.mark.parametrize("coherence", rr.COHERENCES)
def test_full_car_scaling_with_class(coherence):
    """RMS ~ sqrt(Gd(n0)): class B = 2 x class A, H = 128 x A, every RMS, every corner (1e-9)."""
    for system in (full_car(FULL), full_car(FULL, **FULL_CB)):
        a, b, h = (ride_response.stationary_response(system, c, 15.0, coherence=coherence)
                   for c in "ABH")
        for field in FIELDS:
            np.testing.assert_allclose(getattr(b, field), 2 * getattr(a, field), rtol=1e-9)
            np.testing.assert_allclose(getattr(h, field), 128 * getattr(a, field), rtol=1e-9)
        assert a.corners == ("fl", "fr", "rl", "rr") and a.travel.shape == (1, 4)
        np.testing.assert_allclose(
            a.tyre_load, a.tyre_deflection * FULL.kt / ((np.repeat(
                [FULL.ms * FULL.b / 3.1 / 2, FULL.ms * FULL.a / 3.1 / 2], 2) + FULL.mu)
                * 9.80665), rtol=1e-12)


def test_full_car_wheelbase_and_unstable_designs():
    """``wheelbase`` defaults to a + b (3.1 m); another changes the answer; an unstable design
    holds inf beside the stable one."""
    system = full_car(FULL)
    r = ride_response.stationary_response(system, "C", 20.0)
    same = ride_response.stationary_response(system, "C", 20.0, wheelbase=3.1, delay_sections=15)
    np.testing.assert_allclose(same.a_w, r.a_w, rtol=1e-9)
    short = ride_response.stationary_response(system, "C", 20.0, wheelbase=2.5)
    assert abs(short.a_w[0] / r.a_w[0] - 1) > 1e-3
    mixed = full_car(FULL, kp=1.0, ki=[[150000.0] * 4, [1.0] * 4], kd=1.0)
    r = ride_response.stationary_response(mixed, "C", 20.0)
    assert list(r.stable) == [False, True]
    assert np.isinf(r.a_w[0]) and np.isinf(r.tyre_load[0]).all() and np.isfinite(r.a_w[1])


# ---------------------------------------------------------------------------------------------
# the GA objective

def test_objective_cost_penalties_bounds_and_ga():
    objective = objectives.QuarterCarRandomRoad(road_class="C", speed=20.0)
    lower, upper = objective.bounds()
    np.testing.assert_array_equal(lower, objectives.QuarterCarCB().bounds()[0])
    np.testing.assert_array_equal(upper, objectives.QuarterCarCB().bounds()[1])
    X = np.array([[35000.0, 1000.0, 1.0, 1.0, 1.0], [15000.0, 400.0, 1.0, 150000.0, 1.0],
                  [80000.0, 400.0, 1.0, 1.0, 1.0]])
    e = objective.evaluate(X)
    r = ride_response.stationary_response(objective.system(X), "C", 20.0)
    assert list(e.stable) == [True, False, True] and e.J[1] == objectives.UNSTABLE_COST
    np.testing.assert_allclose(e.f[[0, 2]], r.a_w[[0, 2]], rtol=1e-12)
    modes = mode_margins(objective.system(X))          # every mode damped and decaying too
    g = np.stack([r.tyre_load[:, 0] - 1 / 3, r.travel[:, 0] - 0.127 / 3,
                  0.1 - modes["damping_ratio"], 0.01 - modes["decay_rate"]], axis=1)
    assert e.constraint_names == ["g1", "g2", "g_damping", "g_decay"]
    np.testing.assert_allclose(e.g[[0, 2]], g[[0, 2]], rtol=1e-12)
    assert g[2, 0] > 0                              # stiff and underdamped: tyre load too high
    assert g[0, 3] > 0                              # Ki = 1: the integral mode creeps
    np.testing.assert_allclose(e.J[[0, 2]], r.a_w[[0, 2]] + 1e4 * np.maximum(g[[0, 2]], 0).sum(1))
    np.testing.assert_array_equal(objective(X), e.J)
    run = objective.optimise(GAOptions(population_size=20, max_generations=5, seed=1))
    assert np.all((run.x >= lower) & (run.x <= upper))
    assert run.fun == pytest.approx(objective(run.x)[0], rel=1e-12) and run.fun < 10


def test_full_car_objective_is_the_worst_corner_of_the_exact_response():
    objective = objectives.FullCarRandomRoad(road_class="C", speed=15.0, coherence="identical")
    lower, upper = objective.bounds()
    np.testing.assert_array_equal(lower, objectives.FullCarCB(["ksf", "ksr", "csf", "csr"]).bounds()[0])
    X = np.array([[20000.0, 22000.0, 1500.0, 1500.0], [80000.0, 80000.0, 400.0, 400.0]])
    e = objective.evaluate(X)
    r = ride_response.stationary_response(objective.system(X), "C", 15.0, coherence="identical")
    np.testing.assert_allclose(e.f, r.a_w, rtol=1e-12)
    modes = mode_margins(objective.system(X))
    g = np.stack([r.tyre_load.max(axis=1) - 1 / 3, r.travel.max(axis=1) - 0.127 / 3,
                  0.1 - modes["damping_ratio"], 0.01 - modes["decay_rate"]], axis=1)
    np.testing.assert_allclose(e.g, g, rtol=1e-12)
    assert g[1, 0] > 0 > g[0, 0]                    # stiff and underdamped: tyre load too high
    np.testing.assert_allclose(e.J, r.a_w + 1e4 * np.maximum(g, 0).sum(1), rtol=1e-12)
    # identical tracks: no roll, so the worst corner is a front or a rear corner pair
    np.testing.assert_allclose(r.travel[:, 0], r.travel[:, 1], rtol=1e-9)
    with pytest.raises(ValueError, match=r"'coherence' must be one of \('independent', 'identical'\); got 'same'"):
        objectives.FullCarRandomRoad(coherence="same")
    with pytest.raises(ValueError, match=r"'road_class' must be one of the ISO 8608 classes"):
        objectives.FullCarRandomRoad(road_class="Z")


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
        ride_response.stationary_response(system, "Z", 20.0)
    with pytest.raises(ValueError, match=r"'speed' must be a number in \[0.1, 70\] m/s; got 0"):
        ride_response.stationary_response(system, "C", 0)
    with pytest.raises(ValueError, match=r"'travel_limit' must be a number in \[0.0001, 1\] m"):
        ride_response.stationary_response(system, "C", 20.0, travel_limit=-1.0)
    road = rr.quarter_car_random_road(length=100.0)
    with pytest.raises(ValueError, match=r"'batches' must be an integer >= 2; got 1"):
        ride_response.simulated_response(system, road, batches=1)
    with pytest.raises(ValueError, match=r"'warm_up' \(10 s\) leaves fewer than"):
        ride_response.simulated_response(system, road, warm_up=10.0, batches=10 ** 6)
    for bad in (0, 1e6):     # 1e6 m used to be accepted (issue 22)
        with pytest.raises(ValueError, match=r"parameter 'wheelbase' must be a number in "
                                             r"\(0, 20\] m \(a \+ b within the vehicle "
                                             rf"table's ranges\); got {bad!r}"):
            rr.full_car_random_road(wheelbase=bad)
    with pytest.raises(ValueError, match=r"'road_class' .* got 'X'"):
        objectives.QuarterCarRandomRoad(road_class="X")
    with pytest.raises(ValueError, match=r"'tyre_load_limit' must be a number in \[0.01, 10\];"):
        objectives.QuarterCarRandomRoad(tyre_load_limit=0)
    with pytest.raises(ValueError, match=r"variables must be distinct names"):
        objectives.QuarterCarRandomRoad(variables=("ks", "ct"))


def test_bad_arguments_of_the_full_car_response():
    system = full_car(FULL)
    for bad in ("correlated", None, 2):
        with pytest.raises(ValueError, match=r"parameter 'coherence' must be one of "
                                             r"\('independent', 'identical'\); got " + repr(bad)):
            ride_response.stationary_response(system, "C", 20.0, coherence=bad)
    with pytest.raises(ValueError, match=r"parameter 'coherence' .* got 'same'"):
        ride_response.stationary_response(quarter_car(), "C", 20.0, coherence="same")
    for bad in (0, -3, 1.5, True, "4", 1001, np.float64(4.0)):
        with pytest.raises(ValueError, match=r"parameter 'delay_sections' must be an integer in "
                                             r"\[1, 1000\] \(None: the default rule\); got "):
            ride_response.stationary_response(system, "C", 20.0, delay_sections=bad)
    for bad in (0, -1.0, float("nan"), math.inf, True, "3.1", 1e6):
        with pytest.raises(ValueError, match=r"parameter 'wheelbase' must be a number in \(0, 20\] "
                                             r"m \(a \+ b within .*; got "):
            ride_response.stationary_response(system, "C", 20.0, wheelbase=bad)
    for extra in (dict(wheelbase=3.1), dict(delay_sections=10)):
        with pytest.raises(ValueError, match=r"'wheelbase' and 'delay_sections' are for the full "
                                             r"car"):
            ride_response.stationary_response(quarter_car(), "C", 20.0, **extra)
    with pytest.raises(ValueError, match=r"needs 2922 Pade sections by the default rule, more "
                                         r"than 1000: .* give parameter 'delay_sections'"):
        ride_response.stationary_response(system, "C", 0.1)
    with pytest.raises(ValueError, match=r"output\(s\) \['phi', 'z'\] change with a rigid heave "
                                         r"or roll of road and car"):
        ride_response.stationary_variances(system, "C", 20.0, ["z_acc", "phi", "z"])
    with pytest.raises(ValueError, match=r"must not read the road velocity directly"):
        ride_response.stationary_variances(system, "C", 20.0, ["zu_fl_acc"])
    with pytest.raises(ValueError, match=r"'road_class' .* got 'Z'"):
        ride_response.stationary_response(system, "Z", 20.0)
    with pytest.raises(ValueError, match=r"parameter 'delay' must be a number"):
        ride_response.delay_filter(0.0, 4)
    with pytest.raises(ValueError, match=r"parameter 'delay_sections' must be an integer"):
        ride_response.delay_filter(0.1, 0)


# ---------------------------------------------------------------------------------------------
# the linear model's range (issue 22): results of a car that would hit its bump stops or leave
# the ground are flagged

def test_lift_off_is_the_gaussian_share_of_time_the_dynamic_load_exceeds_the_static():
    from scipy.stats import norm

    response = ride_response.stationary_response(quarter_car(), "E", 40.0)
    sigma = response.tyre_load[0, 0]
    assert response.lift_off[0, 0] == pytest.approx(norm.sf(1.0 / sigma), rel=1e-12)


@pytest.mark.parametrize("road_class, speed, within", [("A", 10.0, True), ("C", 20.0, True),
                                                       ("E", 40.0, False), ("H", 70.0, False)])
def test_results_outside_the_linear_model_are_flagged(road_class, speed, within):
    """Table 2's car: within the model on smooth roads; on class E at 40 m/s its tyre leaves the
    ground a quarter of the time, on class H at 70 m/s its RMS travel is 0.89 m (nearly 7 times the
    travel limit): flagged, with the reason in the shares."""
    r = ride_response.stationary_response(quarter_car(), road_class, speed)
    assert bool(r.within_model[0]) is within
    reasons = max(r.travel_exceedance[0, 0], r.lift_off[0, 0]) > rr.OUTSIDE_MODEL_SHARE
    assert bool(reasons) is not within
    if road_class == "H":
        assert r.travel[0, 0] > 6.9 * rr.TRAVEL_LIMIT and r.travel_exceedance[0, 0] > 0.8


def test_the_report_says_which_results_leave_the_model_in_one_sentence():
    import pandas as pd

    from suspension_helpers import report

    table = pd.DataFrame({"design": ["passive", "passive", "active"], "road class": ["A", "H", "H"],
                          "speed [m/s]": [10.0, 70.0, 70.0], "RMS travel [m]": [0.003, 0.89, 0.5],
                          "within the linear model": [True, False, False]})
    (sentence,) = report.outside_model(table, "Quarter car")
    assert sentence.startswith("Quarter car: 2 of 3 results leave the linear model's range")
    assert "for passive, active; the worst, passive on class H at 70 m/s, has 0.89 m" in sentence
    assert report.outside_model(table.iloc[:1], "Quarter car") == []


def test_a_response_scaled_by_a_class_step_is_the_response_on_that_class():
    """RideResponse.scaled: class E is class A's variance times 4**4 = 256; the scaled response
    equals the one computed on class E (RMS values, exceedance, lift-off, within_model)."""
    from suspension_helpers import models, random_roads

    system = models.quarter_car(kp=[1.0, 2e4], ki=[1.0, 1e3], kd=[1.0, 3e3])
    a = ride_response.stationary_response(system, "A", 30.0)
    e = ride_response.stationary_response(system, "E", 30.0)
    s = a.scaled(random_roads.ISO_CLASSES["E"] / random_roads.ISO_CLASSES["A"])
    for name in ("a_w", "travel", "tyre_load", "travel_exceedance", "lift_off"):
        assert np.allclose(getattr(s, name), getattr(e, name), rtol=1e-9, atol=1e-300), name
    assert s.within_model.tolist() == e.within_model.tolist()
