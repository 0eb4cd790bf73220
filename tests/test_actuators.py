"""The sampled-control path (suspension_helpers.actuators) against independent oracles: the
linear PID simulation it must reproduce when nothing is limited, a stiff integrator of the
continuous saturated law (tests/oracles.py, typed from the paper), and the energy argument a
semi-active damper must obey."""
import numpy as np
import pytest

from oracles import integrate_nonlinear, qc_eom
from suspension_helpers import models, roads, simulation
from suspension_helpers.actuators import (Actuator, PIDController, SemiActiveDamper,
                                          simulate_sampled)

PAPER_QC_LQR = dict(kp=227.13, ki=1.20, kd=5878.56)           # paper Table 3
PAPER_FC_LQR = dict(kp=[54925, 77573, 75900, 44412], ki=[14983, 28774, 35196, 61465],
                    kd=[4110, 6119, 1509, 1491])               # paper Table 4
QC_OUT = ["zs_acc", "travel_qc", "tyre_deflection_qc"]


def _relative_errors(sampled, linear, names):
    return {n: np.abs(sampled[n] - linear[n]).max() / np.abs(linear[n]).max() for n in names}


def test_unlimited_sampled_pid_reproduces_the_linear_quarter_car():
    """No limit, no lag, a sample equal to the road step: the linear PID simulation's signals
    within 1e-3 of each one's peak at a 0.25 ms step; the error halves with the step (a held
    force lags the continuous one by half a sample: first order)."""
    errors = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        road = roads.quarter_car_road(dt=dt)
        linear = simulation.simulate(models.quarter_car(**PAPER_QC_LQR), road, QC_OUT + ["force_qc"])
        sampled = simulate_sampled(models.quarter_car(), road, PIDController(**PAPER_QC_LQR),
                                   outputs=QC_OUT)
        e = _relative_errors(sampled, linear, QC_OUT)
        e["force"] = np.abs(sampled.force[0, 0] - linear["force_qc"][0]).max() / np.abs(
            linear["force_qc"][0]).max()
        errors.append(e)
    assert max(errors[-1].values()) < 1e-3, errors[-1]
    for coarse, fine in zip(errors[:-1], errors[1:]):
        for name in coarse:
            assert 1.8 < coarse[name] / fine[name] < 2.2, (name, coarse[name], fine[name])


def test_unlimited_sampled_pid_reproduces_the_linear_full_car():
    road = roads.full_car_road(dt=2.5e-4, horizon=8.0)
    names = ["z_acc"] + [f"travel_{c}" for c in models.FULL_CAR_CORNERS]
    linear = simulation.simulate(models.full_car(**PAPER_FC_LQR), road, names)
    sampled = simulate_sampled(models.full_car(), road, PIDController(**PAPER_FC_LQR), outputs=names)
    errors = _relative_errors(sampled, linear, names)
    assert max(errors.values()) < 1e-3, errors


def test_saturated_pid_converges_to_radau_at_first_order():
    """The continuous law with the force saturated at 60 N (the paper's design asks 139 N on
    the bump), integrated by Radau at rtol 1e-10 on the continuous road: the sampled
    law's travel error falls by half each time the sample halves."""
    limit = 60.0
    f = qc_eom(**PAPER_QC_LQR, force_limit=limit)
    coarse = roads.quarter_car_road(dt=2e-3)
    X = integrate_nonlinear(f, 5, coarse)
    travel = X[0] - X[2]
    errors = []
    for every in (1, 2, 4):
        road = roads.quarter_car_road(dt=2e-3 / every)
        r = simulate_sampled(models.quarter_car(), road, PIDController(**PAPER_QC_LQR),
                             Actuator(force_limit=limit), outputs=["travel_qc"])
        assert np.isclose(np.abs(r.force).max(), limit)        # the limit is reached
        errors.append(np.abs(r["travel_qc"][0, ::every] - travel).max() / np.abs(travel).max())
    assert errors[0] < 0.01
    ratios = [a / b for a, b in zip(errors[:-1], errors[1:])]
    assert all(1.7 < q < 2.3 for q in ratios), (errors, ratios)


