"""Benchmarks, each a ratio against a baseline measured in the same run (``make bench``).

1. Simulation: a population of 100 PID designs (random within the paper's Table 1 bounds) over
   10 s of the default double bump (dt = 2 ms, 5001 samples), quarter car and full car, with the
   outputs the GA-CB objective needs. Baseline: a loop of ``scipy.signal.lsim`` (zero-order
   hold, the same discretisation) over the designs on the same time grid, run on a subset and
   scaled to 100. Also printed: the largest difference between the two, relative to each
   signal's peak.
   Also timed: the same call on the road taken as samples (``smooth=False``, the velocity
   held over each sample, as before issue 10): the cost of the first-order hold that brings
   every signal within 0.1 % of the continuous bump.
2. GA: a paper-size GA-CB run (population 100, 50 generations, 5100 evaluations) for the
   quarter car (5 variables) and the full car (16). Baseline: evaluating the same number of
   designs one at a time as a MATLAB ``ga`` + ``lsim`` user does: build the design's model,
   then ``lsim`` it (the median of a subset, scaled).

3. Sampled control (issue 23): 100 PID designs (gains within Table 1's bounds, capped at 2e4,
   2e4 and 5e3: above them the continuous baseline turns stiff and RK45 crawls, which would
   flatter the ratio) through an actuator saturated at
   the paper's g8 limit with a 2 ms digital controller, 10 s of the bump, quarter and full car
   (``actuators.simulate_sampled``). Baseline: a per-design ``scipy.integrate.solve_ivp`` (RK45,
   rtol 1e-6) of the same saturated PID law in continuous time on the same car matrices and
   road (conservative: the sampled law held sample by sample would cost solve_ivp a restart
   per sample), run on a subset and scaled to 100. Also printed: the largest difference of the travel
   relative to its peak (the held force against the continuous one: first order in the sample).

Timings are taken in rounds, each round timing the baseline and then ours; a ratio is taken per
round (both within a second or two, so that drifts of the machine's speed cancel), and the
median over the rounds is printed with its range. Nothing here asserts a wall-clock time.
Everything runs in this one process.

This process runs with single-threaded BLAS (``OPENBLAS_NUM_THREADS=1`` unless set otherwise):
``lsim`` is faster so on the project's 2-core machine (OpenBLAS's threads cost more than they
give on matrices this small), so the baseline is the faster of the two; the simulation limits
BLAS to one thread within each call anyway.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # before numpy is imported; see above
os.environ.setdefault("OMP_NUM_THREADS", "1")

import dataclasses  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.signal  # noqa: E402

import suspension_helpers as sh  # noqa: E402
from suspension_helpers import objectives  # noqa: E402
from suspension_helpers.ga import ga  # noqa: E402
from suspension_helpers.simulation import road_inputs  # noqa: E402

LOWER = {"ks": 15000, "cs": 400, "kp": 1, "ki": 1, "kd": 1}
UPPER = {"ks": 80000, "cs": 5500, "kp": 150000, "ki": 150000, "kd": 150000}


def median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def random_population(model, n, rng):
    u = lambda k, size=None: rng.uniform(LOWER[k], UPPER[k], size)  # noqa: E731
    if model == "quarter":
        return sh.quarter_car(ks=u("ks", n), cs=u("cs", n), kp=u("kp", n), ki=u("ki", n),
                              kd=u("kd", n))
    return sh.full_car(ksf=u("ks", n), ksr=u("ks", n), csf=u("cs", n), csr=u("cs", n),
                       kp=u("kp", (n, 4)), ki=u("ki", (n, 4)), kd=u("kd", (n, 4)))


def cb_outputs(model):
    if model == "quarter":
        return ["zs_acc", "zs_jerk", "travel_qc", "tyre_deflection_qc", "zu", "force_qc"]
    c4 = ("fl", "fr", "rl", "rr")
    return (["z_acc", "z_jerk"] + [f"travel_{c}" for c in c4] + [f"tyre_deflection_{c}" for c in c4]
            + [f"zu_{c}" for c in c4] + [f"force_{c}" for c in c4])


def lsim_inputs(system, road, outputs):
    """What every design's lsim call shares, made once: output matrices and road velocities."""
    n_w = len(system.corners)
    C, D = system.output_matrices(outputs)
    return C, D[:, :, :n_w], road_inputs(system, road)[:, :n_w]


