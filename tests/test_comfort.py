"""Tests for suspension_helpers.comfort (ISO 2631-1 weightings and comfort metrics).

Oracles: the standard's tabulated weighting factors, hand-derived closed forms of the
formulas, scipy.signal.lsim, and closed-form metrics of sines and rectangular pulses.
"""
import numpy as np
import pytest
from scipy.signal import lsim

from suspension_helpers import comfort as cf

KINDS = ["Wk", "Wd", "We"]

# ISO 2631-1:1997 Table 3, factor x 1000 at the nominal third-octave frequency (Hz).
WK_TABLE = {0.1: 31.2, 0.2: 121, 0.315: 263, 0.5: 418, 0.8: 477, 1.0: 482, 1.6: 494, 2.0: 531,
            3.15: 804, 4.0: 967, 5.0: 1039, 6.3: 1054, 8.0: 1036, 10.0: 988, 12.5: 902,
            20.0: 636, 31.5: 405, 50.0: 246, 80.0: 132, 100.0: 88.7}
WD_TABLE = {0.1: 62.4, 0.5: 853, 1.0: 1011, 2.0: 890, 4.0: 512, 8.0: 253, 16.0: 125,
            31.5: 63.2, 63.0: 29.5, 100.0: 14.1}


def half_unit(value):
    """Half a unit in the last printed digit: integers from 100 up, else 3 significant figures."""
    return 0.5 if value >= 100 else 0.5 * 10.0 ** (np.floor(np.log10(value)) - 2)


@pytest.mark.parametrize("kind, table", [("Wk", WK_TABLE), ("Wd", WD_TABLE)])
def test_magnitude_matches_tabulated_factors(kind, table):
    # The table is the formulas rounded to its printed digits, so |1000 W - entry| must not
    # exceed half a unit in the last digit (<= 0.38 % relative; 0.5 at 1 Hz for Wk = 0.10 %).
    f = np.array(list(table))
    got = 1000 * cf.weighting_magnitude(kind, f)
    for fi, gi in zip(f, got):
        assert abs(gi - table[fi]) <= half_unit(table[fi]), (kind, fi, gi, table[fi])


def test_magnitude_closed_forms_at_corner_frequencies():
    # At f = f3 = f4 the transition's gain is Q4 sqrt(2); the band limits are hand-evaluated.
    def band(f):
        hp = f**2 / np.hypot(f**2 - 0.4**2, np.sqrt(2) * 0.4 * f)
        lp = 100**2 / np.hypot(100**2 - f**2, np.sqrt(2) * 100 * f)
        return hp * lp
    assert cf.weighting_magnitude("We", 1.0) == pytest.approx(band(1.0) * 0.63 * np.sqrt(2), rel=1e-12)
    assert cf.weighting_magnitude("Wd", 2.0) == pytest.approx(band(2.0) * 0.63 * np.sqrt(2), rel=1e-12)
    # Wk's upward step tends to (f5/f6)^2 at low and 1 at high frequency.
    lf = cf.weighting_magnitude("Wk", 1e-3) / cf.weighting_magnitude("Wd", 1e-3)
    hf = cf.weighting_magnitude("Wd", 1e4) / cf.weighting_magnitude("Wk", 1e4)
    assert lf == pytest.approx((2.37 / 3.35) ** 2, rel=1e-5)
    assert hf == pytest.approx(2.0 / 12.5, rel=1e-4)   # H_t ~ w4^2 / (w3 s) = w4 / s


@pytest.mark.parametrize("kind, order", [("Wk", 8), ("Wd", 6), ("We", 6)])
def test_state_space_response_equals_magnitude(kind, order):
    A, B, C, D = cf.weighting_filter(kind)
    assert A.shape == (order, order) and B.shape == (order, 1) and C.shape == (1, order)
    assert D.shape == (1, 1)
    assert np.all(np.linalg.eigvals(A).real < 0)
    f = np.logspace(-3, 4, 141)
    h = np.array([(C @ np.linalg.solve(2j * np.pi * fi * np.eye(order) - A, B) + D)[0, 0]
                  for fi in f])
    np.testing.assert_allclose(np.abs(h), cf.weighting_magnitude(kind, f), rtol=1e-9)


