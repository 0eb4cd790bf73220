"""Run the study: execute the numbered notebooks and collect their reports.

    python -m suspension_helpers.study [-n NOTEBOOK ...] [-p NAME VALUE ...]
        [-f params.yaml] [-o OUTPUT_DIR] [-j N] [--update-references] [--no-html] [-q]

Each ``notebooks/NN_name.ipynb`` is executed with papermill into
``<name>.ipynb`` and rendered to ``<name>.html`` (full) and
``<name>_review.html`` (no code cells). Both reports open offline (the
require.js and MathJax tags nbconvert loads from a CDN are removed) and start
with a link back to ``../index.html`` and a line naming the notebook, its
status and its finish time. ``OUTPUT_DIR/index.html`` links them all with
each notebook's status, finish time, run time, headline results, headline
finding (the first of results.json's ``"findings"``) and how many of the
paper's claims it reproduced (results.json's ``"claims"``: "2 of 3 reproduced
(1 partly)"). A failing notebook is reported and the others still run; the
exit status is non-zero if any failed. ``--list`` shows the selected
notebooks' parameters with default, type and allowed values.

``-j N`` runs up to N notebooks at a time (default: the number of cores), each
in one of N single-thread dask worker processes (a ``distributed.LocalCluster``,
see :mod:`suspension_helpers.engine`), whose notebook kernels are their own
processes; ``-j 1``, or a single notebook, runs them one after the other in this
process, without dask. The outputs are the same either way: the same folders
and reports, the summary table in notebook order, the same study_runs.json and
index.html. A notebook given ``designs_from="study"`` (07) reads the others'
results, so it starts only when every other selected notebook has finished.

The notebooks and their parameters are :mod:`suspension_helpers.notebook_parameters`
(unknown names, wrong types and out-of-range values are refused there, before anything runs);
one notebook's run, its folder and its reports are :mod:`suspension_helpers.notebook_run`;
``--update-references`` is :mod:`suspension_helpers.references`.

Ctrl-C stops the study: ``study_runs.json`` and ``index.html``
are written for the notebooks that finished and the interrupted one (failed,
error "interrupted", its partial notebook in its folder), then the exit
status is 130. With ``-j N`` every running notebook is interrupted so (the
workers ignore SIGINT; the runner asks each to stop its notebook, see
:class:`suspension_helpers.engine._Stop`), and the notebooks that had not started are not run.
"""

from __future__ import annotations

import argparse
import contextlib
import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import yaml

from suspension_helpers import engine
from suspension_helpers.engine import INTERRUPTED, count_argument, default_jobs, utc_now
from suspension_helpers.notebook_parameters import (REPO_ROOT, Notebook, StudyError, discover_notebooks,
                                                    list_notebooks, load_parameter_file, parse_value,
                                                    resolve_parameters, select_notebooks, yaml_problem)
from suspension_helpers.notebook_run import (DASK_SCRATCH, NotebookRun, kernel_python_warning, output_lock,
                                             prepare_output_root, remove_leftovers, run_notebook,
                                             run_notebook_in_worker, runner_environment)
from suspension_helpers.references import update_references
from suspension_helpers.study_pages import mark_unfinished, read_manifest, write_index


def run_study(
    notebooks: Sequence[str] | None = None,
    overrides: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None = None,
    output_dir: Path | str | None = None,
    html: bool = True,
    quiet: bool = False,
    notebook_dir: Path | str | None = None,
    jobs: int = 1,
) -> list[NotebookRun]:
    """Run the selected notebooks (default: all) and write ``output_dir/index.html``.

    Raises StudyError, before running anything, for an unknown notebook, a
    parameter that no selected notebook accepts, an unreadable notebook, an
    output folder that cannot be written or a *jobs* that is not a positive int.
    A failing notebook does not raise: it is returned with ``status == "failed"``.
    On Ctrl-C the index is written for the notebooks that finished and the
    interrupted ones, then KeyboardInterrupt is raised. ``jobs > 1`` runs up to
    that many notebooks at a time on a dask LocalCluster (see the module
    docstring); the runs are returned in notebook order either way.
    """
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise StudyError(f"jobs (-j) must be a whole number of notebooks at a time, at least 1; got {jobs!r}")
    available = discover_notebooks(notebook_dir)
    folder = Path(notebook_dir) if notebook_dir is not None else REPO_ROOT / "notebooks"
    if not available:
        raise StudyError(f"no notebooks named NN_name.ipynb in {folder}")
    selected = select_notebooks(available, notebooks)
    parameters = resolve_parameters(selected, available, overrides)
    output_root = Path(output_dir).resolve() if output_dir is not None else REPO_ROOT / "output"
    prepare_output_root(output_root)
    with output_lock(output_root):
        remove_leftovers(output_root)
        mark_unfinished(output_root, [nb.name for nb in selected])
        return _run_selected(selected, parameters, output_root, html, quiet, jobs)