def lsim_design(system, i, road, shared):
    """One design with scipy.signal.lsim (ZOH on the road velocity, as in our discretisation)."""
    C, D, U = shared
    n_w = U.shape[1]
    _, y, _ = scipy.signal.lsim((system.A[i], system.B[i][:, :n_w], C[i], D[i]), U,
                                road.t, interp=False)
    return np.atleast_2d(y.T) if y.ndim == 1 else y.T


def paired(ours, baseline):
    """Median and range of the per-round ratios baseline / ours (each round's two timings were
    taken within a second of each other, so the machine's slow drifts cancel in them)."""
    ratios = sorted(b / o for o, b in zip(ours, baseline))
    return statistics.median(ratios), ratios[0], ratios[-1]


def simulation_benchmark(model, rng, rounds=9, per_round=3):
    road = sh.quarter_car_road() if model == "quarter" else sh.full_car_road()
    system = random_population(model, 100, rng)
    outputs = cb_outputs(model)
    idx = np.flatnonzero(system.stable())
    sampled = dataclasses.replace(road, smooth=False)          # as lsim takes a road
    shared = lsim_inputs(system, sampled, outputs)
    calls = {"simulate": lambda: sh.simulate(system, road, outputs=outputs),   # as the GA-CB
             "simulate_peaks": lambda: sh.simulate_peaks(system, road, outputs,  # objective
                                                         rms_outputs=outputs[:1]),
             "sampled road": lambda: sh.simulate_peaks(system, sampled, outputs,
                                                       rms_outputs=outputs[:1])}
    ours = {name: [] for name in calls}
    baseline, reference = [], {}                            # per round: lsim loop, scaled to 100
    for r in range(rounds):                                 # interleaved, so drifts cancel
        per_design = []
        for i in idx[np.arange(r * per_round, (r + 1) * per_round) % idx.size]:
            t0 = time.perf_counter()
            reference[i] = lsim_design(system, i, road, shared)
            per_design.append(time.perf_counter() - t0)
        baseline.append(statistics.median(per_design) * 100)
        for name, call in calls.items():
            ours[name].append(median_time(call, 3))
    result = sh.simulate(system, sampled, outputs=outputs)
    err = max(np.max(np.abs(result.signals[i] - ref)) for i, ref in reference.items())
    rel = max(np.max(np.abs(result.signals[i] - ref) / np.maximum(np.abs(ref).max(axis=1,
              keepdims=True), 1e-300)) for i, ref in reference.items())
    loop = statistics.median(baseline)
    print(f"simulation, {model} car: 100 PID designs, {road.t.size} samples, {len(outputs)} outputs")
    print(f"  lsim loop ({rounds} rounds of {per_round} designs, scaled to 100): median "
          f"{loop:.3f} s per population ({loop * 10:.2f} ms a design; rounds "
          f"{min(baseline):.3f}-{max(baseline):.3f} s)")
    ratios = {}
    for name, label in (("simulate", "all signals kept"), ("simulate_peaks", "GA path, reduced")):
        ratio, low, high = paired(ours[name], baseline)
        ratios[name] = ratio
        print(f"  {name} ({label}): {statistics.median(ours[name]):.4f} s -> {ratio:5.1f} x "
              f"faster ({low:.0f}-{high:.0f} over the rounds)")
    smooth = statistics.median(a / b for a, b in zip(ours["simulate_peaks"], ours["sampled road"]))
    print(f"  the first-order hold on the road velocity costs {smooth:.2f} x the time of the "
          f"road taken as samples ({statistics.median(ours['sampled road']):.4f} s)")
    print(f"  max |ours - lsim| / signal peak (the road as samples, as lsim takes it): "
          f"{rel:.2e} (absolute {err:.2e})")
    return ratios


