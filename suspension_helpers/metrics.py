"""Performance metrics of simulated responses, and the paper's frequency formulas (section 4.2).

Response metrics are vectorised over designs: each takes a :class:`SimulationResult` and returns
one value per design (unstable designs get +inf). Frequencies follow the paper's formulas for
the passive elements: ride rate ``RR = Ks Kt / (Ks + Kt)``, ride frequency
``fn = sqrt(RR / Ms) / (2 pi)``, damping ratio ``zeta = Cs / sqrt(4 Ks Ms)`` and damped frequency
``fd = fn sqrt(1 - zeta^2)`` (0 when zeta >= 1). On the full car ``Ms`` is the axle-load share
of the body mass per corner: front ``Ms b / (a + b) / 2``, rear ``Ms a / (a + b) / 2``.

Pitch and roll (our formulas; the paper names these frequencies in g19, g20 but gives none):
with the corner ride rates RRf, RRr, the body's pitch stiffness about the CG is
``k_theta = 2 (RRf a^2 + RRr b^2)`` and its roll stiffness ``k_phi = 2 (w/2)^2 (RRf + RRr)``;
``f_pitch = sqrt(k_theta / Iyy) / (2 pi)``, ``f_roll = sqrt(k_phi / Ixx) / (2 pi)``. Their damping
ratios use ``c_theta = 2 (Csf a^2 + Csr b^2)`` and ``c_phi = 2 (w/2)^2 (Csf + Csr)``:
``zeta = c / (2 sqrt(k I))``. These are single-mode estimates that ignore heave-pitch coupling
(exact only when RRf a = RRr b).
"""
from __future__ import annotations

import numpy as np

from .parameters import FullCarParameters, QuarterCarParameters
from .simulation import simulate

SETTLING_BAND = 0.02


# ---------------------------------------------------------------------------------------------
# frequencies (paper section 4.2)

def ride_rate(ks, kt):
    """Springs in series: RR = Ks Kt / (Ks + Kt) (N/m)."""
    ks, kt = np.asarray(ks, float), np.asarray(kt, float)
    return ks * kt / (ks + kt)


def ride_frequency(ks, kt, ms):
    """fn = sqrt(RR / Ms) / (2 pi) (Hz)."""
    return np.sqrt(ride_rate(ks, kt) / ms) / (2 * np.pi)


def damping_ratio(cs, ks, ms):
    """zeta = Cs / sqrt(4 Ks Ms) (as printed in section 4.2: the suspension spring, not RR)."""
    return np.asarray(cs, float) / np.sqrt(4 * np.asarray(ks, float) * ms)


def damped_frequency(fn, zeta):
    """fd = fn sqrt(1 - zeta^2) (Hz); 0 for zeta >= 1 (no oscillation)."""
    zeta = np.asarray(zeta, float)
    return np.asarray(fn, float) * np.sqrt(np.clip(1 - zeta ** 2, 0, None))


def quarter_car_frequencies(params: QuarterCarParameters, ks=None, cs=None) -> dict:
    """Ride rate, ride and damped frequency and damping ratio of the quarter car."""
    ks = params.ks if ks is None else np.asarray(ks, float)
    cs = params.cs if cs is None else np.asarray(cs, float)
    fn = ride_frequency(ks, params.kt, params.ms)
    zeta = damping_ratio(cs, ks, params.ms)
    return {"ride_rate": ride_rate(ks, params.kt), "ride_frequency": fn,
            "damping_ratio": zeta, "damped_frequency": damped_frequency(fn, zeta)}


def corner_sprung_masses(params: FullCarParameters) -> tuple[float, float]:
    """Axle-load share of the body mass per corner: (front, rear) in kg."""
    L = params.a + params.b
    return params.ms * params.b / L / 2, params.ms * params.a / L / 2


def full_car_frequencies(params: FullCarParameters, ksf=None, ksr=None, csf=None,
                         csr=None) -> dict:
    """Front and rear ride/damped frequencies, damping ratios, and pitch and roll frequencies."""
    ksf = params.ksf if ksf is None else np.asarray(ksf, float)
    ksr = params.ksr if ksr is None else np.asarray(ksr, float)
    csf = params.csf if csf is None else np.asarray(csf, float)
    csr = params.csr if csr is None else np.asarray(csr, float)
    mf, mr = corner_sprung_masses(params)
    out = {}
    for axle, ks, cs, m in (("front", ksf, csf, mf), ("rear", ksr, csr, mr)):
        fn = ride_frequency(ks, params.kt, m)
        zeta = damping_ratio(cs, ks, m)
        out[f"{axle}_ride_rate"] = ride_rate(ks, params.kt)
        out[f"{axle}_ride_frequency"] = fn
        out[f"{axle}_damping_ratio"] = zeta
        out[f"{axle}_damped_frequency"] = damped_frequency(fn, zeta)
    rrf, rrr = out["front_ride_rate"], out["rear_ride_rate"]
    a, b, h = params.a, params.b, params.w / 2
    for mode, k, c, inertia in (
            ("pitch", 2 * (rrf * a ** 2 + rrr * b ** 2), 2 * (csf * a ** 2 + csr * b ** 2),
             params.iyy),
            ("roll", 2 * h ** 2 * (rrf + rrr), 2 * h ** 2 * (csf + csr), params.ixx)):
        fn = np.sqrt(k / inertia) / (2 * np.pi)
        zeta = c / (2 * np.sqrt(k * inertia))
        out[f"{mode}_frequency"] = fn
        out[f"{mode}_damping_ratio"] = zeta
        out[f"{mode}_damped_frequency"] = damped_frequency(fn, zeta)
    return out