def _run_selected(selected, parameters, output_root: Path, html: bool, quiet: bool,
                  jobs: int) -> list[NotebookRun]:
    """:func:`run_study`'s runs, under its lock; the index is written however they end (a
    kill aside), and the notebooks that did not run lose their "unfinished" mark."""
    def not_run(runs):
        return [nb.name for nb in selected if nb.name not in {r.name for r in runs}]

    warning = kernel_python_warning()
    if warning:
        print(warning, file=sys.stderr)

    runs: list[NotebookRun] = []
    total = len(selected)
    started = time.perf_counter()
    if jobs > 1 and total > 1:
        try:
            _run_parallel(selected, parameters, output_root, html, quiet, jobs, runs)
        finally:
            order = {nb.name: i for i, nb in enumerate(selected)}
            runs.sort(key=lambda run: order[run.name])
            write_index(output_root, runs, time.perf_counter() - started, not_run(runs))
        return runs
    try:
        for i, nb in enumerate(selected, start=1):
            label = f"[{i}/{total}] {nb.name}"
            if not quiet:
                extra = " ".join(f"{k}={v!r}" for k, v in parameters[nb.name].items())
                print(f"{label} ...{' ' + extra if extra else ''}", flush=True)
            run = run_notebook(nb, parameters[nb.name], output_root, html=html, quiet=quiet)
            runs.append(run)
            _report_finished(label, run, quiet)
            if run.interrupted:
                raise KeyboardInterrupt
    finally:
        write_index(output_root, runs, time.perf_counter() - started, not_run(runs))
    return runs


# a notebook given this parameter value reads the other notebooks' results (07_designs_compared)
READS_THE_STUDY = ("designs_from", "study")


def _report_finished(label: str, run: NotebookRun, quiet: bool) -> None:
    """The line printed when a notebook has finished (always, if it failed)."""
    if run.ok:
        if not quiet:
            print(f"{label} ok in {run.seconds:.1f} s", flush=True)
    else:
        where = f" in {run.cell}" if run.cell else ""
        print(f"{label} FAILED after {run.seconds:.1f} s{where}: {run.error}", flush=True)
        if "html" in run.paths:
            print(f"    traceback: {run.paths['html']}", flush=True)


def _run_parallel(selected: Sequence[Notebook], parameters: Mapping[str, Mapping[str, Any]],
                  output_root: Path, html: bool, quiet: bool, jobs: int,
                  runs: list[NotebookRun]) -> None:
    """Run *selected* on a LocalCluster of up to *jobs* single-thread worker processes,
    appending each finished run to *runs*. The notebooks that read the study's results
    (:data:`READS_THE_STUDY`) start after all the others have finished. On Ctrl-C, or a
    notebook interrupted in its worker, every running notebook is stopped (its run is
    recorded as interrupted), the others do not start, and KeyboardInterrupt is raised."""
    key, value = READS_THE_STUDY
    later = [nb for nb in selected if parameters[nb.name].get(key) == value]
    phases = [phase for phase in ([nb for nb in selected if nb not in later], later) if phase]
    total = len(selected)
    workers = min(jobs, max(len(phase) for phase in phases))
    if not quiet:
        print(f"running {total} notebooks, up to {workers} at a time (-j {jobs})", flush=True)

    environment = runner_environment()

    def finished(nb: Notebook, run: Any) -> bool:
        if isinstance(run, engine.Lost):  # its worker died, or the task failed outside run_notebook
            run = NotebookRun(nb.name, "failed", 0.0, error=run.error,
                              parameters=dict(parameters[nb.name]), finished=utc_now())
        runs.append(run)
        _report_finished(f"[{len(runs)}/{total}] {nb.name}", run, quiet)
        return run.interrupted  # stops the study, as in the serial runner

    # the workers' scratch folders in the output folder, not dask's /tmp/dask-scratch-space:
    # removed when the run ends, and by the next run (remove_leftovers) if this one is killed
    with engine.local_client(workers, scratch=output_root / DASK_SCRATCH) as client:
        for phase in phases:
            calls = [(nb, run_notebook_in_worker, (nb, dict(parameters[nb.name]), output_root, html,
                                                   environment)) for nb in phase]
            engine.run_calls(client, calls, finished)