def fresh_round(model: str, seed: int) -> dict:
    """One round of the fair measurement (issue 24), meant to run in a fresh process: a new
    random population of 100 Table 1 designs, its lsim loop (a subset of 10 designs, scaled
    to 100) and ``simulate_peaks`` called as a user calls it (the default: the RMS of every
    output), the first call of the process included; then the cost of that default against
    the RMS of one output, alternated over three calls each."""
    rng = np.random.default_rng(seed)
    road = sh.quarter_car_road() if model == "quarter" else sh.full_car_road()
    system = random_population(model, 100, rng)
    outputs = cb_outputs(model)
    shared = lsim_inputs(system, dataclasses.replace(road, smooth=False), outputs)
    t0 = time.perf_counter()
    for i in range(10):
        lsim_design(system, i, road, shared)
    lsim = (time.perf_counter() - t0) * 10
    t0 = time.perf_counter()
    sh.simulate_peaks(system, road, outputs)             # the first call of this process
    first = time.perf_counter() - t0
    every, one = [], []
    for _ in range(3):
        every.append(median_time(lambda: sh.simulate_peaks(system, road, outputs), 1))
        one.append(median_time(lambda: sh.simulate_peaks(system, road, outputs,
                                                         rms_outputs=outputs[:1]), 1))
    return {"lsim": lsim, "first": first, "every": statistics.median(every),
            "one": statistics.median(one), "stable": int(system.stable().sum())}


def fresh_process_benchmark(model, rounds=5):
    """:func:`fresh_round` in a new Python process per round (seeds 0, 1, ...): the speed-up
    of the default call over the lsim loop, first call and later calls, and the cost of the
    RMS of every output against one."""
    results = []
    for seed in range(rounds):
        out = subprocess.run([sys.executable, __file__, "--fresh-round", model, str(seed)],
                             check=True, capture_output=True, text=True).stdout
        results.append(json.loads(out.strip().splitlines()[-1]))
    first = paired([r["first"] for r in results], [r["lsim"] for r in results])
    later = paired([r["every"] for r in results], [r["lsim"] for r in results])
    rms = sorted(r["every"] / r["one"] for r in results)
    print(f"simulation, {model} car, fair measurement: a new process and a new random population "
          f"of 100 Table 1 designs each round ({rounds} rounds; stable designs "
          f"{min(r['stable'] for r in results)}-{max(r['stable'] for r in results)}), "
          "simulate_peaks(system, road, outputs) with its default RMS of every output")
    print(f"  lsim loop: median {statistics.median(r['lsim'] for r in results):.3f} s per population")
    print(f"  the process's first call: {first[0]:5.1f} x faster ({first[1]:.0f}-{first[2]:.0f})")
    print(f"  later calls:              {later[0]:5.1f} x faster ({later[1]:.0f}-{later[2]:.0f})")
    print(f"  RMS of every output / RMS of one: {statistics.median(rms):.3f} "
          f"({rms[0]:.3f}-{rms[-1]:.3f})")
    return {"first call": first[0], "later calls": later[0], "rms every/one": statistics.median(rms)}


def study_time_breakdown(output_dir=None) -> None:
    """Where the last ``make study``'s time went (issue 24), from its output folder: per
    notebook its run time (``study_runs.json``) and the seconds its optimisers spent in
    objective calls, in its kernel and in the sweep points it ran on workers (``run`` of its
    results.json, :data:`suspension_helpers.ga.OPTIMISER_TIME`); everything else is the
    kernel's start, the simulations and tables outside the optimisers, the figures and the
    report. Nothing is run here: run ``make study`` first."""
    output = Path(output_dir) if output_dir else Path(__file__).resolve().parents[1] / "output"
    runs_file = output / "study_runs.json"
    if not runs_file.is_file():
        print(f"study time breakdown: no {runs_file} (run `make study` first)")
        return
    runs = json.loads(runs_file.read_text(encoding="utf-8"))
    print(f"study time breakdown ({runs_file}): seconds per notebook")
    print(f"  {'notebook':26s} {'run':>7s} {'optimiser':>10s} {'on workers':>11s} {'other':>7s}")
    totals = [0.0, 0.0, 0.0]
    for name, run in runs.items():
        seconds = run.get("seconds")
        results = output / name / "results.json"
        meta = json.loads(results.read_text(encoding="utf-8")).get("run", {}) if results.is_file() else {}
        kernel = meta.get("optimiser_seconds")
        workers = meta.get("optimiser_seconds_on_workers", 0.0)
        if not isinstance(seconds, (int, float)) or kernel is None:
            print(f"  {name:26s} (not recorded: {run.get('status', 'unfinished')})")
            continue
        totals = [totals[0] + seconds, totals[1] + kernel, totals[2] + workers]
        other = "-" if workers else f"{seconds - kernel:7.1f}"   # a sweep's kernel waits on them
        print(f"  {name:26s} {seconds:7.1f} {kernel:10.1f} {workers:11.1f} {other:>7s}")
    print(f"  {'all notebooks':26s} {totals[0]:7.1f} {totals[1]:10.1f} {totals[2]:11.1f}")
    print("  (run: the notebook's wall time; optimiser: objective calls of its GA, polish and "
          "NSGA-II runs in its kernel; on workers: those of its sweep points, seconds on the "
          "sweep's workers, in parallel, while its kernel waits; other: run - optimiser, the "
          "kernel's start, simulations and tables outside the optimisers, figures)")


