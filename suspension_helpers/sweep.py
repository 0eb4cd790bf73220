"""Parameter sweeps on dask.distributed: GA problems or notebooks over a grid or a list of points.

    python -m suspension_helpers.sweep SPEC.yaml [-o OUTPUT_DIR] [-j WORKERS]
        [--scheduler ADDRESS] [--connect-timeout S] [--no-html] [-q] [--dry-run]
    python -m suspension_helpers.sweep --list-problems

In Python: ``run_sweep(spec, output_dir, ...)`` returns the results as a pandas DataFrame,
one row per point. A spec (a YAML file, or the same as a mapping) names what each point
computes, then the points::

    problem: qc_cb            # a GA problem of PROBLEMS (--list-problems; qc_random and
                              # fc_random: on an ISO 8608 road_class at random_speed) ...
    # notebook: 03            # ... or a notebook, by number or name: one papermill run a point
    fixed:                    # the same for every point
      population_size: 30
      generations: 10
    grid:                     # the cartesian product of these lists ...
      seed: [1, 2, 3, 4]
      road_speed: [2.5, 5.0]
    points:                   # ... and/or a list of points (with a grid: each at every grid point)
      - {vehicle: {}}
      - {vehicle: {ms: 300.0}}

Parameter names are the notebooks' (``road_speed``, ``population_size``, ``vehicle``, ...),
and every point is checked before anything runs the way the notebooks check theirs
(:func:`suspension_helpers.inputs.check_parameters`, then the objective's constructor; a
notebook's parameters against its parameters cell as the study runner does): an unknown
problem, notebook or parameter, an empty grid, a value out of range or of the wrong type, or
a point given twice is a :class:`SweepError` naming it (exit status 2).

A GA point runs the GA on its problem and evaluates the optimum with
:func:`suspension_helpers.metrics.compare_designs`. Its row: the swept parameters, ``status``
(``ok``, ``failed``, or ``not run`` after a Ctrl-C), ``J``, the headline metrics
(:data:`suspension_helpers.problems.METRICS`), the optimum's variables, the GA's generations, evaluations and stop reason,
``seconds`` (the point's run time in its worker), ``error``, ``cached`` (taken from an earlier
run) and ``key``. A notebook point runs the notebook through the study runner
(:func:`suspension_helpers.notebook_run.run_notebook`) into ``OUTPUT_DIR/runs/<key>/<name>/``; its row
holds its results.json headline and the path of its report.

Resumable. Each finished point is stored as ``OUTPUT_DIR/points/<key>.json``; the key hashes
what the point computes, its parameters (defaults filled in) and the code version
(:func:`code_version`: the package's source files, the vehicle table, numpy's and scipy's
versions; a notebook's own file too). A stored ``ok`` point is never computed again, so
running the same spec again does no work and starts no cluster. A failed point is stored
with its error, reported, and retried on the next run, while the other points go on. A
worker process killed mid-sweep loses no finished point (each is stored as soon as it is
done, by its worker when the output folder is on the worker's file system and by the
client), and dask runs the killed point again on another worker.

Engine: a ``distributed.LocalCluster`` of one single-thread worker process per core (``-j``
to choose), or ``--scheduler ADDRESS`` for a running cluster (an unreachable address is an
error within ``--connect-timeout`` seconds). The local workers keep their temporary folders in
``OUTPUT_DIR/.dask-scratch`` (``engine.local_client``'s *scratch*), removed when the sweep
ends. Workers of a running cluster must have this
package installed at the same code version (a point computed by a worker whose code
differs fails, naming both versions), and notebook sweeps need the output folder on a file
system they share. The engine itself (the cluster, the calls, Ctrl-C) is
:mod:`suspension_helpers.engine`, which the study runner's ``-j`` uses too.

Outputs in OUTPUT_DIR (default ``output/sweeps/<spec name>/``): ``points/``, ``results.csv``
(and ``results.parquet`` if pyarrow is installed), ``summary.html`` (counts, the fixed
parameters, J and the headline metrics against each swept parameter, min/median/max over
the other parameters, every point as a dot, the failed points and the whole table; PNGs
embedded, no scripts) and ``spec.yaml`` (the spec as read).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import pandas as pd
import yaml

from suspension_helpers import notebook_parameters, notebook_run
from suspension_helpers.engine import (CONNECT_TIMEOUT, INTERRUPTED, ClusterError, Lost, check_workers,
                                       count_argument, default_workers, local_client, one_line, remote_client,
                                       run_calls, utc_now)
from suspension_helpers.ga import OPTIMISER_TIME
from suspension_helpers.notebook_parameters import StudyError
from suspension_helpers.problems import PROBLEMS
from suspension_helpers.study_pages import write_text_whole
from suspension_helpers.sweep_pages import summary_html
from suspension_helpers.sweep_points import (POINTS_DIR, code_version, compute_point, git_describe, point_key,
                                             read_point, write_point)
from suspension_helpers.sweep_spec import Point, Sweep, SweepError, describe_point, parse_spec, value_text


# --------------------------------------------------------------------------
# the cluster a sweep runs on (suspension_helpers.engine)
# --------------------------------------------------------------------------
def _check_workers(workers: Any) -> int:
    try:
        return check_workers(workers)
    except ClusterError as exc:
        raise SweepError(str(exc)) from None


@contextlib.contextmanager
def _client_for(workers=None, scheduler=None, client=None, timeout=CONNECT_TIMEOUT, scratch=None):
    """The given client, one of the running scheduler, or one of a new LocalCluster (its
    workers' temporary files in *scratch*); a scheduler that cannot be reached is a
    SweepError (nothing ran)."""
    if client is not None:
        yield client
    elif scheduler:
        try:
            connected = remote_client(scheduler, timeout)
        except ClusterError as exc:
            raise SweepError(str(exc)) from None
        with connected:
            yield connected
    else:
        with local_client(workers, scratch=scratch) as local:
            yield local


# --------------------------------------------------------------------------
# running a sweep
# --------------------------------------------------------------------------
def default_output_dir(spec: Any) -> Path | None:
    """``output/sweeps/<spec file name>/`` in the repository, for a spec given as a file."""
    if isinstance(spec, (str, Path)):
        return notebook_parameters.REPO_ROOT / "output" / "sweeps" / Path(spec).stem
    return None


def _prepare(out_dir: Path) -> None:
    try:
        notebook_run.prepare_output_root(out_dir)
        (out_dir / POINTS_DIR).mkdir(exist_ok=True)
    except StudyError as exc:
        raise SweepError(str(exc)) from None
    except OSError as exc:
        raise SweepError(f"cannot create {out_dir / POINTS_DIR}: {one_line(exc)}") from None


def run_sweep(
    spec: Mapping[str, Any] | str | Path,
    output_dir: Path | str | None = None,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    client=None,
    connect_timeout: float = CONNECT_TIMEOUT,
    html: bool = True,
    quiet: bool = False,
    notebook_dir: Path | str | None = None,
):
    """Run every point of *spec* not stored already and return the table (a DataFrame, one row
    per point in the spec's order); also writes results.csv, summary.html and spec.yaml.

    *output_dir*: default ``output/sweeps/<spec name>/`` for a spec file (needed for a
    mapping). The points run on *client* if given, else on the scheduler at *scheduler*,
    else on a new LocalCluster of *workers* single-thread processes (default: one per core),
    which is started only if some point is to be computed. *html*: render notebook points'
    reports. Raises SweepError before anything runs (see the module docstring); on Ctrl-C the
    finished points are stored, the table and summary are written for them, and
    KeyboardInterrupt is raised.
    """
    sweep = parse_spec(spec, notebook_dir=notebook_dir, html=html)
    if output_dir is None:
        output_dir = default_output_dir(spec)
        if output_dir is None:
            raise SweepError("output_dir is needed for a spec given as a mapping")
    if client is None and not scheduler:
        _check_workers(workers)
    if not (isinstance(connect_timeout, (int, float)) and not isinstance(connect_timeout, bool)
            and 0 < connect_timeout <= 3600):
        raise SweepError(f"connect_timeout must be a number of seconds in (0, 3600]; got {connect_timeout!r}")
    out_dir = Path(output_dir).resolve()
    _prepare(out_dir)

    code = code_version()
    for point in sweep.points:
        point.key = point_key(sweep.target, point.values, code)
    seen: dict[str, Point] = {}
    for point in sweep.points:
        if point.key in seen:
            raise SweepError(f"{sweep.source}: points {seen[point.key].index} and {point.index} are the same "
                             f"({describe_point(point.given, sweep.swept)})")
        seen[point.key] = point

    records: dict[str, dict[str, Any]] = {}
    cached: set[str] = set()
    for point in sweep.points:
        stored = read_point(out_dir / POINTS_DIR / f"{point.key}.json")
        if stored is not None and stored["status"] == "ok":
            records[point.key] = stored
            cached.add(point.key)
    todo = [p for p in sweep.points if p.key not in records]

    interrupted = False
    if todo:
        if client is None and not scheduler:  # no more local workers than points to run
            workers = min(_check_workers(workers), len(todo))
        # a local cluster's scratch in the sweep's folder, not /tmp/dask-scratch-space
        scratch = out_dir / notebook_run.DASK_SCRATCH
        with _client_for(workers, scheduler, client, connect_timeout, scratch) as connected:  # SweepError: nothing ran
            try:
                _compute(sweep, todo, records, out_dir, code, connected, quiet, len(cached),
                         where=_where(workers, scheduler, client))
            except KeyboardInterrupt:
                interrupted = True
    elif not quiet:
        print(f"sweep: all {len(sweep.points)} points are stored in {out_dir / POINTS_DIR}; nothing to run",
              flush=True)
    (out_dir / "spec.yaml").write_text(yaml.safe_dump(_plain(sweep.spec), sort_keys=False), encoding="utf-8")
    table = results_table(sweep, records, cached, out_dir)
    write_outputs(sweep, table, out_dir, code)
    if interrupted:
        raise KeyboardInterrupt
    if not quiet or any(table["status"] != "ok"):
        counts = table["status"].value_counts()
        summary = ", ".join(f"{n} {status}" for status, n in counts.items())
        print(f"{len(table)} points: {summary}; table {out_dir / 'results.csv'}, summary "
              f"{out_dir / 'summary.html'}", flush=True)
    return table


def _plain(value: Any) -> Any:
    """*value* with only YAML's plain types (for spec.yaml)."""
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    return value if value is None or isinstance(value, (bool, int, float, str)) else str(value)


def _where(workers, scheduler, client) -> str:
    if client is not None:
        return "the given cluster"
    return f"the scheduler at {scheduler}" if scheduler else f"{_check_workers(workers)} local workers"


def _compute(sweep: Sweep, todo: list[Point], records: dict, out_dir: Path, code: str, client,
             quiet: bool, n_cached: int, where: str) -> None:
    """Run the points of *todo* on *client*, storing each as it finishes."""
    if not quiet:
        print(f"sweep: {len(sweep.points)} points, {n_cached} stored, {len(todo)} to run on {where}", flush=True)
    git = git_describe()
    done = 0

    def finished(point: Point, record: Any) -> None:
        nonlocal done
        if isinstance(record, Lost):
            status = "interrupted" if record.error == INTERRUPTED else "failed"
            record = {"key": point.key, "target": sweep.target.identity(), "parameters": point.values,
                      "code_version": code, "git": git, "status": status, "error": record.error,
                      "result": {}, "seconds": float("nan"), "finished": utc_now()}
        if record["status"] not in ("ok", "failed"):
            return  # interrupted: not stored, not counted
        path = out_dir / POINTS_DIR / f"{point.key}.json"
        stored = read_point(path)
        if stored is None or stored.get("finished") != record.get("finished"):
            write_point(path, record)
        records[point.key] = record
        OPTIMISER_TIME["seconds_on_workers"] += record.get("optimiser_seconds", 0.0)
        done += 1
        label = f"[{done}/{len(todo)}] {describe_point(point.given, sweep.swept)}"
        if record["status"] == "ok":
            if not quiet:
                score = record["result"].get("J")
                extra = f", J = {score:.6g}" if isinstance(score, (int, float)) else ""
                print(f"{label}: ok in {record['seconds']:.1f} s{extra}", flush=True)
        else:
            print(f"{label}: FAILED: {record['error']}", flush=True)

    calls = [(point, compute_point, (sweep.target, point.values, point.key, out_dir, code, git))
             for point in todo]
    run_calls(client, calls, finished)


# --------------------------------------------------------------------------
# the table and the summary
# --------------------------------------------------------------------------
def results_table(sweep: Sweep, records: Mapping[str, dict], cached: set[str], out_dir: Path):
    """One row per point, in the spec's order (see the module docstring for the columns)."""
    rows = []
    for point in sweep.points:
        row: dict[str, Any] = {}
        for name in sweep.swept:
            value = point.given.get(name, point.values.get(name))
            row[name] = value_text(value) if isinstance(value, (dict, list, tuple)) or value is None else value
        record = records.get(point.key)
        row["status"] = record["status"] if record else "not run"
        result = dict(record.get("result") or {}) if record else {}
        if sweep.target.kind == "notebook":
            for label, value in (result.pop("headline", None) or {}).items():
                column = label if label not in row else f"headline: {label}"
                row[column] = value_text(value) if isinstance(value, (dict, list, tuple)) else value
            row["report"] = result.pop("report", None)
        else:
            optimum = result.pop("optimum", None) or {}
            for name in sweep.target.metrics:
                row[name] = result.pop(name, float("nan"))
            row.update(optimum)
            row.update(result)
        row["seconds"] = record.get("seconds", float("nan")) if record else float("nan")
        row["error"] = record.get("error") if record else None
        row["cached"] = point.key in cached
        row["key"] = point.key
        rows.append(row)
    return pd.DataFrame(rows)


def write_outputs(sweep: Sweep, table, out_dir: Path, code: str) -> None:
    """results.csv, results.parquet (only if pyarrow is installed) and summary.html."""
    table.to_csv(out_dir / "results.csv", index=False)
    if importlib.util.find_spec("pyarrow") is not None:  # pragma: no cover - not installed here
        table.to_parquet(out_dir / "results.parquet", index=False)
    write_text_whole(out_dir / "summary.html", summary_html(sweep, table, code))


# --------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------
def list_problems() -> str:
    """The ``--list-problems`` text: each problem and its parameters with their defaults."""
    lines = []
    for name, problem in PROBLEMS.items():
        lines.append(f"{name}: {problem.description}")
        lines.extend(f"    {k} = {v!r}" for k, v in problem.defaults().items())
    return "\n".join(lines)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m suspension_helpers.sweep",
        description="Run a parameter sweep (GA problems or notebooks) on dask.distributed.",
    )
    parser.add_argument("spec", nargs="?", type=Path, metavar="SPEC.yaml", help="the sweep's spec")
    parser.add_argument("-o", "--output-dir", type=Path, metavar="OUTPUT_DIR",
                        help="where points, results.csv and summary.html go (default: output/sweeps/<spec name>/)")
    parser.add_argument("-j", "--workers", type=count_argument("worker processes"), metavar="N",
                        help=f"local worker processes, one thread each (default: one per core, {default_workers()})")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help="run on the dask scheduler at ADDRESS (tcp://host:8786) instead of a local cluster")
    parser.add_argument("--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="S",
                        help=f"give up reaching --scheduler after S seconds (default {CONNECT_TIMEOUT:g})")
    parser.add_argument("--no-html", action="store_true", help="no HTML reports of notebook points "
                        "(summary.html is always written)")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress lines (failures are still printed)")
    parser.add_argument("--dry-run", action="store_true",
                        help="check the spec and list its points with what is stored; run nothing")
    parser.add_argument("--list-problems", action="store_true", help="list the GA problems and their parameters")
    parser.add_argument("--notebook-dir", type=Path, metavar="DIR", help=argparse.SUPPRESS)
    return parser


