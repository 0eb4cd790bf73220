"""ISO 2631-1:1997 frequency weightings (Wk, Wd, We) and ride-comfort metrics.

A frequency weighting is the gain a seated person's discomfort gives to an acceleration
component at each frequency: Wk for vertical (z) acceleration, Wd for horizontal (x, y)
acceleration and We for rotational (roll, pitch, yaw) acceleration.  ISO 2631-1 Annex A
defines each as a product of analogue transfer functions (w = 2 pi f, s = j w):

    band-limiting high-pass  H_h = s^2 / (s^2 + w1 s/Q1 + w1^2)          f1 = 0.4 Hz
    band-limiting low-pass   H_l = w2^2 / (s^2 + w2 s/Q1 + w2^2)         f2 = 100 Hz, Q1 = 1/sqrt(2)
    a-v transition           H_t = (s + w3) / (s^2 + w4 s/Q4 + w4^2) * w4^2/w3
    upward step (Wk only)    H_s = (s^2 + w5 s/Q5 + w5^2) / (s^2 + w6 s/Q6 + w6^2)

    Wk: f3 = f4 = 12.5 Hz, Q4 = 0.63, f5 = 2.37 Hz, Q5 = 0.91, f6 = 3.35 Hz, Q6 = 0.91
    Wd: f3 = f4 = 2 Hz,    Q4 = 0.63            We: f3 = f4 = 1 Hz, Q4 = 0.63

H_s has unit gain at high frequency and (f5/f6)^2 ~ 0.5 at low frequency.  Written with an
extra factor w6^2/w5^2 (unit gain at DC) it would double Wk everywhere (964 instead of the
tabulated 482 at 1 Hz), so that form is not used.  tests/test_comfort.py checks |W| against
the standard's tabulated factors (Table 3) at the nominal third-octave frequencies.

Each weighting is also a SISO state-space filter (A, B, C, D): one scaled two-state block per
second-order section, connected in series (order 8 for Wk, 6 for Wd and We).  `filter_signal`
applies it to sampled signals by exact first-order-hold discretisation.  The metrics follow
ISO 2631-1 clause 6 (r.m.s., crest factor, running r.m.s./MTVV, VDV) and Annex C (comfort).
"""
import numpy as np
from scipy.linalg import expm

__all__ = ["weighting_filter", "weighting_magnitude", "filter_signal", "rms", "running_rms",
           "mtvv", "vdv", "crest_factor", "comfort_band"]

F1, F2, Q1 = 0.4, 100.0, 1.0 / np.sqrt(2.0)
# kind: (f3, f4, Q4, (f5, Q5, f6, Q6) or None) -- ISO 2631-1 Annex A, Table A.2
_PARAMETERS = {
    "Wk": (12.5, 12.5, 0.63, (2.37, 0.91, 3.35, 0.91)),
    "Wd": (2.0, 2.0, 0.63, None),
    "We": (1.0, 1.0, 0.63, None),
}


def _check_kind(kind):
    if not isinstance(kind, str) or kind not in _PARAMETERS:
        raise ValueError(f"kind must be one of {sorted(_PARAMETERS)}, got {kind!r}")
    return _PARAMETERS[kind]


def _sections(kind):
    """Second-order sections (w, Q, (b2, b1, b0)): (b2 s^2 + b1 s + b0) / (s^2 + w s/Q + w^2)."""
    f3, f4, q4, step = _check_kind(kind)
    w1, w2, w3, w4 = 2 * np.pi * np.array([F1, F2, f3, f4])
    sections = [(w1, Q1, (1.0, 0.0, 0.0)), (w2, Q1, (0.0, 0.0, w2**2)),
                (w4, q4, (0.0, w4**2 / w3, w4**2))]
    if step is not None:
        f5, q5, f6, q6 = step
        w5, w6 = 2 * np.pi * f5, 2 * np.pi * f6
        sections.append((w6, q6, (1.0, w5 / q5, w5**2)))
    return sections


