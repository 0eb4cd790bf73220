"""Tests for suspension_helpers.parameters (Table 2) and suspension_helpers.roads (section 4.4)."""
from __future__ import annotations

import dataclasses
import math
import re

import numpy as np
import pytest

from suspension_helpers import (
    FullCarParameters,
    QuarterCarParameters,
    RoadSettings,
    cosine_bump,
    full_car_road,
    quarter_car_road,
    rectangular_cleat,
)

CORNERS = ("fl", "fr", "rl", "rr")


# ---------------------------------------------------------------------------------------------
# parameters: Table 2 (docs/decisions.md §2)

def test_quarter_car_table_values():
    p = QuarterCarParameters.from_table()
    assert p.as_dict() == dict(ms=375.0, mu=59.0, ks=35000.0, cs=1000.0, kt=190000.0, ct=2.0)
    assert all(type(v) is float for v in p.as_dict().values())


def test_full_car_table_values_and_rear_spring_choice():
    p = FullCarParameters.from_table()
    assert p.as_dict() == dict(ms=1500.0, mu=59.0, ksf=35000.0, ksr=3800.0, csf=1000.0,
                               csr=1100.0, kt=190000.0, ct=2.0, ixx=460.0, iyy=2100.0, a=1.4,
                               b=1.7, w=3.0)
    assert p.wheelbase == pytest.approx(3.1)
    assert FullCarParameters.from_table(rear_spring="3800").ksr == 3800.0
    assert FullCarParameters.from_table(rear_spring="38000").ksr == 38000.0
    # an explicit override wins over the choice
    assert FullCarParameters.from_table(rear_spring="38000", ksr=20000).ksr == 20000.0
    assert FullCarParameters.from_table(rear_spring="38000").ksf == 35000.0


def test_overrides_and_replace():
    p = QuarterCarParameters.from_table(ks=40000, cs=0)
    assert (p.ks, p.cs, p.ms) == (40000.0, 0.0, 375.0)
    q = p.replace(ms=400.0)
    assert q.ms == 400.0 and p.ms == 375.0                    # a copy
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.ms = 1.0                                            # type: ignore[misc]


def test_parameter_table_has_sources():
    table = FullCarParameters.table()
    assert set(FullCarParameters.names()) <= set(table.index)
    assert "dropped zero" in table.loc["ksr", "note"]
    assert (table["source"].str.contains("Table 2")).all()


@pytest.mark.parametrize("cls, name, value, allowed", [
    (QuarterCarParameters, "ms", 0.0, r"\[10, 50000\] kg"),
    (QuarterCarParameters, "ms", -375.0, r"\[10, 50000\] kg"),
    (QuarterCarParameters, "ms", 1e6, r"\[10, 50000\] kg"),
    (QuarterCarParameters, "ms", True, r"\[10, 50000\] kg"),        # a bool is not a mass
    (QuarterCarParameters, "mu", -1.0, r"\[1, 5000\] kg"),
    (QuarterCarParameters, "ks", 0.0, r"\[100, 1e7\] N/m"),
    (QuarterCarParameters, "kt", -190000.0, r"\[1000, 1e8\] N/m"),
    (QuarterCarParameters, "cs", -1.0, r"\[0, 1e6\] N s/m"),
    (QuarterCarParameters, "ct", -0.1, r"\[0, 1e6\] N s/m"),
    (QuarterCarParameters, "ks", math.nan, r"\[100, 1e7\] N/m"),
    (QuarterCarParameters, "cs", math.nan, r"\[0, 1e6\] N s/m"),
    (QuarterCarParameters, "kt", math.inf, r"\[1000, 1e8\] N/m"),
    (QuarterCarParameters, "cs", math.inf, r"\[0, 1e6\] N s/m"),
    (QuarterCarParameters, "ms", "heavy", r"\[10, 50000\] kg"),
    (QuarterCarParameters, "ms", None, r"\[10, 50000\] kg"),
    (FullCarParameters, "ixx", 0.0, r"\[0.1, 1e6\] kg m\^2"),
    (FullCarParameters, "iyy", -2100.0, r"\[0.1, 1e6\] kg m\^2"),
    (FullCarParameters, "a", 0.0, r"\[0.1, 10\] m"),
    (FullCarParameters, "b", -1.7, r"\[0.1, 10\] m"),
    (FullCarParameters, "w", math.nan, r"\[0.3, 5\] m"),
    (FullCarParameters, "ksr", 0.0, r"\[100, 1e7\] N/m"),
    (FullCarParameters, "csr", -1100.0, r"\[0, 1e6\] N s/m"),
    (FullCarParameters, "csf", math.inf, r"\[0, 1e6\] N s/m"),
])
def test_bad_parameter_values_name_the_parameter_and_range(cls, name, value, allowed):
    pattern = rf"parameter '{name}' .*must be a number in {allowed}; got {re.escape(repr(value))}"
    with pytest.raises(ValueError, match=pattern):
        cls.from_table(**{name: value})
    with pytest.raises(ValueError, match=pattern):
        cls.from_table().replace(**{name: value})
    with pytest.raises(ValueError, match=pattern):
        cls(**{**cls.from_table().as_dict(), name: value})