def dry_run(spec, output_dir=None, notebook_dir=None) -> str:
    """The ``--dry-run`` text: every point and whether it is stored."""
    sweep = parse_spec(spec, notebook_dir=notebook_dir)
    out_dir = Path(output_dir or default_output_dir(spec)).resolve()
    code = code_version()
    lines = [f"{sweep.target.kind} {sweep.target.name}: {len(sweep.points)} points (code version {code})"]
    for point in sweep.points:
        stored = read_point(out_dir / POINTS_DIR / f"{point_key(sweep.target, point.values, code)}.json")
        state = "stored" if stored and stored["status"] == "ok" else "failed before" if stored else "to run"
        lines.append(f"  {point.index}: {describe_point(point.given, sweep.swept)}  [{state}]")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if args.list_problems:
        print(list_problems())
        return 0
    if args.spec is None:
        print("error: give a SPEC.yaml (or --list-problems)", file=sys.stderr)
        return 2
    if args.scheduler and args.workers:
        print("error: -j sets the workers of a local cluster; a --scheduler has its own", file=sys.stderr)
        return 2
    try:
        if args.dry_run:
            print(dry_run(args.spec, args.output_dir, args.notebook_dir))
            return 0
        table = run_sweep(args.spec, args.output_dir, workers=args.workers, scheduler=args.scheduler,
                          connect_timeout=args.connect_timeout, html=not args.no_html, quiet=args.quiet,
                          notebook_dir=args.notebook_dir)
    except SweepError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        out = (args.output_dir or default_output_dir(args.spec)).resolve()
        print(f"interrupted: sweep stopped; the finished points are stored in {out / POINTS_DIR} "
              "(run the same command again to go on)", file=sys.stderr)
        return 130
    return 0 if (table["status"] == "ok").all() else 1


if __name__ == "__main__":
    # run the imported module, not this __main__ copy: dask pickles its functions by
    # reference, which the worker processes import
    from suspension_helpers import sweep as _module

    sys.exit(_module.main())
