"""Random roads of ISO 8608 classes A-H: their spectra and the profiles under each wheel (issue 12).

Profile (ISO 8608:2016 clause 5): displacement PSD ``Gd(n) = Gd(n0) (n / n0)^-w``, ``n0 = 0.1``
cycles/m, waviness ``w = 2``, ``Gd(n0)`` = 16, 64, ..., 262144 x 1e-6 m^3 for classes A-H (the
classes' geometric means, :data:`ISO_CLASSES`). A track is a sum of sinusoids at the equally
spaced spatial frequencies ``n_k = k / L`` of the band (``L`` the road's length; default band
0.01-10 cycles/m, wavelengths 0.1-100 m), amplitudes ``sqrt(2 Gd(n_k) / L)``, phases uniform
in [0, 2 pi) from ``numpy.random.default_rng(seed)``. It is periodic over ``L``; its height and
exact slope at the samples come from inverse FFTs, so the simulation takes the road velocity
linear between samples (``RoadInput.smooth``). A fade ``sin^2(pi x / (2 lead_in))`` over the
first ``lead_in`` metres starts every wheel at rest at height 0, as the engine requires. The
default band covers the PSD test's octaves (0.05-6.4 cycles/m) and, at 10-30 m/s, the car's
response from 0.1-0.3 Hz to 100-300 Hz (a point contact: no tyre enveloping). Left and right
tracks are ``"independent"`` (drawn one after the other from one generator) or
``"identical"``; the rear wheels see the front's track delayed by ``wheelbase / speed``.

The exact stationary ride response on these roads is :mod:`suspension_helpers.ride_response`;
the random-road GA objectives are in :mod:`suspension_helpers.objectives`.
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

from .parameters import ParameterError, check_type, check_wheelbase, shown
from .roads import ROAD_RANGES, RoadInput

ISO_CLASSES = {c: 16e-6 * 4 ** i for i, c in enumerate("ABCDEFGH")}   # Gd(n0), m^3
REFERENCE_FREQUENCY = 0.1      # n0, cycles/m
WAVINESS = 2.0                 # w
COHERENCES = ("independent", "identical")
TRAVEL_LIMIT = 0.127           # m, the GA-CB objective's travel limit (objectives.LIMITS)
OUTSIDE_MODEL_SHARE = 0.01     # share of time beyond the travel limit or off the ground that
                               # takes a result outside the linear model (RideResponse.within_model)
MAX_SAMPLES = 2_000_000
SAMPLES_PER_WAVELENGTH = 4     # at least, at the band's top frequency
SIGNAL_FLOATS = 8_000_000      # signals simulated at once by simulated_response (64 MB)


def check_real(name, value, low, high, unit, holder="road") -> float:
    """*value* as a float, or a :class:`ParameterError` naming *name* (of the *holder*'s) and
    the range."""
    ok = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
    if not (ok and math.isfinite(value) and low <= value <= high):
        raise ParameterError(f"parameter ${name} must be a number in [{low:g}, {high:g}] {unit}"
                             f"; got {shown(value)}".replace(" ;", ";"), holder)
    return float(value)


def check_class(road_class, name: str = "road_class") -> str:
    """The ISO 8608 class letter, or ValueError naming the parameter (``name``) and the
    allowed letters."""
    if not isinstance(road_class, str) or road_class not in ISO_CLASSES:
        raise ParameterError(f"parameter ${name} must be one of the ISO 8608 classes "
                             f"{tuple(ISO_CLASSES)}; got {shown(road_class)}", "road")
    return road_class


def check_speed(speed, name: str = "speed") -> float:
    """The speed in m/s, or ValueError naming the parameter (``name``) and the range."""
    return check_real(name, speed, *ROAD_RANGES["speed"])


def displacement_psd(n, road_class: str):
    """ISO 8608 ``Gd(n) = Gd(n0) (n / n0)^-w`` (m^3) at spatial frequencies ``n`` (cycles/m)."""
    n = np.asarray(n, dtype=float)
    return ISO_CLASSES[check_class(road_class)] * (n / REFERENCE_FREQUENCY) ** -WAVINESS


def velocity_psd(road_class: str, speed: float) -> float:
    """``G_v = (2 pi n0)^2 Gd(n0) v``: the road velocity's one-sided temporal PSD (m^2/s^2 per
    Hz), ``(2 pi f)^2 Gd(f / v) / v``, white for w = 2."""
    return ((2 * np.pi * REFERENCE_FREQUENCY) ** 2 * ISO_CLASSES[check_class(road_class)]
            * check_speed(speed))


@dataclass(frozen=True)
class RandomRoadSettings:
    """ISO 8608 random road and its time grid. SI units (m, m/s, s), ``band`` in cycles/m."""

    road_class: str = "C"
    speed: float = 20.0
    length: float = 2000.0          # m of road: the profile's period; duration length / speed
    seed: int = 0
    dt: float = 0.001
    coherence: str = "independent"  # left and right tracks: "independent" or "identical"
    band: tuple = (0.01, 10.0)      # spatial frequencies of the sinusoids
    lead_in: float = 10.0           # m over which the profile fades in from 0

    def __post_init__(self):
        check_class(self.road_class)
        put = lambda name, value: object.__setattr__(self, name, value)  # noqa: E731
        put("speed", check_speed(self.speed))
        put("dt", check_real("dt", self.dt, *ROAD_RANGES["dt"]))
        b = self.band
        if not (isinstance(b, (tuple, list)) and len(b) == 2 and all(
                isinstance(f, numbers.Real) and not isinstance(f, bool) for f in b)
                and 1e-3 <= b[0] < b[1] <= 100):
            raise ParameterError("parameter $band must be (lowest, highest) cycles/m with "
                                 f"0.001 <= lowest < highest <= 100; got {shown(b)}", "road")
        put("band", (float(b[0]), float(b[1])))
        put("length", check_real("length", self.length, 1 / self.band[0], 1e6, "m (at least the "
                            f"longest wavelength of the band, 1 / {self.band[0]:g} cycles/m)"))
        if (isinstance(self.seed, (bool, np.bool_)) or not isinstance(self.seed, numbers.Integral)
                or not 0 <= self.seed < 2 ** 32):
            raise ParameterError("parameter $seed must be an integer in [0, 2**32 - 1] (a "
                                 f"bool is not an integer); got {shown(self.seed)}", "road")
        if not isinstance(self.coherence, str) or self.coherence not in COHERENCES:
            raise ParameterError(f"parameter $coherence must be one of {COHERENCES}; "
                                 f"got {shown(self.coherence)}", "road")
        put("lead_in", check_real("lead_in", self.lead_in, 0.1, self.length / 2, "m"))
        dx, most = self.speed * self.dt, 1 / (SAMPLES_PER_WAVELENGTH * self.band[1])
        if dx > most:
            raise ParameterError(f"parameters $speed x $dt = {dx:.4g} m must be at most "
                                 f"1 / ({SAMPLES_PER_WAVELENGTH} x {self.band[1]:g} cycles/m) = "
                                 f"{most:.4g} m, {SAMPLES_PER_WAVELENGTH} samples per shortest "
                                 "wavelength of the band (lower $dt or $speed, or the band's top)", "road")
        if self.n_samples > MAX_SAMPLES:
            raise ParameterError(f"parameters $length / ($speed x $dt) give {self.n_samples}"
                                 f" samples; at most {MAX_SAMPLES:,} are allowed (raise $dt or "
                                 "shorten $length)", "road")

    @property
    def n_samples(self) -> int:
        return int(round(self.length / (self.speed * self.dt)))

    @property
    def period(self) -> float:
        """The profile's period: ``n_samples`` sample spacings (the length, rounded)."""
        return self.n_samples * self.speed * self.dt

    @property
    def horizon(self) -> float:
        """Time of the last sample (s)."""
        return (self.n_samples - 1) * self.dt

    def as_dict(self) -> dict:
        return asdict(self)

    def replace(self, **changes) -> "RandomRoadSettings":
        unknown = sorted(set(changes) - set(self.as_dict()))
        if unknown:
            raise ValueError(f"unknown road parameter(s) {unknown}; "
                             f"allowed: {sorted(self.as_dict())}")
        return RandomRoadSettings(**{**self.as_dict(), **changes})