def test_a_digital_controller_held_over_a_multiple_of_the_step_matches_a_coarser_road():
    """A 2 ms controller on a 1 ms road is a 2 ms controller: its travel is near a 2 ms road's
    (only the car's response between samples is finer), and a 1 ms controller is nearer the
    continuous law than either."""
    fine = roads.quarter_car_road(dt=1e-3)
    law = PIDController(**PAPER_QC_LQR)
    held = simulate_sampled(models.quarter_car(), fine, law, Actuator(sample_time=2e-3),
                            outputs=["travel_qc"])
    coarse = simulate_sampled(models.quarter_car(), roads.quarter_car_road(dt=2e-3), law,
                              outputs=["travel_qc"])
    every_step = simulate_sampled(models.quarter_car(), fine, law, outputs=["travel_qc"])
    linear = simulation.simulate(models.quarter_car(**PAPER_QC_LQR), fine, ["travel_qc"])
    peak = np.abs(linear["travel_qc"]).max()
    assert np.abs(held["travel_qc"][0, ::2] - coarse["travel_qc"][0]).max() < 0.01 * peak
    err_fine = np.abs(every_step["travel_qc"] - linear["travel_qc"]).max()
    err_held = np.abs(held["travel_qc"] - linear["travel_qc"]).max()
    assert err_fine < err_held


def test_force_limit_rate_limit_and_lag_hold():
    road = roads.quarter_car_road()
    law = PIDController(**PAPER_QC_LQR)
    r = simulate_sampled(models.quarter_car(), road, law, Actuator(force_limit=50.0))
    assert np.abs(r.force).max() <= 50.0 and np.isclose(np.abs(r.force).max(), 50.0)
    r = simulate_sampled(models.quarter_car(), road, law, Actuator(rate_limit=500.0))
    steps = np.abs(np.diff(r.force, axis=2))
    assert steps.max() <= 500.0 * road.dt * (1 + 1e-12)
    assert np.isclose(steps.max(), 500.0 * road.dt)             # the limit is reached
    # a first-order lag: slower bandwidths lag more; a very fast one is the ideal actuator
    ideal = simulate_sampled(models.quarter_car(), road, law)
    errors = [np.abs(simulate_sampled(models.quarter_car(), road, law, Actuator(bandwidth=b)).force
                     - ideal.force).max() for b in (2.0, 10.0, 1000.0)]
    assert errors[0] > errors[1] > errors[2]
    assert errors[2] < 0.05 * np.abs(ideal.force).max()


def test_lag_is_first_order_with_its_bandwidth():
    """The lagged force solves F' = w (F_cmd - F) with the command held over each step:
    F_(k+1) = e^(-w dt) F_k + (1 - e^(-w dt)) F_cmd,k, the ODE's exact solution."""
    road = roads.quarter_car_road()
    w = 2 * np.pi * 5.0
    r = simulate_sampled(models.quarter_car(), road, PIDController(**PAPER_QC_LQR),
                         Actuator(bandwidth=5.0))
    F, command = r.force[0, 0], r.command[0, 0]
    decay = np.exp(-w * road.dt)
    assert np.abs(command).max() > 100.0
    assert np.abs(F[1:] - (decay * F[:-1] + (1 - decay) * command[:-1])).max() < 1e-9 * np.abs(F).max()


@pytest.mark.parametrize("law", ["skyhook", "groundhook", "hybrid"])
@pytest.mark.parametrize("on_off", [False, True])
@pytest.mark.parametrize("model", ["quarter", "full"])
@pytest.mark.parametrize("every", [1, 5])
def test_semi_active_damper_never_injects_energy_and_stays_in_bounds(law, on_off, model, every):
    """Also with a valve set only every 5th step: the coefficient is held, not the force (a
    held force pushed along the motion when the travel rate changed sign within a sample)."""
    rng = np.random.default_rng(7)
    n = 20
    damper = SemiActiveDamper(300.0, 4000.0, c_sky=rng.uniform(0, 1e4, n),
                              c_gnd=rng.uniform(0, 1e4, n), law=law, on_off=on_off)
    if model == "quarter":
        system, road = models.quarter_car(cs=300.0), roads.quarter_car_road()
    else:
        system, road = models.full_car(csf=300.0, csr=300.0), roads.full_car_road()
    r = simulate_sampled(system, road, damper, Actuator(sample_time=every * road.dt))
    assert r.stable.all()
    scale = np.abs(r.force).max() * np.abs(r.travel_rate).max()
    assert r.power.max() <= 1e-12 * scale            # dissipative at every sample
    assert r.coefficient.min() >= 300.0 and r.coefficient.max() <= 4000.0
    assert np.allclose(r.force, -r.coefficient * r.travel_rate, rtol=1e-12, atol=1e-12 * scale ** 0.5)
    assert np.any(r.coefficient > 300.0) and np.any(r.coefficient == 300.0)