def weighting_filter(kind):
    """State space (A, B, C, D) of weighting `kind` ("Wk", "Wd" or "We"), ISO 2631-1 Annex A.

    Each section is the block x1' = w x2, x2' = -w x1 - (w/Q) x2 + w u (states scaled by w,
    so no entry is of order w^2); the sections are connected in series.
    """
    A, B, C, D = np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.eye(1)
    for w, q, (b2, b1, b0) in _sections(kind):
        a2 = np.array([[0.0, w], [-w, -w / q]])
        bs = np.array([[0.0], [w]])
        cs = np.array([[(b0 - b2 * w**2) / w**2, (b1 - b2 * w / q) / w]])
        ds = np.array([[b2]])
        n = A.shape[0]   # series connection: section input = output of the cascade so far
        A = np.block([[A, np.zeros((n, 2))], [bs @ C, a2]])
        B = np.vstack([B, bs @ D])
        C = np.hstack([ds @ C, cs])
        D = ds @ D
    return A, B, C, D


def weighting_magnitude(kind, f):
    """|W(j 2 pi f)| of weighting `kind` at frequencies `f` (Hz), from the Annex A formulas."""
    f3, f4, q4, step = _check_kind(kind)
    f = np.asarray(f, dtype=float)
    if not np.all(np.isfinite(f) & (f > 0)):
        raise ValueError("f must be finite and > 0 Hz")
    s = 2j * np.pi * f
    w1, w2, w3, w4 = 2 * np.pi * np.array([F1, F2, f3, f4])
    h = s**2 / (s**2 + w1 * s / Q1 + w1**2)                       # H_h
    h = h * w2**2 / (s**2 + w2 * s / Q1 + w2**2)                  # H_l
    h = h * (s + w3) / (s**2 + w4 * s / q4 + w4**2) * w4**2 / w3  # H_t
    if step is not None:                                          # H_s
        w5, q5, w6, q6 = 2 * np.pi * step[0], step[1], 2 * np.pi * step[2], step[3]
        h = h * (s**2 + w5 * s / q5 + w5**2) / (s**2 + w6 * s / q6 + w6**2)
    return np.abs(h)


def _signal(signal):
    a = np.asarray(signal, dtype=float)
    if a.ndim == 0 or a.shape[-1] == 0:
        raise ValueError("signal must be an array of shape (..., T) with T >= 1 samples")
    if not np.all(np.isfinite(a)):
        raise ValueError("signal must be finite (no NaN or infinite samples)")
    return a


def _positive(name, value):
    if not (np.ndim(value) == 0 and np.isfinite(value) and value > 0):
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return float(value)


def _window(tau, dt, n_samples):
    """Number of samples in a window of tau seconds; requires dt <= tau <= T dt."""
    duration = n_samples * dt
    if not (np.ndim(tau) == 0 and np.isfinite(tau)
            and dt * (1 - 1e-9) <= tau <= duration * (1 + 1e-9)):
        raise ValueError(f"tau must satisfy dt <= tau <= T*dt (here {dt:g} s to "
                         f"{duration:g} s), got {tau!r}")
    return int(min(n_samples, max(1, round(tau / dt))))


def filter_signal(kind, signal, dt):
    """Weighted signal: `signal` (..., T) sampled at `dt` s, filtered by weighting `kind`.

    Exact for an input linear between samples (first-order hold) and zero initial state:
    x[k+1] = Phi x[k] + (G0 - G1) u[k] + G1 u[k+1], y[k] = C x[k] + D u[k], where Phi, G0
    and G1 come from one matrix exponential.  The recursion runs in the filter's modal
    coordinates (distinct poles), one first-order `lfilter` per mode along the last axis.
    A sine of frequency f comes out scaled by |W(f)| sinc^2(f dt) (the hold's gain).
    """
    # imported here: scipy.signal takes half a second to import, a third of the time every
    # notebook kernel takes to import this package, and only this function needs it
    from scipy.signal import lfilter

    a, dt = _signal(signal), _positive("dt", dt)
    A, B, C, D = weighting_filter(kind)
    n = A.shape[0]
    m = np.zeros((n + 2, n + 2))
    m[:n, :n], m[:n, n], m[n, n + 1] = A * dt, B[:, 0] * dt, 1.0
    e = expm(m)
    g0, g1 = e[:n, n], e[:n, n + 1]
    lam, v = np.linalg.eig(A)
    mu = np.exp(lam * dt)                              # eigenvalues of Phi = e[:n, :n]
    ga, gb = np.linalg.solve(v, g0 - g1), np.linalg.solve(v, g1)
    cv = C[0] @ v
    y = D[0, 0] * a
    for j in range(n):                                 # z[0] = 0 via the initial condition
        z = lfilter([gb[j], ga[j]], [1.0, -mu[j]], a, axis=-1, zi=-gb[j] * a[..., :1])[0]
        y = y + (cv[j] * z).real
    return y