def ga_benchmark(model, rng, rounds=5, per_round=5):
    objective = objectives.QuarterCarCB() if model == "quarter" else objectives.FullCarCB()
    lower, upper = objective.bounds()
    outputs = cb_outputs(model)
    runs, seconds, baseline = [], [], []
    n_w = len(objective.system(lower[None, :]).corners)
    U = road_inputs(objective.system(lower[None, :]), objective.road)[:, :n_w]   # shared
    for _ in range(rounds):                                 # interleaved, so drifts cancel
        per_design = []
        for x in lower + rng.uniform(size=(per_round, lower.size)) * (upper - lower):
            t0 = time.perf_counter()
            system = objective.system(x[None, :])                # the design's own model
            C, D = system.output_matrices(outputs)
            lsim_design(system, 0, objective.road, (C, D[:, :, :n_w], U))
            per_design.append(time.perf_counter() - t0)
        seconds.append(median_time(
            lambda: runs.append(ga(objective, lower, upper, seed=1, verbose=False)), 1))
        baseline.append(statistics.median(per_design) * runs[-1].n_evaluations)
    evaluations = runs[-1].n_evaluations
    ratio, low, high = paired(seconds, baseline)
    print(f"GA-CB, {model} car: population 100 x 50 generations, {evaluations} evaluations")
    print(f"  model + lsim per design ({rounds} rounds of {per_round}, x {evaluations}): median "
          f"{statistics.median(baseline):8.2f} s")
    print(f"  ga() with the vectorised objective:      {statistics.median(seconds):8.2f} s  -> "
          f"{ratio:6.1f} x faster ({low:.0f}-{high:.0f} over the rounds; best J "
          f"{runs[-1].fun:.6g})")
    return ratio


# ---------------------------------------------------------------------------------------------
# 3. Random road (issue 12): the exact stationary RMS against a time simulation as accurate


