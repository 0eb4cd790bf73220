"""Road inputs: cosine bump (eq. 2.15), rectangular cleat (eq. 2.14) and the double bump.

Profiles are functions of the distance ``x`` travelled (m). A wheel at constant speed ``v``
that reaches the start of the road at time ``delay`` sees ``z(t) = profile(v * (t - delay))``.
On the full car the right wheels are delayed against the left ones (to excite roll) and the
rear axle sees the front's profile delayed by the wheelbase over the speed, ``(a + b) / v``
(paper section 5.3, docs/decisions.md §3).

Defaults (docs/decisions.md §3; the paper gives only H = 0.10 m). The paper reports, for its
CB-optimised quarter car, peak travel near 0.02 m and peak sprung acceleration below 1 m/s^2;
a 0.1 m bump crossed in 0.5 s gives the Table 2 passive car peak accelerations near 10 m/s^2,
so the paper's bumps were crossed slowly. We take a 5 m long bump at 2.5 m/s (a 2 s crossing),
the second bump 2.5 m after the end of the first, the first starting 1.25 m (0.5 s) into the
road, the right side 0.25 s behind the left, a 10 s horizon and a 2 ms time step. Notebook 01
shows what these give against the paper's magnitudes; every value is a parameter.

The cosine road is sampled with its exact slope, and the simulation takes the road velocity
linear between samples (``RoadInput.smooth``): every signal then agrees with a stiff solver on
the continuous bump to better than 0.1 % of its peak at the default 2 ms step (jerk and wheel
acceleration included; tests/test_simulation.py).
"""
from __future__ import annotations

import math
import numbers
from dataclasses import asdict, dataclass

import numpy as np

from .parameters import ParameterError, check_type, check_wheelbase, float_array, shown

SHAPES = ("cosine", "rectangular")

# name -> (lowest, highest, unit), inclusive: the physical range of each road setting
ROAD_RANGES = {
    "height": (0.001, 0.5, "m"),
    "length": (0.1, 100.0, "m"),
    "speed": (0.1, 70.0, "m/s"),
    "spacing": (0.0, 1000.0, "m"),
    "start": (0.0, 1000.0, "m"),
    "left_right_delay": (0.0, 10.0, "s"),
    "horizon": (0.1, 600.0, "s"),
    "dt": (1e-4, 0.05, "s"),
}
MIN_SAMPLES_PER_BUMP = 10


def _bump_arguments(x, length, height):
    """(x, length, height) of a bump profile, each checked: x numbers, length and height within
    :data:`ROAD_RANGES`; ValueError naming the argument."""
    x = float_array("x", x)
    if not np.all(np.isfinite(x)):
        raise ValueError("parameter 'x' must be finite distances (m)")
    for name, value in (("length", length), ("height", height)):
        low, high, unit = ROAD_RANGES[name]
        number = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
        if not (number and math.isfinite(value) and low <= value <= high):
            raise ValueError(f"parameter '{name}' must be a number in [{low:g}, {high:g}] {unit}; "
                             f"got {value!r}")
    return x, float(length), float(height)


def cosine_bump(x, length: float, height: float):
    """Eq. (2.15), shifted to start at x = 0: ``H/2 (1 - cos(2 pi x / L))`` on 0 < x < L."""
    x, length, height = _bump_arguments(x, length, height)
    inside = (x > 0) & (x < length)
    return np.where(inside, 0.5 * height * (1 - np.cos(2 * np.pi * x / length)), 0.0)


def cosine_bump_slope(x, length: float, height: float):
    """dz/dx of :func:`cosine_bump`."""
    x, length, height = _bump_arguments(x, length, height)
    inside = (x > 0) & (x < length)
    return np.where(inside, 0.5 * height * (2 * np.pi / length)
                    * np.sin(2 * np.pi * x / length), 0.0)


def rectangular_cleat(x, length: float, height: float):
    """Eq. (2.14), shifted to start at x = 0: H on 0 < x < L, else 0 (defined, not used)."""
    x, length, height = _bump_arguments(x, length, height)
    return np.where((x > 0) & (x < length), float(height), 0.0)


