"""Benchmarks of the dask engine (suspension_helpers.sweep), each a ratio against a baseline
measured in the same run. Nothing here asserts a wall-clock time.

1. Sweep: 16 GA points on ``qc_cb`` at the paper's size (population 100 x 50 generations, about
   1 s each; 8 seeds x 2 road speeds, the default road) on a LocalCluster of two single-thread worker processes, against
   the same points solved one after the other in this process. Printed per round: the
   serial time; the cluster's start-up (LocalCluster, then one small point on each worker so
   that its imports and first call are paid, as this process has paid its own); the parallel
   compute (``engine.run_calls`` of the 16 points, each stored as run_sweep stores it); a whole
   ``run_sweep`` of the same spec into a fresh folder (spec checks, compute, results.csv and
   summary.html) on the started cluster; and the ratios serial / compute, serial / run_sweep
   and serial / (start-up + run_sweep), with the fraction of the last lost to start-up.
   Floor: serial / compute >= 1.7 on two idle cores. Also timed, as the machine's own
   ceiling at that moment: the same 16 points in two plain processes (a multiprocessing pool,
   started and warmed beforehand, 8 points each), and compute / that (the engine's cost).
2. Study: ``python -m suspension_helpers.study -j 2`` against ``-j 1`` on notebooks 01-07
   (HTML reports included), each in a new process into its own temporary folder; once (it
   takes minutes). ``--only sweep`` / ``--only study`` runs one of them.

Both use the machine's two cores: run it on an idle machine.
"""
from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")   # as bench/run_benchmarks.py; workers inherit it
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MPLBACKEND", "Agg")

import argparse  # noqa: E402
import multiprocessing  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from suspension_helpers import engine, problems, sweep, sweep_points, sweep_spec  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SPEC = {"problem": "qc_cb", "fixed": {"population_size": 100, "generations": 50},
        "grid": {"seed": list(range(1, 9)), "road_speed": [2.5, 5.0]}}
WARM_UP = {"problem": "qc_cb", "fixed": {"population_size": 30, "generations": 1}, "grid": {"seed": [0, 1]}}
STUDY_NOTEBOOKS = ["01", "02", "03", "04", "05", "06", "07"]


def _warm(target, values, stop=None):
    """One small point (the worker's imports and first call)."""
    return target.solve(values, None, "warm-up", None)["J"]


def _solve_all(points: list[dict]) -> None:
    """Solve the points (values) one after the other (in a pool process: warm it first)."""
    target = problems.PROBLEMS["qc_cb"]
    for values in points:
        target.solve(values, None, "raw", None)


def sweep_round(tmp: Path) -> dict[str, float]:
    parsed = sweep_spec.parse_spec(SPEC)
    target = parsed.target
    code = sweep_points.code_version()
    warm = sweep_spec.parse_spec(WARM_UP).points

    _warm(target, warm[0].values)                      # this process's first call
    start = time.perf_counter()
    for point in parsed.points:
        target.solve(point.values, None, "serial", None)
    serial = time.perf_counter() - start

    values = [p.values for p in parsed.points]
    with multiprocessing.get_context("spawn").Pool(2) as pool:
        pool.map(_solve_all, [[warm[0].values], [warm[1].values]], chunksize=1)
        start = time.perf_counter()
        pool.map(_solve_all, [values[0::2], values[1::2]], chunksize=1)
        raw = time.perf_counter() - start

    start = time.perf_counter()
    with engine.local_client(2, scratch=tmp / ".dask-scratch") as client:
        engine.run_calls(client, [(p, _warm, (target, p.values)) for p in warm], lambda name, result: None)
        started = time.perf_counter() - start

        out = tmp / "calls"
        (out / sweep_points.POINTS_DIR).mkdir(parents=True)
        results = []
        calls = [(p, sweep_points.compute_point, (target, p.values, sweep_points.point_key(target, p.values, code), out, code))
                 for p in parsed.points]
        start = time.perf_counter()
        engine.run_calls(client, calls, lambda name, record: results.append(record))
        compute = time.perf_counter() - start
        assert len(results) == 16 and all(r["status"] == "ok" for r in results), results

        start = time.perf_counter()
        table = sweep.run_sweep(SPEC, tmp / "sweep", client=client, quiet=True)
        whole = time.perf_counter() - start
        assert (table["status"] == "ok").all()
    return {"serial": serial, "two processes": raw, "start-up": started, "compute": compute, "run_sweep": whole}


def bench_sweep(rounds: int) -> None:
    print(f"1. Sweep: 16 points of qc_cb (population 100 x 50 generations), 2 local workers; {rounds} round(s)")
    rows = []
    for i in range(rounds):
        with tempfile.TemporaryDirectory(prefix="sweep-bench-") as tmp:
            t = sweep_round(Path(tmp))
        row = {
            **t,
            "serial/two processes": t["serial"] / t["two processes"],
            "compute/two processes": t["compute"] / t["two processes"],
            "serial/compute": t["serial"] / t["compute"],
            "serial/run_sweep": t["serial"] / t["run_sweep"],
            "serial/(start-up+run_sweep)": t["serial"] / (t["start-up"] + t["run_sweep"]),
            "start-up share": t["start-up"] / (t["start-up"] + t["run_sweep"]),
        }
        rows.append(row)
        print(f"   round {i + 1}: serial {t['serial']:.2f} s, two processes {t['two processes']:.2f} s "
              f"({row['serial/two processes']:.2f}x), start-up {t['start-up']:.2f} s, "
              f"compute {t['compute']:.2f} s, run_sweep {t['run_sweep']:.2f} s; "
              f"serial/compute {row['serial/compute']:.2f}x (compute/two processes "
              f"{row['compute/two processes']:.2f}), serial/run_sweep {row['serial/run_sweep']:.2f}x, "
              f"serial/(start-up + run_sweep) {row['serial/(start-up+run_sweep)']:.2f}x, "
              f"start-up {100 * row['start-up share']:.0f} % of that", flush=True)
    if rounds > 1:
        for key in ("serial/two processes", "serial/compute", "compute/two processes", "serial/run_sweep",
                    "serial/(start-up+run_sweep)"):
            values = [r[key] for r in rows]
            print(f"   median {key}: {statistics.median(values):.2f}x (range {min(values):.2f}-{max(values):.2f})")
    print("   floor: serial/compute >= 1.7x on two idle cores")


def bench_study() -> None:
    print(f"2. Study: notebooks {', '.join(STUDY_NOTEBOOKS)} with -j 2 against -j 1 (once)")
    times = {}
    for jobs in (1, 2):
        with tempfile.TemporaryDirectory(prefix=f"study-j{jobs}-") as tmp:
            command = [sys.executable, "-m", "suspension_helpers.study", "-q", "-j", str(jobs), "-o", tmp]
            for number in STUDY_NOTEBOOKS:
                command += ["-n", number]
            start = time.perf_counter()
            done = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
            times[jobs] = time.perf_counter() - start
            status = "ok" if done.returncode == 0 else f"exit status {done.returncode}: {done.stderr.strip()[-300:]}"
            print(f"   -j {jobs}: {times[jobs]:.1f} s ({status})", flush=True)
    print(f"   -j 1 / -j 2: {times[1] / times[2]:.2f}x")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--only", choices=("sweep", "study"), help="run one of the two benchmarks")
    parser.add_argument("--rounds", type=int, default=3, help="rounds of the sweep benchmark (default 3)")
    args = parser.parse_args()
    if args.only in (None, "sweep"):
        bench_sweep(args.rounds)
    if args.only in (None, "study"):
        bench_study()


if __name__ == "__main__":
    main()