def random_road_benchmark(rng, rounds=3, speed=20.0, target=0.01, warm_up=10.0):
    """100 quarter-car PID designs (random within Table 1) on an ISO 8608 class C road at
    20 m/s: the exact stationary RMS (``ride_response.stationary_response``, one Lyapunov solve
    a design) against a time simulation (``ride_response.simulated_response``, the road's
    generation included) long enough for a 1 % standard error (batch means) on every design's
    a_w, the most that a simulation can claim without the exact answer (the exact one is good
    to 1e-9). A 300 s pilot (30 batches) gives each design's error; the record needed grows as
    its square; the longest need (the worst design's) is timed."""
    from suspension_helpers import random_roads as rr
    from suspension_helpers import ride_response

    system = random_population("quarter", 100, rng)
    exact = ride_response.stationary_response(system, "C", speed)            # also its first call
    pilot = rr.quarter_car_random_road(speed=speed, length=speed * (300.0 + warm_up), seed=1)
    estimate, error = ride_response.simulated_response(system, pilot, warm_up=warm_up, batches=30)
    stable = exact.stable
    need = (pilot.t[-1] - warm_up) * (error.a_w / estimate.a_w / target) ** 2
    seconds = float(np.ceil(need[stable].max() / 100.0) * 100.0)
    pieces = int(np.ceil(seconds / 1500.0))                       # seeds of at most 1500 s
    length = speed * (seconds / pieces + warm_up)

    def simulation():
        roads = [rr.quarter_car_random_road(speed=speed, length=length, seed=10 + i)
                 for i in range(pieces)]
        return ride_response.simulated_response(system, roads, warm_up=warm_up)

    ours, baseline = [], []
    for _ in range(rounds):                                 # interleaved, so drifts cancel
        ours.append(median_time(lambda: ride_response.stationary_response(system, "C", speed), 5))
        t0 = time.perf_counter()
        estimate, error = simulation()
        baseline.append(time.perf_counter() - t0)
    ratio, low, high = paired(ours, baseline)
    rel = (error.a_w / estimate.a_w)[stable]
    print(f"random road (ISO 8608 class C, {speed:g} m/s), quarter car: {stable.sum()} stable "
          "PID designs")
    print(f"  1 % standard error on a_w (batch means) for every design needs {seconds:.0f} s "
          f"of simulated road (pilot: median {np.median(need[stable]):.0f} s, "
          f"max {need[stable].max():.0f} s), {pieces} seed(s) of {length / speed:.0f} s at "
          f"dt = {pilot.dt * 1e3:g} ms")
    print(f"  time simulation: {statistics.median(baseline):7.2f} s; achieved standard error "
          f"on a_w: median {100 * np.median(rel):.2f} %, max {100 * rel.max():.2f} %")
    for name in ("a_w", "travel", "tyre_load"):
        gap = np.abs(np.ravel(getattr(estimate, name)) / np.ravel(getattr(exact, name)) - 1)
        print(f"  |simulated / exact - 1| of {name:9s}: median {100 * np.median(gap[stable]):.2f}"
              f" %, max {100 * gap[stable].max():.2f} %")
    print(f"  exact stationary_response: {statistics.median(ours) * 1e3:7.2f} ms -> {ratio:.0f} x "
          f"faster ({low:.0f}-{high:.0f} over the rounds)")
    return ratio


def sampled_control_benchmark(model, rng, rounds=5, per_round=2):
    """Item 3 of the module docstring; returns the median speed-up."""
    from scipy.integrate import solve_ivp

    from suspension_helpers import actuators

    road = sh.quarter_car_road() if model == "quarter" else sh.full_car_road()
    n_c = 1 if model == "quarter" else 4
    gains = {g: rng.uniform(LOWER[g], [20000, 20000, 5000][i], (100, n_c))
             for i, g in enumerate(("kp", "ki", "kd"))}
    car = sh.models.quarter_car() if model == "quarter" else sh.models.full_car()
    limit = actuators.paper_force_limits(model)
    actuator = actuators.Actuator(force_limit=limit, sample_time=0.002)
    travel = [f"travel_{c}" for c in car.corners]
    # the continuous law for solve_ivp: x' = A x + B_road v(t) + B_force sat(F(x, I)), I' = s
    A, B = car.A[0], car.B[0]
    S = np.stack([car.outputs[name][0][0] for name in travel])          # travel rows (c, n)
    Sdot = S @ A
    cap = np.broadcast_to(np.asarray(limit, dtype=float).ravel(), (n_c,))
    t, v = road.t, road.z_dot

    def solve(i):
        kp, ki, kd = (gains[g][i] for g in ("kp", "ki", "kd"))
        n = A.shape[0]

        def rhs(time_, y):
            x, integral = y[:n], y[n:]
            force = np.clip(-(kp * (S @ x) + ki * integral + kd * (Sdot @ x)), -cap, cap)
            road_velocity = np.array([np.interp(time_, t, v[w]) for w in range(n_c)])
            return np.concatenate([A @ x + B[:, :n_c] @ road_velocity + B[:, n_c:] @ force, S @ x])

        sol = solve_ivp(rhs, (t[0], t[-1]), np.zeros(n + n_c), rtol=1e-6, t_eval=t)
        return (S @ sol.y[:n])

    ours, baseline, error = [], [], 0.0
    for _ in range(rounds):
        picked = rng.choice(100, per_round, replace=False)
        started = time.perf_counter()
        reference = [solve(i) for i in picked]
        baseline.append((time.perf_counter() - started) / per_round * 100)
        started = time.perf_counter()
        result = actuators.simulate_sampled(car, road, actuators.PIDController(**gains), actuator,
                                            outputs=travel)
        ours.append(time.perf_counter() - started)
        for i, ref in zip(picked, reference):
            got = np.stack([result[name][i] for name in travel])
            error = max(error, float(np.abs(got - ref).max() / np.abs(ref).max()))
    ratio, low, high = paired(ours, baseline)
    print(f"sampled control, {model} car: 100 PID designs, {road.t.size} samples, force limit "
          f"{np.ravel(limit).tolist()} N, 2 ms controller")
    print(f"  solve_ivp loop (RK45, rtol 1e-6; {rounds} rounds of {per_round}, scaled to 100): "
          f"median {statistics.median(baseline):7.2f} s")
    print(f"  simulate_sampled: {statistics.median(ours):.3f} s -> {ratio:5.1f} x faster "
          f"({low:.1f}-{high:.1f} over the rounds; floor {20 if model == 'quarter' else 10} x)")
    print(f"  max |travel, sampled - continuous| / peak: {error:.2e} (the held force's lag)")
    return ratio