@dataclass(frozen=True)
class RoadSettings:
    """Double-bump road and time grid. SI units (m, m/s, s)."""

    height: float = 0.10          # bump height H, paper section 5.1
    length: float = 5.0           # bump length L along the road
    speed: float = 2.5            # vehicle speed
    spacing: float = 2.5          # flat road between the end of bump 1 and the start of bump 2
    start: float = 1.25           # flat road before bump 1
    left_right_delay: float = 0.25  # right wheels behind the left ones (full car)
    horizon: float = 10.0         # simulated time
    dt: float = 0.002             # sample time
    shape: str = "cosine"         # "cosine" (eq. 2.15) or "rectangular" (eq. 2.14)
    n_bumps: int = 2

    def __post_init__(self):
        for name, (low, high, unit) in ROAD_RANGES.items():
            value = getattr(self, name)
            number = isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))
            if not (number and math.isfinite(value) and low <= value <= high):
                raise ParameterError(f"parameter ${name} must be a number in "
                                     f"[{low:g}, {high:g}] {unit}; got {shown(value)}", "road")
            object.__setattr__(self, name, float(value))
        if self.shape not in SHAPES:
            raise ParameterError(f"parameter $shape must be one of {SHAPES}; got {shown(self.shape)}",
                                 "road")
        n_bumps = self.n_bumps
        if (isinstance(n_bumps, bool) or not isinstance(n_bumps, (int, float, np.integer, np.floating))
                or not math.isfinite(n_bumps) or int(n_bumps) != n_bumps or not 1 <= n_bumps <= 10):
            raise ParameterError(f"parameter $n_bumps must be an integer in [1, 10]; "
                                 f"got {shown(self.n_bumps)}", "road")
        n_samples = self.horizon / self.dt
        if n_samples > 2_000_000:
            raise ParameterError(f"parameters $horizon / $dt give {n_samples:.0f} samples; "
                                 "at most 2,000,000 are allowed (raise $dt or shorten $horizon)", "road")
        crossing = self.length / self.speed
        if crossing < MIN_SAMPLES_PER_BUMP * self.dt:
            raise ParameterError(
                f"parameters $length / $speed give a bump crossed in {crossing:.3g} s, "
                f"less than {MIN_SAMPLES_PER_BUMP} samples of $dt = {self.dt:g} s: the "
                f"samples cannot resolve it (lower $speed or $dt, or lengthen the bump)", "road")

    def as_dict(self) -> dict:
        return asdict(self)

    def replace(self, **changes) -> "RoadSettings":
        unknown = sorted(set(changes) - set(self.as_dict()))
        if unknown:
            raise ValueError(f"unknown road parameter(s) {unknown}; "
                             f"allowed: {sorted(self.as_dict())}")
        return RoadSettings(**{**self.as_dict(), **changes})

    @property
    def bump_starts(self) -> np.ndarray:
        """Distance at which each bump starts (m)."""
        return self.start + np.arange(int(self.n_bumps)) * (self.length + self.spacing)

    @property
    def road_length(self) -> float:
        """Distance to the end of the last bump (m)."""
        return float(self.bump_starts[-1] + self.length)

    def profile(self, x):
        """Road height at distance x (m)."""
        bump = cosine_bump if self.shape == "cosine" else rectangular_cleat
        x = np.asarray(x, dtype=float)
        return sum(bump(x - s0, self.length, self.height) for s0 in self.bump_starts)

    def slope(self, x):
        """dz/dx (the cleat has no finite slope: zero away from its edges)."""
        x = np.asarray(x, dtype=float)
        if self.shape != "cosine":
            return np.zeros_like(x)
        return sum(cosine_bump_slope(x - s0, self.length, self.height)
                   for s0 in self.bump_starts)

    def time(self) -> np.ndarray:
        n = int(round(self.horizon / self.dt)) + 1
        return np.arange(n) * self.dt