def test_continuous_skyhook_converges_to_radau_at_first_order():
    """An independent oracle of the semi-active law: clipped skyhook (c = -f / s' within
    [c_min, c_max] where f = -c_sky zs' is dissipative, else c_min) typed into the quarter
    car's equations and integrated by Radau on the continuous road; the sampled damper's
    travel error halves with the step."""
    from oracles import QC

    c_min, c_max, c_sky = 400.0, 5500.0, 3000.0

    def f(x, zr, zr_dot):
        zs, vs, zu, vu = x
        s, s_dot = zs - zu, vs - vu
        wanted = -c_sky * vs
        c = np.clip(-wanted / s_dot, c_min, c_max) if wanted * s_dot < 0 else c_min
        force = -c * s_dot
        return np.array([vs, (-QC["ks"] * s + force) / QC["ms"], vu,
                         (QC["ks"] * s - force - QC["kt"] * (zu - zr[0])
                          - QC["ct"] * (vu - zr_dot[0])) / QC["mu"]]), None

    X = integrate_nonlinear(f, 4, roads.quarter_car_road(dt=2e-3), rtol=1e-9, atol=1e-12)
    travel = X[0] - X[2]
    errors = []
    for every in (1, 2, 4):
        road = roads.quarter_car_road(dt=2e-3 / every)
        r = simulate_sampled(models.quarter_car(cs=c_min), road,
                             SemiActiveDamper(c_min, c_max, c_sky=c_sky), outputs=["travel_qc"])
        errors.append(np.abs(r["travel_qc"][0, ::every] - travel).max() / np.abs(travel).max())
    assert errors[0] < 0.005
    assert all(1.7 < a / b < 2.3 for a, b in zip(errors[:-1], errors[1:])), errors