def main():
    rng = np.random.default_rng(12345)
    print(__doc__.split("\n\n")[0] + "\n")
    ratios = {}
    for model in ("quarter", "full"):
        ratios[f"simulation {model}"] = simulation_benchmark(model, rng)
    print()
    for model in ("quarter", "full"):
        ratios[f"fresh process {model}"] = fresh_process_benchmark(model)
    print()
    for model in ("quarter", "full"):
        ratios[f"ga {model}"] = ga_benchmark(model, rng)
    print()
    for model in ("quarter", "full"):
        ratios[f"sampled control {model}"] = sampled_control_benchmark(model, rng)
    print("\nsummary (median over the rounds of the speed-up over the per-design lsim loop, "
          "or solve_ivp loop for the sampled control):")
    for name, value in ratios.items():
        if isinstance(value, dict):
            text = ", ".join(f"{k} {v:.3f}" if k.startswith("rms") else f"{k} {v:.1f} x"
                             for k, v in value.items())
        else:
            text = f"{value:.1f} x"
        print(f"  {name:20s} {text}")
    print()
    explorer_benchmark(rng)
    print()
    random_road_benchmark(rng)
    print()
    study_time_breakdown()


def explorer_benchmark(rng, moves: int = 20):
    """Notebook 10's explorer (issue 13: under 100 ms a change for the quarter car): one slider
    move = model, simulation and drawing, for random moves of Kp and Cs; beside it the same
    figure drawn in full each time (``savefig``, what an update costs without the kept axes),
    measured in the same run."""
    import io

    import matplotlib

    matplotlib.use("Agg")
    from suspension_helpers import explorer

    live = explorer.QuarterCarExplorer()
    quick, full = [], []
    for _ in range(moves):
        change = {"kp": float(rng.uniform(5000, 30000)), "cs": float(rng.uniform(800, 1500))}
        quick.append(live.update(**change))
        started = time.perf_counter()
        live.figure.savefig(io.BytesIO(), format="png", dpi=live.figure.dpi)
        full.append(time.perf_counter() - started + quick[-1])
    quick, full = np.median(quick) * 1e3, np.median(full) * 1e3
    print(f"explorer: one slider move {quick:.0f} ms (median of {moves}; floor 100 ms), "
          f"with a full redraw {full:.0f} ms: {full / quick:.1f}x")
    live.update(road="C", road_speed=20.0)          # 20 s of an ISO 8608 road and its exact a_w
    random = [live.update(kp=float(rng.uniform(5000, 30000)), cs=float(rng.uniform(800, 1500)))
              for _ in range(moves)]
    print(f"explorer on ISO 8608 class C at 20 m/s: one slider move {np.median(random) * 1e3:.0f} ms "
          f"(median of {moves}; floor 100 ms)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--fresh-round"]:      # one round of fresh_process_benchmark
        print(json.dumps(fresh_round(sys.argv[2], int(sys.argv[3]))))
    else:
        main()