@dataclass
class RoadInput:
    """Sampled road under each wheel: ``t`` (T,), ``z`` and ``z_dot`` (n_wheels, T).

    ``smooth``: ``z_dot`` is the profile's exact velocity at the samples, and the simulation
    takes the velocity linear between them (a first-order hold; the cosine bump). Otherwise
    the displacement is taken linear between the samples (the velocity of each segment
    held; the rectangular cleat, and any road given only by its samples).
    """

    t: np.ndarray
    z: np.ndarray
    z_dot: np.ndarray
    wheels: tuple[str, ...]
    delays: np.ndarray
    end_of_input: float           # time the last wheel leaves the last bump (s)
    settings: RoadSettings | None = None
    smooth: bool = False

    def __post_init__(self):
        """A road the simulation can take: ``t`` at least two finite samples, evenly spaced
        and increasing (the simulation steps by ``dt``); ``z``, ``z_dot`` one finite row per
        wheel of ``t``'s length; one delay per wheel. ValueError naming the field otherwise."""
        t = float_array("t", self.t)
        if t.ndim != 1 or t.size < 2 or not np.all(np.isfinite(t)):
            raise ValueError(f"road 't' must be at least 2 finite samples (a 1-D array); got "
                             f"shape {t.shape}")
        steps = np.diff(t)
        if not (steps[0] > 0 and np.allclose(steps, steps[0], rtol=1e-6, atol=0.0)):
            raise ValueError(f"road 't' must be evenly spaced and increasing; its steps run "
                             f"from {steps.min():g} to {steps.max():g} s")
        n_wheels = len(self.wheels)
        for name in ("z", "z_dot"):
            a = float_array(name, getattr(self, name))
            if a.shape != (n_wheels, t.size):
                raise ValueError(f"road '{name}' must have shape (wheels, samples) = "
                                 f"({n_wheels}, {t.size}); got {a.shape}")
            if not np.all(np.isfinite(a)):
                raise ValueError(f"road '{name}' must be finite; it has "
                                 f"{int(np.sum(~np.isfinite(a)))} NaN or infinite sample(s)")
        if np.shape(self.delays) != (n_wheels,) or not np.all(np.isfinite(self.delays)):
            raise ValueError(f"road 'delays' must be one finite delay per wheel ({n_wheels}); "
                             f"got {self.delays!r}")
        end = self.end_of_input
        if not (isinstance(end, numbers.Real) and not isinstance(end, (bool, np.bool_))
                and math.isfinite(end) and end >= 0):
            raise ValueError(f"road 'end_of_input' must be a time of at least 0 s; got {end!r}")

    @property
    def dt(self) -> float:
        return float(self.t[1] - self.t[0])

    def with_horizon(self, horizon: float) -> "RoadInput":
        """The same road under the same wheels, sampled over another horizon."""
        if self.settings is None:
            raise ValueError("this road was given by its samples; it has no settings to "
                             "resample over another horizon")
        return _wheel_road(self.settings.replace(horizon=horizon), self.delays, self.wheels)

    def with_step(self, dt: float) -> "RoadInput":
        """The same road under the same wheels, sampled every ``dt`` s."""
        if self.settings is None:
            raise ValueError("this road was given by its samples; it has no settings to "
                             "resample at another step")
        return _wheel_road(self.settings.replace(dt=dt), self.delays, self.wheels)


def _wheel_road(settings: RoadSettings, delays, wheels) -> RoadInput:
    t = settings.time()
    delays = np.asarray(delays, dtype=float)
    x = settings.speed * (t[None, :] - delays[:, None])
    z = settings.profile(x)
    z_dot = settings.speed * settings.slope(x)
    end = float(delays.max() + settings.road_length / settings.speed)
    if end >= settings.horizon:
        raise ParameterError(
            f"parameter $horizon ({settings.horizon:g} s) must be longer than the time "
            f"the last wheel leaves the last bump ({end:.4g} s); lengthen $horizon or "
            f"shorten the road ($start, $length, $spacing, $speed)", "road")
    return RoadInput(t, z, z_dot, tuple(wheels), delays, end, settings,
                     smooth=settings.shape == "cosine")


def _settings(settings, changes) -> RoadSettings:
    """The road's settings (default: the paper's double bump) with *changes*; TypeError
    naming 'settings' if they are no RoadSettings."""
    s = RoadSettings() if settings is None else check_type("settings", settings, RoadSettings,
                                                             "a RoadSettings")
    return s.replace(**changes) if changes else s


def quarter_car_road(settings: RoadSettings | None = None, **changes) -> RoadInput:
    """Double bump under the single wheel of the quarter car."""
    s = _settings(settings, changes)
    return _wheel_road(s, [0.0], ("qc",))


def full_car_road(settings: RoadSettings | None = None, wheelbase: float = 3.1,
                  **changes) -> RoadInput:
    """Double bump under the four wheels (fl, fr, rl, rr) with left/right and rear delays.

    fl: 0; fr: left_right_delay; rl: wheelbase / speed; rr: both. ``wheelbase`` is a + b.
    """
    s = _settings(settings, changes)
    wheelbase = check_wheelbase(wheelbase)
    rear = wheelbase / s.speed
    lr = s.left_right_delay
    return _wheel_road(s, [0.0, lr, rear, rear + lr], ("fl", "fr", "rl", "rr"))