def _amplitude(y, t, f, start):
    sel = t >= start
    basis = np.stack([np.sin(2 * np.pi * f * t[sel]), np.cos(2 * np.pi * f * t[sel])], axis=1)
    return np.hypot(*np.linalg.lstsq(basis, y[sel], rcond=None)[0])


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("f", [0.5, 2.0, 5.0, 12.5, 40.0])
def test_filter_signal_sine_gain(kind, f):
    # Transients (slowest decay rate 2 pi 0.4 / sqrt 2 = 1.78 /s) are < 1e-7 after 10 s.
    # dt = 1 ms: the first-order hold of a sampled sine has gain sinc^2(f dt) (0.5 % at 40 Hz);
    # besides that only aliases of the hold's images at 1/dt -+ f remain (< 4e-7), so 1e-6.
    dt = 1e-3
    t = np.arange(20000) * dt
    y = cf.filter_signal(kind, np.sin(2 * np.pi * f * t), dt)
    expected = cf.weighting_magnitude(kind, f) * np.sinc(f * dt) ** 2
    assert _amplitude(y, t, f, 10.0) == pytest.approx(expected, rel=1e-6)
    # dt = 0.1 ms: (pi f dt)^2 / 3 <= 5.3e-5 up to 40 Hz, so the plain |W| holds to 1e-4.
    dt = 1e-4
    t = np.arange(200000) * dt
    y = cf.filter_signal(kind, np.sin(2 * np.pi * f * t), dt)
    assert _amplitude(y, t, f, 10.0) == pytest.approx(cf.weighting_magnitude(kind, f), rel=1e-4)


@pytest.mark.parametrize("kind", KINDS)
def test_filter_signal_equals_lsim_and_is_vectorised(kind):
    # lsim with interp=True is the exact response to the linearly interpolated input, x0 = 0.
    rng = np.random.default_rng(1)
    dt, n = 2e-3, 5000
    u = rng.standard_normal((2, 3, n)) + 1.0   # nonzero first sample exercises x(0) = 0
    t = np.arange(n) * dt
    y = cf.filter_signal(kind, u, dt)
    assert y.shape == u.shape and y.dtype == float
    for i in range(2):
        for j in range(3):
            ref = lsim(cf.weighting_filter(kind), u[i, j], t, interp=True)[1]
            np.testing.assert_allclose(y[i, j], ref, rtol=0, atol=1e-10 * np.max(np.abs(ref)))
    assert np.all(cf.filter_signal(kind, np.zeros(100), dt) == 0)


def _sine(f, amplitude, duration, dt):
    t = np.arange(int(round(duration / dt))) * dt
    return amplitude * np.sin(2 * np.pi * f * t)


def test_metrics_of_a_sine():
    amplitude, dt, duration = 1.7, 1e-3, 8.0
    a = _sine(5.0, amplitude, duration, dt)   # 200 samples per period, integer periods
    assert cf.rms(a) == pytest.approx(amplitude / np.sqrt(2), rel=1e-12)
    assert cf.vdv(a, dt) == pytest.approx(amplitude * (3 * duration / 8) ** 0.25, rel=1e-12)
    assert cf.crest_factor(a) == pytest.approx(np.sqrt(2), rel=1e-12)
    run = cf.running_rms(a, dt, tau=1.0)   # whole periods in every window: constant
    assert run.shape == (a.size - 1000 + 1,)
    np.testing.assert_allclose(run, amplitude / np.sqrt(2), rtol=1e-10)
    assert cf.mtvv(a, dt) == pytest.approx(amplitude / np.sqrt(2), rel=1e-10)


def test_mtvv_of_a_sine_with_partial_period_window():
    # (1/tau) int sin^2 over [t0 - tau, t0] peaks at 1/2 + |sin(w tau)| / (2 w tau); the
    # sampled maximum is within (2 pi f dt)^2 / 2 * 0.033 = 4e-6 of it, so rel 1e-5.
    amplitude, f, dt, tau = 0.8, 2.3, 1e-3, 1.0
    a = _sine(f, amplitude, 10.0, dt)
    w = 2 * np.pi * f
    expected = amplitude * np.sqrt(0.5 + abs(np.sin(w * tau)) / (2 * w * tau))
    assert cf.mtvv(a, dt, tau) == pytest.approx(expected, rel=1e-5)
    assert cf.mtvv(a, dt, tau) > cf.rms(a) * 1.02


def test_metrics_of_a_rectangular_pulse():
    # Height h for m of T samples; the window (n samples) holds the whole pulse.
    h, dt, T, m, n = 3.0, 0.01, 1000, 20, 100
    a = np.zeros(T)
    a[400:400 + m] = h
    assert cf.rms(a) == pytest.approx(h * np.sqrt(m / T), rel=1e-12)
    assert cf.vdv(a, dt) == pytest.approx(h * (m * dt) ** 0.25, rel=1e-12)
    assert cf.mtvv(a, dt, tau=n * dt) == pytest.approx(h * np.sqrt(m / n), rel=1e-12)
    assert cf.crest_factor(a) == pytest.approx(np.sqrt(T / m), rel=1e-12)
    run = cf.running_rms(a, dt, tau=n * dt)
    assert run[0] == 0 and run[-1] == 0 and np.argmax(run) == 400 + m - n