def test_exact_stationary_power_matches_a_simulated_road():
    """actuators.stationary_power (Gaussian closed forms) against the sampled simulation of a
    long ISO 8608 class C road at 20 m/s, 1 ms steps: the mean power drawn, the net mean and
    the RMS power within four batch-means standard errors (plus the 1 ms hold's bias, 1 %),
    for a design that draws power (a stiff proportional term) and one that mostly damps."""
    from suspension_helpers import random_roads

    gains = dict(kp=[2e4, 200.0], ki=[1e3, 1.0], kd=[500.0, 5000.0])
    exact = actuators_stationary(gains)
    settings = random_roads.RandomRoadSettings(road_class="C", speed=20.0, length=3000.0, seed=5, dt=1e-3)
    r = simulate_sampled(models.quarter_car(), random_roads.quarter_car_random_road(settings),
                         PIDController(**gains), outputs=["travel_qc"])
    power = r.power[:, 0, 5000:]                      # 5 s of warm-up left out
    batches = power[:, : power.shape[1] // 20 * 20].reshape(2, 20, -1)
    for name, stat in (("mean power drawn [W]", lambda p: np.maximum(p, 0).mean(axis=-1)),
                       ("mean net power [W]", lambda p: p.mean(axis=-1)),
                       ("RMS power, busiest corner [W]", lambda p: np.sqrt((p ** 2).mean(axis=-1)))):
        simulated, spread = stat(power), stat(batches).std(axis=1, ddof=1) / np.sqrt(20)
        assert np.all(np.abs(simulated - exact[name]) < 4 * spread + 0.01 * np.abs(exact[name])), (
            name, simulated, exact[name], spread)
    assert exact["mean power drawn [W]"][0] > 1.0          # the first design does draw power


def actuators_stationary(gains):
    from suspension_helpers.actuators import stationary_power

    return stationary_power(models.quarter_car(**gains), "C", 20.0)


def test_semi_active_at_a_fixed_coefficient_is_the_passive_car():
    """c_min = c_max: the damper is a plain one and the car its passive self."""
    road = roads.quarter_car_road()
    damper = SemiActiveDamper(1000.0, 1000.0, c_sky=5000.0)
    r = simulate_sampled(models.quarter_car(cs=1000.0), road, damper, outputs=["travel_qc"])
    passive = simulation.simulate(models.quarter_car(), road, ["travel_qc"])
    assert np.abs(r["travel_qc"] - passive["travel_qc"]).max() < 1e-12


def test_skyhook_rides_better_than_its_passive_bounds():
    """Karnopp's result on the bump: continuous skyhook within [300, 4000] N s/m gives a lower
    RMS body acceleration than the passive damper at Table 2's 1000 N s/m."""
    road = roads.quarter_car_road()
    sky = simulate_sampled(models.quarter_car(cs=300.0), road,
                           SemiActiveDamper(300.0, 4000.0, c_sky=3000.0), outputs=["zs_acc"])
    passive = simulation.simulate(models.quarter_car(), road, ["zs_acc"])
    rms = lambda y: np.sqrt(np.mean(y ** 2))
    assert rms(sky["zs_acc"][0]) < rms(passive["zs_acc"][0])


def test_a_sampled_loop_that_diverges_is_flagged_not_nan():
    """A derivative gain of 1e5 N s/m on a 59 kg wheel at 2 ms (k_d dt / m_u = 3.4 > 2) is
    unstable as a digital loop, though stable as a continuous one."""
    road = roads.quarter_car_road()
    r = simulate_sampled(models.quarter_car(), road, PIDController(kp=1.0, ki=1.0, kd=[1e3, 1e5]))
    assert models.quarter_car(kp=1.0, ki=1.0, kd=[1e3, 1e5]).stable().all()
    assert r.stable.tolist() == [True, False]
    assert np.all(np.isfinite(r.signals)) and np.all(r.signals[1] == 0)


@pytest.mark.parametrize("kwargs, words", [
    (dict(force_limit=0.0), "'force_limit' must be a number in [1, 1e+06] N"),
    (dict(force_limit=-5.0), "'force_limit'"),
    (dict(force_limit=float("nan")), "'force_limit'"),
    (dict(bandwidth=0.0), "'bandwidth' must be a number in [0.1, 1000] Hz"),
    (dict(bandwidth=5e3), "'bandwidth'"),
    (dict(rate_limit=0.0), "'rate_limit'"),
    (dict(sample_time=1e-6), "'sample_time' must be a number in [0.0001, 0.1] s"),
    (dict(sample_time="1 ms"), "'sample_time'"),
])
def test_bad_actuator_settings_are_refused_naming_them(kwargs, words):
    with pytest.raises(ValueError) as err:
        Actuator(**kwargs)
    assert words in str(err.value)


def test_sample_time_must_be_a_whole_multiple_of_the_step():
    with pytest.raises(ValueError, match="'sample_time' .* whole multiple"):
        simulate_sampled(models.quarter_car(), roads.quarter_car_road(),
                         PIDController(**PAPER_QC_LQR), Actuator(sample_time=0.003))


@pytest.mark.parametrize("kwargs, words", [
    (dict(c_min=2000.0, c_max=1000.0), "'c_min' (2000) must not exceed 'c_max'"),
    (dict(c_min=-1.0, c_max=1000.0), "'c_min' must be a number in [0, 1e+06]"),
    (dict(c_min=0.0, c_max=float("inf")), "'c_max'"),
    (dict(c_min=0.0, c_max=100.0, law="sky"), "'law' must be one of"),
])
def test_bad_damper_settings_are_refused_naming_them(kwargs, words):
    with pytest.raises(ValueError) as err:
        SemiActiveDamper(**kwargs)
    assert words in str(err.value)


def test_wrong_plant_or_gains_are_refused():
    road = roads.quarter_car_road()
    with pytest.raises(ValueError, match="passive LinearSystem"):
        simulate_sampled(models.quarter_car(kp=1.0), road, PIDController(kp=1.0))
    with pytest.raises(ValueError, match="c_min = 300"):
        simulate_sampled(models.quarter_car(), road, SemiActiveDamper(300.0, 4000.0, c_sky=1.0))
    with pytest.raises(ValueError, match="'kd' must be finite"):
        simulate_sampled(models.quarter_car(), road, PIDController(kd=-1.0))
    with pytest.raises(ValueError, match="must give the same number of designs"):
        simulate_sampled(models.quarter_car(ks=[3e4, 4e4]), road, PIDController(kd=[1.0, 2.0, 3.0]))
    with pytest.raises(ValueError, match="only the actuator's 'sample_time'"):
        simulate_sampled(models.quarter_car(cs=300.0), road, SemiActiveDamper(300.0, 4000.0),
                         Actuator(force_limit=100.0))


def test_a_large_lagged_force_is_no_divergence():
    """The lag's force is a state in newtons: a 5000 N force through a 10 Hz lag is no sign of
    an unstable loop (it was taken for one when the check read every state as metres)."""
    road = roads.quarter_car_road(height=0.3, speed=10.0, horizon=5.0)
    r = simulate_sampled(models.quarter_car(), road, PIDController(kp=2e4, kd=3e3),
                         Actuator(bandwidth=10.0))
    assert np.abs(r.force).max() > 2e3
    assert r.stable.all()


from hypothesis import HealthCheck, given, settings, strategies as st  # noqa: E402

_SHORT = roads.quarter_car_road(horizon=6.0)


@settings(max_examples=25, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(kp=st.floats(0.0, 5e4), ki=st.floats(0.0, 5e4), kd=st.floats(0.0, 1e4),
       limit=st.one_of(st.none(), st.floats(1.0, 1e4)), bandwidth=st.one_of(st.none(), st.floats(0.5, 200.0)),
       rate=st.one_of(st.none(), st.floats(10.0, 1e6)), every=st.integers(1, 5))
def test_any_pid_through_any_actuator_gives_finite_limited_signals(kp, ki, kd, limit, bandwidth, rate, every):
    """Inside the declared ranges: finite signals (or a flagged divergence, zeros), and the
    applied force never beyond its limit."""
    r = simulate_sampled(models.quarter_car(), _SHORT, PIDController(kp=kp, ki=ki, kd=kd),
                         Actuator(force_limit=limit, bandwidth=bandwidth, rate_limit=rate,
                                  sample_time=every * _SHORT.dt))
    assert np.all(np.isfinite(r.signals)) and np.all(np.isfinite(r.force))
    if limit is not None:
        assert np.abs(r.force).max() <= limit * (1 + 1e-12)
    if not r.stable[0]:
        assert np.all(r.signals == 0)


@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow])
@given(c_min=st.floats(0.0, 3000.0), width=st.floats(0.0, 8000.0), c_sky=st.floats(0.0, 1e5),
       c_gnd=st.floats(0.0, 1e5), law=st.sampled_from(["skyhook", "groundhook", "hybrid"]),
       on_off=st.booleans())
def test_any_semi_active_damper_dissipates_and_stays_in_its_range(c_min, width, c_sky, c_gnd, law, on_off):
    damper = SemiActiveDamper(c_min, c_min + width, c_sky=c_sky, c_gnd=c_gnd, law=law, on_off=on_off)
    r = simulate_sampled(models.quarter_car(cs=c_min), _SHORT, damper)
    assert r.stable.all() and np.all(np.isfinite(r.signals))
    scale = max(np.abs(r.force).max() * np.abs(r.travel_rate).max(), 1e-300)
    assert r.power.max() <= 1e-12 * scale
    assert r.coefficient.min() >= c_min - 1e-9 and r.coefficient.max() <= c_min + width + 1e-9