def test_bad_parameter_message_includes_description():
    with pytest.raises(ValueError, match=r"'ixx' \(roll moment of inertia\) must be a number"):
        FullCarParameters.from_table(ixx=-1)


@pytest.mark.parametrize("call", [
    lambda: QuarterCarParameters.from_table(foo=1),
    lambda: QuarterCarParameters.from_table().replace(foo=1),
    lambda: QuarterCarParameters.from_table(ksf=1),          # a full-car name
    lambda: FullCarParameters.from_table(ks=35000),          # a quarter-car name
    lambda: FullCarParameters.from_table().replace(foo=1, bar=2),
])
def test_unknown_parameter_names_are_rejected(call):
    with pytest.raises(ValueError, match=r"unknown (quarter|full)-car parameter\(s\) \[.*"
                                         r"allowed names: \["):
        call()


@pytest.mark.parametrize("choice", ["380", 3801, "38000.0", None, True])
def test_rear_spring_choice_is_checked(choice):
    with pytest.raises(ValueError, match=r"parameter 'rear_spring' must be one of "
                                         r"\['3800', '38000'\] \(N/m\); got"):
        FullCarParameters.from_table(rear_spring=choice)


@pytest.mark.parametrize("choice, ksr", [("3800", 3800.0), (3800, 3800.0), (38000, 38000.0),
                                         (38000.0, 38000.0)])
def test_rear_spring_choice_as_text_or_number(choice, ksr):
    assert FullCarParameters.from_table(rear_spring=choice).ksr == ksr


# ---------------------------------------------------------------------------------------------
# road profiles, eq. (2.14), (2.15)

def eq_2_15(x, L, H):
    """Eq. (2.15) as printed: H/2 (1 + cos(2 pi x / L)) on -L/2 < x < L/2, else 0."""
    x = np.asarray(x, float)
    return np.where(np.abs(x) < L / 2, 0.5 * H * (1 + np.cos(2 * np.pi * x / L)), 0.0)


@pytest.mark.parametrize("L, H", [(5.0, 0.1), (2.0, 0.03), (0.7, 0.25)])
def test_cosine_bump_is_eq_2_15_shifted_by_half_a_length(L, H):
    x = np.linspace(-L, 2 * L, 30001)
    np.testing.assert_allclose(cosine_bump(x, L, H), eq_2_15(x - L / 2, L, H), rtol=0,
                               atol=1e-15 * H)
    assert cosine_bump(L / 2, L, H) == pytest.approx(H, rel=1e-15)
    assert cosine_bump(x, L, H).max() == pytest.approx(H, rel=1e-12)
    outside = (x <= 0) | (x >= L)
    assert np.all(cosine_bump(x[outside], L, H) == 0)
    assert np.all(cosine_bump(x[~outside], L, H) > 0)
    # continuous: no jump larger than the steepest slope (pi H / L) times the grid step
    dx = x[1] - x[0]
    assert np.abs(np.diff(cosine_bump(x, L, H))).max() <= 1.0001 * np.pi * H / L * dx
    assert cosine_bump(1e-9, L, H) < 1e-15 and cosine_bump(L - 1e-9, L, H) < 1e-15


def test_rectangular_cleat_is_eq_2_14():
    x = np.linspace(-1.0, 3.0, 4001)
    z = rectangular_cleat(x, 2.0, 0.05)
    np.testing.assert_array_equal(z, np.where((x > 0) & (x < 2.0), 0.05, 0.0))


def test_double_bump_profile():
    s = RoadSettings()                                        # L 5, spacing 2.5, start 1.25
    x = np.linspace(0, 20, 200001)
    z = s.profile(x)
    starts = [1.25, 1.25 + 5 + 2.5]
    np.testing.assert_allclose(s.bump_starts, starts)
    want = cosine_bump(x - starts[0], 5.0, 0.1) + cosine_bump(x - starts[1], 5.0, 0.1)
    np.testing.assert_allclose(z, want, rtol=0, atol=1e-16)
    nonzero = x[z > 0]
    assert nonzero.min() == pytest.approx(1.25, abs=2e-4)
    assert nonzero.max() == pytest.approx(starts[1] + 5, abs=2e-4)
    gap = (x >= 6.25) & (x <= 8.75)                           # the stated 2.5 m spacing
    assert np.all(z[gap] == 0)
    assert s.profile(1.25 + 2.5) == pytest.approx(0.1) and s.profile(8.75 + 2.5) == \
        pytest.approx(0.1)
    assert s.road_length == pytest.approx(13.75)
    three = RoadSettings(n_bumps=3, spacing=1.0)
    np.testing.assert_allclose(three.bump_starts, [1.25, 7.25, 13.25])
    # slope is dz/dx (central differences, away from the bump ends where dz/dx has a kink)
    edges = np.array(starts + [starts[0] + 5, starts[1] + 5])
    away = np.abs(x[:, None] - edges[None, :]).min(axis=1) > 1e-3
    away[[0, -1]] = False
    np.testing.assert_allclose(s.slope(x[away]), np.gradient(z, x)[away], rtol=0, atol=1e-7)