def test_metrics_are_vectorised_over_leading_axes():
    rng = np.random.default_rng(2)
    a, dt = rng.standard_normal((2, 3, 500)), 0.01
    for func, args in [(cf.rms, ()), (cf.crest_factor, ()), (cf.vdv, (dt,)),
                       (cf.mtvv, (dt, 1.0)), (cf.running_rms, (dt, 1.0))]:
        batch = func(a, *args)
        for i in range(2):
            for j in range(3):
                np.testing.assert_allclose(batch[i, j], func(a[i, j], *args), rtol=1e-12)


@pytest.mark.parametrize("a_w, label", [
    (0.0, "not uncomfortable"),
    (0.3149, "not uncomfortable"),
    (0.315, "a little uncomfortable"),
    (0.5, "a little uncomfortable / fairly uncomfortable"),
    (0.63, "a little uncomfortable / fairly uncomfortable"),
    (0.7, "fairly uncomfortable"),
    (0.8, "fairly uncomfortable / uncomfortable"),
    (1.0, "fairly uncomfortable / uncomfortable"),
    (1.1, "uncomfortable"),
    (1.25, "uncomfortable / very uncomfortable"),
    (1.6, "uncomfortable / very uncomfortable"),
    (2.0, "very uncomfortable"),
    (2.2, "very uncomfortable / extremely uncomfortable"),
    (2.5, "very uncomfortable / extremely uncomfortable"),
    (np.float64(4.0), "extremely uncomfortable"),
])
def test_comfort_band(a_w, label):
    assert cf.comfort_band(a_w) == label


GOOD = np.sin(np.linspace(0, 20, 200))


@pytest.mark.parametrize("call, match", [
    (lambda: cf.weighting_filter("Wz"), "kind"),
    (lambda: cf.weighting_filter(None), "kind"),
    (lambda: cf.weighting_magnitude("wk", 1.0), "kind"),
    (lambda: cf.filter_signal("Wf", GOOD, 0.01), "kind"),
    (lambda: cf.weighting_magnitude("Wk", [1.0, 0.0]), "f must"),
    (lambda: cf.weighting_magnitude("Wk", -1.0), "f must"),
    (lambda: cf.weighting_magnitude("Wk", np.nan), "f must"),
    (lambda: cf.weighting_magnitude("Wk", np.inf), "f must"),
    (lambda: cf.filter_signal("Wk", np.r_[GOOD, np.nan], 0.01), "signal"),
    (lambda: cf.filter_signal("Wk", GOOD, 0.0), "dt"),
    (lambda: cf.rms(np.r_[GOOD, np.inf]), "signal"),
    (lambda: cf.rms(np.zeros((3, 0))), "signal"),
    (lambda: cf.rms(1.0), "signal"),
    (lambda: cf.vdv(np.r_[GOOD, -np.inf], 0.01), "signal"),
    (lambda: cf.vdv(GOOD, -0.01), "dt"),
    (lambda: cf.vdv(GOOD, np.nan), "dt"),
    (lambda: cf.crest_factor(np.r_[GOOD, np.nan]), "signal"),
    (lambda: cf.crest_factor(np.zeros((2, 10))), "signal"),
    (lambda: cf.running_rms(np.r_[GOOD, np.nan], 0.01), "signal"),
    (lambda: cf.running_rms(GOOD, 0.0), "dt"),
    (lambda: cf.running_rms(GOOD, 0.01, tau=0.0), "tau"),
    (lambda: cf.running_rms(GOOD, 0.01, tau=-1.0), "tau"),
    (lambda: cf.running_rms(GOOD, 0.01, tau=np.nan), "tau"),
    (lambda: cf.running_rms(GOOD, 0.01, tau=2.01), "tau"),   # signal lasts 2.0 s
    (lambda: cf.running_rms(GOOD, 0.01, tau=0.005), "tau"),  # shorter than dt
    (lambda: cf.mtvv(GOOD, 0.01, tau=3.0), "tau"),
    (lambda: cf.mtvv(GOOD, np.inf), "dt"),
    (lambda: cf.comfort_band(np.nan), "a_w"),
    (lambda: cf.comfort_band(-0.1), "a_w"),
    (lambda: cf.comfort_band(np.inf), "a_w"),
    (lambda: cf.comfort_band([0.5, 0.6]), "a_w"),
])
def test_bad_inputs_raise_value_error_naming_the_parameter(call, match):
    with pytest.raises(ValueError, match=match):
        call()


def test_tau_equal_to_signal_length_is_allowed():
    assert cf.running_rms(GOOD, 0.01, tau=2.0).shape == (1,)
    assert cf.mtvv(GOOD, 0.01, tau=2.0) == pytest.approx(cf.rms(GOOD), rel=1e-12)