# ---------------------------------------------------------------------------------------------
# response metrics (vectorised over designs)

def _masked(result, values):
    """+inf for unstable designs."""
    return np.where(result.stable, values, np.inf)


def peak(result, name):
    """max |y(t)| over the horizon, per design."""
    return _masked(result, np.abs(result[name]).max(axis=1))


def rms(result, name):
    """sqrt(mean y(t)^2) over the horizon's samples, per design (depends on the horizon)."""
    return _masked(result, np.sqrt(np.mean(result[name] ** 2, axis=1)))


def settling_time(result, name, band: float = SETTLING_BAND):
    """Time after the end of the last road input until |y| stays within the band, per design.

    Band: ``band`` (default 2 %) of the peak |y| over the horizon, around the final value 0
    (the road returns to its starting level, so every displacement settles to 0). Counted from
    ``result.road.end_of_input`` (the last wheel leaving the last bump); 0 if the signal is
    already inside the band then; +inf if it is still outside at the end of the horizon.
    """
    y = np.abs(result[name])
    limit = band * y.max(axis=1, keepdims=True)
    outside = y > limit
    T = y.shape[1]
    last = T - 1 - np.argmax(outside[:, ::-1], axis=1)
    t = result.t
    settle = np.where(outside.any(axis=1), t[np.minimum(last + 1, T - 1)], t[0])
    settle = np.where(outside[:, -1], np.inf, settle)
    return _masked(result, np.maximum(settle - result.road.end_of_input, 0.0))


def response_metrics(result) -> "pandas.DataFrame":
    """Table of the standard metrics, one row per design (quarter or full car)."""
    import pandas as pd

    corners = result.system.corners
    if result.system.model == "quarter":
        cols = {
            "rms_sprung_acc": rms(result, "zs_acc"),
            "peak_sprung_acc": peak(result, "zs_acc"),
            "peak_jerk": peak(result, "zs_jerk"),
            "peak_sprung_disp": peak(result, "zs"),
            "peak_travel": peak(result, "travel_qc"),
            "peak_tyre_deflection": peak(result, "tyre_deflection_qc"),
            "peak_unsprung_disp": peak(result, "zu"),
            "peak_force": peak(result, "force_qc"),
            "settling_time": settling_time(result, "zs"),
        }
    else:
        cols = {
            "rms_sprung_acc": rms(result, "z_acc"),
            "peak_sprung_acc": peak(result, "z_acc"),
            "peak_jerk": peak(result, "z_jerk"),
            "peak_sprung_disp": peak(result, "z"),
            "peak_pitch": peak(result, "theta"),
            "peak_roll": peak(result, "phi"),
            "rms_pitch_acc": rms(result, "theta_acc"),
            "rms_roll_acc": rms(result, "phi_acc"),
        }
        for c in corners:
            cols[f"peak_travel_{c}"] = peak(result, f"travel_{c}")
        for c in corners:
            cols[f"peak_tyre_deflection_{c}"] = peak(result, f"tyre_deflection_{c}")
        for c in corners:
            cols[f"peak_unsprung_disp_{c}"] = peak(result, f"zu_{c}")
        for c in corners:
            cols[f"peak_force_{c}"] = peak(result, f"force_{c}")
        cols["settling_time"] = settling_time(result, "z")
        cols["settling_time_pitch"] = settling_time(result, "theta")
        cols["settling_time_roll"] = settling_time(result, "phi")
    frame = pd.DataFrame(cols)
    frame.insert(0, "stable", result.stable)
    return frame


def compare_designs(objective, designs: dict) -> "pandas.DataFrame":
    """:func:`response_metrics` of named designs on the objective's road, one row each.

    ``designs`` maps a label to a design as a dict of the objective's variables; variables a
    design does not name take the vehicle's value (springs, dampers) or 0 (gains), so ``{}``
    is the passive car of Table 2.
    """
    X = np.array([objective.design_vector(d) for d in designs.values()])
    table = response_metrics(simulate(objective.system(X), objective.road))
    table.index = list(designs)
    return table