def test_quarter_car_road_samples():
    road = quarter_car_road()
    s = RoadSettings()
    assert road.wheels == ("qc",) and road.z.shape == (1, 5001)
    assert road.dt == pytest.approx(0.002)
    np.testing.assert_allclose(road.t, np.arange(5001) * 0.002, rtol=0, atol=1e-12)
    np.testing.assert_allclose(road.z[0], s.profile(2.5 * road.t), rtol=0, atol=1e-16)
    np.testing.assert_allclose(road.z_dot[0], 2.5 * s.slope(2.5 * road.t), rtol=0, atol=1e-15)
    assert road.z[0, 0] == 0
    first = road.t[np.flatnonzero(road.z[0])[0]]
    assert 0.5 < first <= 0.5 + 0.002 + 1e-12                 # 1.25 m at 2.5 m/s
    # peaks at the bump centres, 1.5 s and 4.5 s
    k = np.argmax(road.z[0, :1500])
    assert road.t[k] == pytest.approx(1.5) and road.z[0, k] == pytest.approx(0.1)
    assert road.end_of_input == pytest.approx(13.75 / 2.5)    # 5.5 s
    assert np.all(road.z[0, road.t >= road.end_of_input] == 0)
    assert road.z[0, road.t < road.end_of_input].max() > 0
    np.testing.assert_array_equal(road.delays, [0.0])


def test_road_changes_pass_through():
    road = quarter_car_road(speed=5.0, horizon=4.0, dt=0.001, height=0.05)
    assert road.t.size == 4001 and road.z.max() == pytest.approx(0.05, rel=1e-6)
    assert road.end_of_input == pytest.approx(13.75 / 5.0)
    assert road.settings.speed == 5.0
    base = RoadSettings(length=2.0)
    assert quarter_car_road(base).settings.length == 2.0
    assert quarter_car_road(base, speed=1.0).settings.length == 2.0
    cleat = quarter_car_road(shape="rectangular")
    assert set(np.unique(cleat.z)) == {0.0, 0.1}
    assert np.all(cleat.z_dot == 0)


@pytest.mark.parametrize("settings, wheelbase", [(RoadSettings(), 3.1),
                                                 (RoadSettings(left_right_delay=0.1, speed=4.0,
                                                               horizon=8.0), 2.8)])
def test_full_car_road_delays(settings, wheelbase):
    road = full_car_road(settings, wheelbase=wheelbase)
    v, lr, dt = settings.speed, settings.left_right_delay, settings.dt
    rear = wheelbase / v
    assert road.wheels == CORNERS and road.z.shape == (4, road.t.size)
    np.testing.assert_allclose(road.delays, [0.0, lr, rear, rear + lr], rtol=1e-15)
    fl = road.z[0]
    for i, delay in enumerate([0.0, lr, rear, rear + lr]):
        shift = int(round(delay / dt))
        assert shift * dt == pytest.approx(delay)             # whole samples here
        # wheel i sees the front-left profile shifted by its delay
        np.testing.assert_allclose(road.z[i, shift:], fl[:fl.size - shift], rtol=0,
                                   atol=1e-12)
        assert np.all(road.z[i, :shift] == 0)
        first = road.t[np.flatnonzero(road.z[i])[0]]
        assert delay + settings.start / v < first <= delay + settings.start / v + dt + 1e-9
    assert road.end_of_input == pytest.approx(rear + lr + settings.road_length / v)
    assert np.all(road.z[:, road.t >= road.end_of_input] == 0)


def test_full_car_road_bad_wheelbase():
    for bad in (0.0, -3.1, math.nan, math.inf, 25.0, 1e6):
        with pytest.raises(ValueError, match=r"parameter 'wheelbase' must be a number in \(0, 20\] m"):
            full_car_road(wheelbase=bad)


# ---------------------------------------------------------------------------------------------
# road settings validation