def rms(signal):
    """r.m.s. over the last axis, a_w = (1/T integral a^2 dt)^(1/2), ISO 2631-1 clause 6.1."""
    a = _signal(signal)
    return np.sqrt(np.mean(a**2, axis=-1))


def running_rms(signal, dt, tau=1.0):
    """Running r.m.s. with linear integration over the last tau s, ISO 2631-1 clause 6.3.1.

    a_w(t0) = (1/tau integral_{t0-tau}^{t0} a^2 dt)^(1/2) for every t0 with a full window:
    n = round(tau/dt) samples, shape (..., T - n + 1), entry i is the window ending at sample
    i + n - 1.
    """
    a, dt = _signal(signal), _positive("dt", dt)
    n = _window(tau, dt, a.shape[-1])
    c = np.cumsum(a**2, axis=-1)
    c = np.concatenate([np.zeros_like(c[..., :1]), c], axis=-1)
    return np.sqrt(np.clip((c[..., n:] - c[..., :-n]) / n, 0.0, None))


def mtvv(signal, dt, tau=1.0):
    """Maximum transient vibration value, max of `running_rms`, ISO 2631-1 clause 6.3.1."""
    return np.max(running_rms(signal, dt, tau), axis=-1)


def vdv(signal, dt):
    """Fourth-power vibration dose value (integral a^4 dt)^(1/4), ISO 2631-1 clause 6.3.2."""
    a, dt = _signal(signal), _positive("dt", dt)
    return np.sum(a**4, axis=-1) ** 0.25 * dt**0.25


def crest_factor(signal):
    """Crest factor max|a| / r.m.s. over the last axis, ISO 2631-1 clause 6.2.1."""
    a = _signal(signal)
    r = rms(a)
    if np.any(r == 0):
        raise ValueError("signal is all zero (along the last axis): crest factor undefined")
    return np.max(np.abs(a), axis=-1) / r


# ISO 2631-1 Annex C.2.3: (low, high, low included, high included, reaction)
_COMFORT_BANDS = (
    (0.0, 0.315, True, False, "not uncomfortable"),       # "less than 0.315 m/s^2"
    (0.315, 0.63, True, True, "a little uncomfortable"),
    (0.5, 1.0, True, True, "fairly uncomfortable"),
    (0.8, 1.6, True, True, "uncomfortable"),
    (1.25, 2.5, True, True, "very uncomfortable"),
    (2.0, np.inf, False, False, "extremely uncomfortable"),  # "greater than 2 m/s^2"
)


def comfort_band(a_w):
    """Likely reaction to an overall weighted r.m.s. `a_w` (m/s^2), ISO 2631-1 Annex C.2.3.

    The standard's ranges overlap; every label whose range holds `a_w` is returned, joined by
    " / " (e.g. 0.7 -> "fairly uncomfortable", 0.9 -> "fairly uncomfortable / uncomfortable").
    "x to y" ranges include both ends; "less than 0.315" and "greater than 2" are strict.
    """
    if np.ndim(a_w) != 0 or not np.isfinite(a_w) or a_w < 0:
        raise ValueError(f"a_w must be a finite scalar >= 0 m/s^2, got {a_w!r}")
    x = float(a_w)
    labels = [name for lo, hi, lo_in, hi_in, name in _COMFORT_BANDS
              if (x >= lo if lo_in else x > lo) and (x <= hi if hi_in else x < hi)]
    return " / ".join(labels)