# command line
# --------------------------------------------------------------------------
def _print_summary(runs: Sequence[NotebookRun]) -> None:
    width = max([len("notebook"), *(len(r.name) for r in runs)])
    print()
    print(f"{'notebook':<{width}}  {'status':<6}  {'seconds':>8}")
    for r in runs:
        print(f"{r.name:<{width}}  {r.status:<6}  {r.seconds:>8.1f}")
    failed = sum(not r.ok for r in runs)
    print(f"{len(runs) - failed} ok, {failed} failed, {sum(r.seconds for r in runs):.1f} s in notebooks")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m suspension_helpers.study",
        description="Execute the study notebooks with papermill and collect HTML reports.",
    )
    parser.add_argument(
        "-n", "--notebook", action="append", metavar="NOTEBOOK",
        help="run only this notebook, by number (01) or name (03_ga_cb_quarter_car); repeatable",
    )
    parser.add_argument(
        "-p", "--parameter", action="append", nargs=2, metavar=("NAME", "VALUE"),
        help="override a parameter (value read as YAML: 7, 1e4, 0.08, lqr); repeatable",
    )
    parser.add_argument(
        "-f", "--parameters-file", type=Path, metavar="PARAMS.yaml",
        help="YAML mapping of overrides, optionally with sections keyed by notebook name",
    )
    parser.add_argument(
        "-o", "--output-dir", type=Path, metavar="OUTPUT_DIR",
        help="where executed notebooks and reports go (default: output/ in the repo root)",
    )
    parser.add_argument(
        "--update-references", action="store_true",
        help="after a fully successful run at default parameters, copy results.json to "
        "data/reference/<name>.json and PNGs to figures/<name>/",
    )
    parser.add_argument(
        "--notebook-dir", type=Path, metavar="DIR",
        help="folder holding the NN_name.ipynb notebooks (default: notebooks/ in the repo root)",
    )
    parser.add_argument(
        "-j", "--jobs", type=count_argument("notebooks at a time"), default=None, metavar="N",
        help=f"run up to N notebooks at a time, in single-thread dask worker processes "
        f"(default: the number of cores, {default_jobs()}); -j 1 runs them one by one in this process",
    )
    parser.add_argument("--no-html", action="store_true", help="skip the HTML reports")
    parser.add_argument("-q", "--quiet", action="store_true", help="no progress bars")
    parser.add_argument(
        "--list", action="store_true",
        help="list the notebooks (those of -n, default all) and their parameters with default, "
        "type and allowed values; run nothing"
    )
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    index = (Path(args.output_dir).resolve() if args.output_dir else REPO_ROOT / "output") / "index.html"
    began = utc_now()     # the runs that finish after it are this command's
    try:
        if args.list:
            print(list_notebooks(select_notebooks(discover_notebooks(args.notebook_dir), args.notebook)))
            return 0
        layers: list[Mapping[str, Any]] = []
        if args.parameters_file is not None:
            layers.append(load_parameter_file(args.parameters_file))
        if args.parameter:
            command_line = {}
            for name, text in args.parameter:
                try:
                    command_line[name] = parse_value(text)
                except yaml.YAMLError as exc:
                    raise StudyError(f"-p {name} {text}: not a YAML value: {yaml_problem(exc)}") from None
            layers.append(command_line)
        if args.update_references and layers:
            raise StudyError(
                "--update-references needs a run at default parameters; drop -p/-f "
                "(references are changed only on purpose)"
            )
        passes = [args.notebook]
        if args.update_references:
            # the notebooks that read the others' committed results (designs_from) run after
            # those results are the new references, so that one `make references` is consistent
            selected = select_notebooks(discover_notebooks(args.notebook_dir), args.notebook)
            readers = [nb.name for nb in selected if READS_THE_STUDY[0] in nb.parameters]
            passes = [p for p in ([nb.name for nb in selected if nb.name not in readers], readers) if p]
        runs, changes = [], []
        with contextlib.ExitStack() as held:
            if args.update_references:      # one lock over both passes and the copies
                prepare_output_root(index.parent)
                held.enter_context(output_lock(index.parent))
            for chosen in passes:
                done = run_study(
                    notebooks=chosen,
                    overrides=layers,
                    output_dir=args.output_dir,
                    html=not args.no_html,
                    quiet=args.quiet,
                    notebook_dir=args.notebook_dir,
                    jobs=args.jobs if args.jobs is not None else default_jobs(),
                )
                runs += done
                if args.update_references and all(r.ok for r in done):
                    try:
                        changes += update_references(done)
                    except StudyError as exc:                  # a run's files, not a user error
                        print(f"error: {exc}", file=sys.stderr)
                        return 1
                elif args.update_references:
                    break
    except StudyError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        if index.is_file():
            # the records written since this command began, the interrupted ones aside (a run
            # holds the folder's lock while it writes them, so they are this command's)
            finished = sum(rec.get("finished", "") >= began and rec.get("error") != INTERRUPTED
                           for rec in read_manifest(index.parent).values() if "status" in rec)
            print(f"interrupted: study stopped; {finished} notebook{'s' if finished != 1 else ''} "
                  f"of this run finished; every notebook's last run is in {index}", file=sys.stderr)
        else:
            print("interrupted: study stopped before any notebook finished", file=sys.stderr)
        return 130

    _print_summary(runs)
    print(f"index: {index}")
    failed = [r for r in runs if not r.ok]
    if failed:
        if args.update_references:
            print("references not updated: not every notebook succeeded.", file=sys.stderr)
        return 1
    if args.update_references:
        print("references:" if changes else "references unchanged.")
        for change in changes:
            print(f"  {change}")
    return 0


if __name__ == "__main__":
    # run the imported module, not this __main__ copy: dask pickles its functions by
    # reference, which the worker processes import
    from suspension_helpers import study as _module

    sys.exit(_module.main())