@pytest.mark.parametrize("changes, pattern", [
    (dict(speed=-2.5), r"'speed' must be a number in \[0.1, 70\] m/s; got -2.5"),
    (dict(speed=0.0), r"'speed' must be a number in \[0.1, 70\] m/s"),
    (dict(speed=1e6), r"'speed' must be a number in \[0.1, 70\] m/s; got 1000000.0"),
    (dict(speed=1e-6), r"'speed' must be a number in \[0.1, 70\] m/s"),
    (dict(speed="fast"), r"'speed' must be a number in \[0.1, 70\] m/s; got 'fast'"),
    (dict(speed=True), r"'speed' must be a number in \[0.1, 70\] m/s; got True"),
    (dict(dt=0.0), r"'dt' must be a number in \[0.0001, 0.05\] s"),
    (dict(dt=-0.001), r"'dt' must be a number in \[0.0001, 0.05\] s"),
    (dict(dt=0.1), r"'dt' must be a number in \[0.0001, 0.05\] s"),
    (dict(height=math.nan), r"'height' must be a number in \[0.001, 0.5\] m"),
    (dict(height=0.0), r"'height' must be a number in \[0.001, 0.5\] m"),
    (dict(height=1e30), r"'height' must be a number in \[0.001, 0.5\] m; got 1e\+30"),
    (dict(length=-5.0), r"'length' must be a number in \[0.1, 100\] m"),
    (dict(length=1e-9), r"'length' must be a number in \[0.1, 100\] m"),
    (dict(spacing=-1.0), r"'spacing' must be a number in \[0, 1000\] m"),
    (dict(start=-0.1), r"'start' must be a number in \[0, 1000\] m"),
    (dict(start=1e6), r"'start' must be a number in \[0, 1000\] m"),
    (dict(left_right_delay=-0.25), r"'left_right_delay' must be a number in \[0, 10\] s"),
    (dict(horizon=math.inf), r"'horizon' must be a number in \[0.1, 600\] s"),
    (dict(horizon=0.0), r"'horizon' must be a number in \[0.1, 600\] s"),
    (dict(shape="triangle"), r"'shape' must be one of \('cosine', 'rectangular'\)"),
    (dict(n_bumps=0), r"'n_bumps' must be an integer in \[1, 10\]"),
    (dict(n_bumps=11), r"'n_bumps' must be an integer in \[1, 10\]"),
    (dict(n_bumps=2.5), r"'n_bumps' must be an integer in \[1, 10\]"),
    (dict(horizon=500.0, dt=0.0002), r"2500000 samples; at most 2,000,000"),
    (dict(speed=60.0, length=0.2), r"bump crossed in 0.00333 s, less than 10 samples of 'dt'"),
])
def test_bad_road_settings(changes, pattern):
    with pytest.raises(ValueError, match=pattern):
        RoadSettings(**changes)
    with pytest.raises(ValueError, match=pattern):
        quarter_car_road(**changes)
    with pytest.raises(ValueError, match=pattern):
        full_car_road(RoadSettings(), **changes)


@pytest.mark.parametrize("changes, end", [(dict(horizon=1.0), "5.5|6.99"),
                                          (dict(start=100.0), "45|46.49"),
                                          (dict(speed=0.1, horizon=100.0), r"137.5|168.8")])
def test_horizon_must_cover_the_road(changes, end):
    """Caught before any work: a horizon that ends before the last wheel leaves the last bump
    would leave the settling time and the RMS over the crossing undefined."""
    pattern = (rf"'horizon' \({changes.get('horizon', 10.0):g} s\) must be longer than the "
               rf"time the last wheel leaves the last bump \(({end}) s\)")
    with pytest.raises(ValueError, match=pattern):
        quarter_car_road(**changes)
    with pytest.raises(ValueError, match=pattern):
        full_car_road(RoadSettings(**changes))


def test_unknown_road_parameter():
    with pytest.raises(ValueError, match=r"unknown road parameter\(s\) \['velocity'\]; allowed"):
        quarter_car_road(velocity=3.0)
    with pytest.raises(ValueError, match=r"unknown road parameter\(s\) \['bumps'\]"):
        RoadSettings().replace(bumps=3)


@pytest.mark.parametrize("value", [math.nan, None])
def test_n_bumps_nan_or_none_message_names_the_parameter(value):
    """Regression (fixed): RoadSettings(n_bumps=nan) raises int()'s own
    'cannot convert float NaN to integer' (and n_bumps=None a TypeError) instead of the
    "road parameter 'n_bumps' must be an integer in [1, 10]" message given for 0, 11 or 2.5:
    ``int(self.n_bumps)`` is evaluated before the range check, outside any try/except."""
    with pytest.raises(ValueError, match=r"'n_bumps' must be an integer in \[1, 10\]"):
        RoadSettings(n_bumps=value)