def _spectra(s: RandomRoadSettings):
    """Wavenumbers ``k`` (``n_k = k / L``), amplitudes, and the left and right phases."""
    k = np.arange(math.ceil(s.band[0] * s.period), math.floor(s.band[1] * s.period) + 1)
    amplitude = np.sqrt(2 * displacement_psd(k / s.period, s.road_class) / s.period)
    rng = np.random.default_rng(s.seed)
    left = rng.uniform(0, 2 * np.pi, k.size)
    return k, amplitude, (left, left if s.coherence == "identical"
                          else rng.uniform(0, 2 * np.pi, k.size))


def _track(s: RandomRoadSettings, k, amplitude, phase, shift: float):
    """Height and slope of a track at ``x_j = j dx - shift``: ``sum_k A_k cos(2 pi k x / L +
    phi_k)`` by an inverse real FFT each, times the lead-in fade (slope by the product rule)."""
    M, L = s.n_samples, s.period
    c = np.zeros(M // 2 + 1, dtype=complex)
    c[k] = amplitude * np.exp(1j * (phase - 2 * np.pi * k * shift / L))
    z = np.fft.irfft(c, n=M) * (M / 2)
    slope = np.fft.irfft(c * (2j * np.pi * np.arange(c.size) / L), n=M) * (M / 2)
    x = np.arange(M) * (s.speed * s.dt) - shift
    inside = np.clip(x / s.lead_in, 0.0, 1.0)
    fade, fade_slope = np.sin(np.pi * inside / 2) ** 2, np.where(
        (x > 0) & (x < s.lead_in), np.pi / (2 * s.lead_in) * np.sin(np.pi * inside), 0.0)
    return fade * z, fade_slope * z + fade * slope


def track_profiles(settings: RandomRoadSettings | None = None, **changes):
    """The left and right tracks along the road: ``x`` (M,), height and slope, each (2, M)."""
    s = (settings or RandomRoadSettings()).replace(**changes)
    k, amplitude, phases = _spectra(s)
    z, slope = zip(*(_track(s, k, amplitude, p, 0.0) for p in phases))
    return np.arange(s.n_samples) * s.speed * s.dt, np.array(z), np.array(slope)


def _random_road(s: RandomRoadSettings, wheels, sides, shifts) -> RoadInput:
    k, amplitude, phases = _spectra(s)
    z, slope = zip(*(_track(s, k, amplitude, phases[i], x) for i, x in zip(sides, shifts)))
    t = np.arange(s.n_samples) * s.dt
    return RoadInput(t, np.array(z), s.speed * np.array(slope), tuple(wheels),
                     np.asarray(shifts, dtype=float) / s.speed, float(t[-1]), s, smooth=True)


def _settings(settings, changes) -> RandomRoadSettings:
    """The road's settings (default: class C at 20 m/s) with *changes*; TypeError naming
    'settings' if they are no RandomRoadSettings."""
    s = RandomRoadSettings() if settings is None else check_type(
        "settings", settings, RandomRoadSettings, "a RandomRoadSettings")
    return s.replace(**changes)


def quarter_car_random_road(settings: RandomRoadSettings | None = None, **changes) -> RoadInput:
    """The left track under the quarter car's wheel ``qc``."""
    return _random_road(_settings(settings, changes), ("qc",), [0], [0.0])


def full_car_random_road(settings: RandomRoadSettings | None = None, wheelbase: float = 3.1,
                         **changes) -> RoadInput:
    """Left and right tracks under fl, fr (delay 0) and rl, rr (delay ``wheelbase / speed``)."""
    s = _settings(settings, changes)
    wheelbase = check_wheelbase(wheelbase)
    return _random_road(s, ("fl", "fr", "rl", "rr"), [0, 1, 0, 1], [0.0, 0.0, wheelbase, wheelbase])
