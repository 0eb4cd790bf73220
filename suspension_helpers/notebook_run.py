"""Execute one study notebook with papermill into its own folder, and render its reports.

A notebook's folder always holds exactly one run, its last. The notebook runs
in a fresh temporary folder ``OUTPUT_DIR/.<name>.running-XXXXXXXX/``
(``output_dir`` is that folder's absolute path, so its figures and
results.json land there); when it has finished, ok or failed, that folder
replaces ``OUTPUT_DIR/<name>/`` and the previous run's folder is deleted. A
failed run replaces the folder too (its partial notebook, figures and the
HTML with the traceback), rather than being put beside the last good results:
``index.html`` and ``study_runs.json`` describe the last run of each notebook,
and that is what its folder holds. Before the reports are rendered, mentions
of the temporary folder in the executed notebook (the injected ``output_dir``,
papermill's metadata, paths a cell printed) are rewritten to the final
folder, which is where those files are once the notebook has finished.

:func:`run_notebook` is what the study runner (:mod:`suspension_helpers.study`) calls for each
notebook, in its own process or in a dask worker, and what a notebook sweep point runs.
"""

from __future__ import annotations

import asyncio
import contextlib
import fcntl
import json
import logging
import os
import secrets
import shutil
import sys
import tempfile
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import dask
import distributed  # noqa: F401 - loads distributed's configuration (runner_environment)
import papermill
import zmq
from jupyter_client.kernelspec import KernelSpecManager
from jupyter_client.manager import AsyncKernelManager
from jupyter_core.utils import ensure_event_loop
from papermill.exceptions import PapermillExecutionError
from traitlets.config import Config

from suspension_helpers.engine import INTERRUPTED, MALLOC_ENVIRONMENT, STOP, one_line, utc_now
from suspension_helpers.notebook_outputs import RESULTS_FILE
from suspension_helpers.notebook_parameters import Notebook, StudyError
from suspension_helpers.study_pages import read_manifest, render_html

KERNEL_NAME = "python3"
# The kernel must draw inline (PNG outputs embedded in the notebook and the
# HTML). `make` exports MPLBACKEND=Agg for headless scripts and tests; the
# kernel would inherit it and then show no figures, so the kernel gets the
# (equally headless) inline backend instead.
KERNEL_MPLBACKEND = "module://matplotlib_inline.backend_inline"


@dataclass
class NotebookRun:
    name: str
    status: str  # "ok" or "failed"
    seconds: float
    error: str | None = None  # "ValueError: x must be positive"
    cell: str | None = None  # where it failed: 'In [3]: raise ValueError(...)'
    parameters: dict[str, Any] = field(default_factory=dict)  # overrides passed (not output_dir)
    headline: dict[str, Any] | None = None
    # Files of this run (its folder holds nothing else): output_dir, and those
    # that exist of notebook, html, review_html, results and figures (PNGs).
    paths: dict[str, Any] = field(default_factory=dict)
    finished: str | None = None  # UTC ISO time at which this notebook finished

    @property
    def ok(self) -> bool:
        return self.status == "ok"

    @property
    def interrupted(self) -> bool:
        """Stopped by Ctrl-C (KeyboardInterrupt) in the runner."""
        return self.error == INTERRUPTED


# --------------------------------------------------------------------------
# execution and reports
# --------------------------------------------------------------------------
@contextlib.contextmanager
def environment_variables(values: Mapping[str, str | None]):
    """Set (or, for None, unset) these variables of ``os.environ`` for the block; a worker
    runs one task at a time, so nothing else sees them."""
    saved = {name: os.environ.get(name) for name in values}
    try:
        _set_environment(values)
        yield
    finally:
        _set_environment(saved)


def _set_environment(values: Mapping[str, str | None]) -> None:
    for name, value in values.items():
        if value is None:
            os.environ.pop(name, None)
        else:
            os.environ[name] = value


def _kernel_environment():
    """The kernels' matplotlib backend and malloc setting (``engine.MALLOC_ENVIRONMENT``,
    unless this process has its own), for the block that starts them."""
    malloc = {name: os.environ.get(name, value) for name, value in MALLOC_ENVIRONMENT.items()}
    return environment_variables({"MPLBACKEND": KERNEL_MPLBACKEND, **malloc})


def kernel_python_warning() -> str | None:
    """A message if the ``python3`` kernel would not run this interpreter."""
    try:
        argv = KernelSpecManager().get_kernel_spec(KERNEL_NAME).argv
    except Exception as exc:  # noqa: BLE001 - reported, then papermill reports properly
        return f"cannot find the {KERNEL_NAME!r} kernel: {exc}"
    if not argv:
        return f"the {KERNEL_NAME!r} kernel spec has an empty argv"
    exe = argv[0]
    # jupyter_client replaces a bare "python"/"python3"/"python3.X" by sys.executable.
    if exe in {"python", f"python{sys.version_info[0]}", "python{}.{}".format(*sys.version_info[:2])}:
        return None
    if os.path.realpath(shutil.which(exe) or exe) != os.path.realpath(sys.executable):
        return (
            f"warning: the {KERNEL_NAME!r} kernel runs {exe}, not this environment's "
            f"{sys.executable}; notebooks may see other package versions"
        )
    return None


def _engine_options(connection_dir: Path | None = None) -> dict[str, Any]:
    """Extra options for papermill's nbclient engine; the kernel's connection file is written
    in *connection_dir* (the run's folder) rather than jupyter_client's /tmp/tmpXXXX.json, so
    that a killed run leaves it where the next run removes it (:func:`remove_leftovers`).

    The kernel and the runner talk over local TCP; with CurveZMQ available the
    kernel manager provisions keys ("auto"), which encrypts that channel and
    avoids ipykernel's "running over TCP without encryption" warning on every
    notebook. The kernel manager class is the one of :func:`_kernel_manager_class`.
    """
    options: dict[str, Any] = {"kernel_manager_class": _kernel_manager_class(connection_dir)}
    if zmq.has("curve"):
        options["config"] = Config({"KernelManager": {"transport_encryption": "auto"}})
    return options


def _kernel_manager_class(connection_dir: Path | None = None) -> type:
    """nbclient's kernel manager, except that Ctrl-C kills the kernel at once and no
    shutdown interrupts the kernel first.

    On Ctrl-C the KeyboardInterrupt reaches nbclient while a cell runs, and
    nbclient shuts the kernel down in a ``finally``. The usual graceful
    shutdown (interrupt, then a shutdown request) races with the interrupted
    cell's reply, and ipykernel prints a traceback for it. So a shutdown that
    happens while a KeyboardInterrupt unwinds kills the kernel instead; every
    other shutdown stays graceful (the kernel runs its exit handlers).

    jupyter_client sends SIGINT to every kernel it shuts down, to break it out of
    running code. Here a kernel is shut down only once its notebook has stopped
    (finished, failed or killed), so that signal can only land in the handler that
    is still finishing the last reply, and ipykernel then logs "KeyboardInterrupt
    caught in kernel." on the runner's terminal. A shutdown sends no interrupt; a
    kernel that does not answer the shutdown request is still killed after
    jupyter_client's wait.
    """
    class KernelManager(AsyncKernelManager):
        def write_connection_file(self, **kwargs: Any) -> None:
            if connection_dir is not None and not self.connection_file:
                self.connection_file = str(Path(connection_dir) / f"kernel-{secrets.token_hex(4)}.json")
            super().write_connection_file(**kwargs)

        async def shutdown_kernel(self, now: bool = False, restart: bool = False) -> None:
            interrupted = isinstance(sys.exc_info()[1], KeyboardInterrupt)
            await super().shutdown_kernel(now=now or interrupted, restart=restart)

        async def _async_interrupt_kernel(self) -> None:
            if not self.shutting_down:
                await super()._async_interrupt_kernel()

    return KernelManager


def _describe_cell(exc) -> str:
    source = (exc.source or "").strip().splitlines()
    first = source[0] if source else ""
    if len(first) > 80:
        first = first[:77] + "..."
    return f"In [{exc.exec_count}]: {first}" if first else f"In [{exc.exec_count}]"


def _fail(run: NotebookRun, error: str) -> None:
    """Mark *run* failed, keeping an earlier error first."""
    run.status = "failed"
    run.error = f"{run.error}; {error}" if run.error else error


class _RepeatedKernelDeath(logging.Filter):
    """Drops the two log lines a kernel that died (or was shut down by a Ctrl-C) under a
    running cell leaves besides the run's own failure: nbclient's "Kernel died while waiting
    for execute reply." and, when the cell's task was abandoned by the interrupt, asyncio's
    "Task exception was never retrieved" with its DeadKernelError traceback. The run records
    that failure itself ("DeadKernelError: Kernel died", or "interrupted")."""

    def filter(self, record: logging.LogRecord) -> bool:
        message = record.getMessage()
        if message == "Kernel died while waiting for execute reply.":
            return False
        exc = record.exc_info[1] if record.exc_info else None
        return not (message.startswith("Task exception was never retrieved")
                    and type(exc).__name__ == "DeadKernelError")


def _quiet_repeated_kernel_death() -> None:
    """:class:`_RepeatedKernelDeath` on the loggers that write those lines, once a process."""
    for name in ("papermill", "asyncio"):
        logger = logging.getLogger(name)
        if not any(isinstance(f, _RepeatedKernelDeath) for f in logger.filters):
            logger.addFilter(_RepeatedKernelDeath())


def run_notebook(
    notebook: Notebook,
    parameters: Mapping[str, Any],
    output_root: Path,
    html: bool = True,
    quiet: bool = False,
    stop: str | None = None,
) -> NotebookRun:
    """Execute one notebook and render its HTML; its files end up in ``output_root/<name>/``.

    It runs in a fresh temporary folder beside that one, which then replaces
    it (see the module docstring). Nothing is run if ``output_root/<name>`` is
    a file. A Ctrl-C while the notebook runs or its HTML is rendered stops it:
    the run is returned failed with ``error == INTERRUPTED`` (``run.interrupted``),
    and so does :func:`suspension_helpers.engine.request_stop` of the run token *stop* from
    another thread.
    """
    name = notebook.name
    output_root = Path(output_root).resolve()
    final_dir = output_root / name
    run = NotebookRun(name, "ok", 0.0, parameters=dict(parameters))
    _quiet_repeated_kernel_death()
    if final_dir.exists() and not final_dir.is_dir():
        _fail(run, f"{final_dir} is a file, not a folder: the notebook was not run (move the file away)")
        run.finished = utc_now()
        return run
    work_dir = output_root / f".{name}.running-{secrets.token_hex(4)}"
    try:
        work_dir.mkdir()
    except OSError as exc:
        _fail(run, f"cannot create {work_dir}: {one_line(exc)}")
        run.finished = utc_now()
        return run
    executed = work_dir / f"{name}.ipynb"

    start = time.perf_counter()
    try:
        with _kernel_environment(), STOP.interruptible(stop):
            papermill.execute_notebook(
                str(notebook.path),
                str(executed),
                parameters={**parameters, "output_dir": str(work_dir)},
                kernel_name=KERNEL_NAME,
                language="python",
                cwd=str(notebook.path.parent),
                progress_bar=not quiet,
                **_engine_options(work_dir),
            )
    except PapermillExecutionError as exc:
        run.status, run.error, run.cell = "failed", f"{exc.ename}: {exc.evalue}", _describe_cell(exc)
    except Exception as exc:  # noqa: BLE001 - kernel died, timeout, missing kernel, ...
        run.status, run.error = "failed", f"{type(exc).__name__}: {exc}"
    except KeyboardInterrupt:
        run.status, run.error, run.cell = "failed", INTERRUPTED, None
    run.seconds = time.perf_counter() - start
    run.finished = utc_now()  # shown in its reports and in the index

    if executed.is_file():
        _point_to_final_folder(executed, work_dir, final_dir)
        if html and not run.interrupted:
            try:
                with STOP.interruptible(stop):
                    render_html(executed, work_dir, name, notebook.path.parent,
                                finished=run.finished, status=run.status, error=run.error,
                                cell=run.cell, parameters=run.parameters)
            except Exception as exc:  # noqa: BLE001
                _fail(run, f"HTML export failed: {type(exc).__name__}: {exc}")
            except KeyboardInterrupt:
                run.status, run.error, run.cell = "failed", INTERRUPTED, None
    if run.error:
        run.error = run.error.replace(str(work_dir), str(final_dir))

    problem = _replace_folder(work_dir, final_dir)
    if problem:
        _fail(run, problem)
        _collect_outputs(run, work_dir)
    else:
        _collect_outputs(run, final_dir)
    return run


def run_notebook_in_worker(notebook: Notebook, parameters: Mapping[str, Any], output_root: Path, html: bool,
                           environment: Mapping[str, str | None] | None = None,
                           stop: str | None = None) -> NotebookRun:
    """:func:`run_notebook` in a dask worker's task thread (a ``study -j`` notebook, a notebook
    sweep's point): no progress bar, the kernel given the runner's *environment*
    (:func:`runner_environment`), and the thread's event loop closed afterwards
    (:func:`close_thread_event_loop`); *stop*: see ``engine.STOP``."""
    try:
        with environment_variables(environment or {}):
            return run_notebook(notebook, parameters, output_root, html=html, quiet=True, stop=stop)
    finally:
        close_thread_event_loop()


def _point_to_final_folder(executed: Path, work_dir: Path, final_dir: Path) -> None:
    """Rewrite the mentions of *work_dir* in the executed notebook as *final_dir*.

    The notebook ran with ``output_dir`` set to its temporary folder, which
    papermill records (injected-parameters cell, metadata) and cells may
    print; once the notebook has finished, its files are in *final_dir*. The
    paths are inside JSON strings, so their JSON-escaped forms are replaced.
    """
    old = json.dumps(str(work_dir), ensure_ascii=False)[1:-1]
    new = json.dumps(str(final_dir), ensure_ascii=False)[1:-1]
    text = executed.read_text(encoding="utf-8")
    if old in text:
        executed.write_text(text.replace(old, new), encoding="utf-8")


def _replace_folder(new_dir: Path, final_dir: Path) -> str | None:
    """Rename *new_dir* to *final_dir*, deleting the folder that was there.

    Returns None, or what went wrong (then the run stays in *new_dir*).
    """
    previous = final_dir.with_name(f".{final_dir.name}.previous-{secrets.token_hex(4)}")
    if final_dir.exists() and not final_dir.is_dir():  # appeared while the notebook ran
        return f"{final_dir} is a file, not a folder: this run is in {new_dir}"
    try:
        if final_dir.exists():
            final_dir.rename(previous)
        new_dir.rename(final_dir)
    except OSError as exc:
        if previous.exists() and not final_dir.exists():
            previous.rename(final_dir)
        return f"cannot move this run to {final_dir} ({one_line(exc)}): it is in {new_dir}"
    if previous.exists():
        try:
            shutil.rmtree(previous)
        except OSError as exc:
            print(f"warning: cannot delete the previous run {previous}: {one_line(exc)}", file=sys.stderr)
    return None


def _collect_outputs(run: NotebookRun, folder: Path) -> None:
    """Fill ``run.paths`` and ``run.headline`` from *folder*, which holds only this run."""
    run.paths["output_dir"] = folder
    for key, file_name in (
        ("notebook", f"{run.name}.ipynb"),
        ("html", f"{run.name}.html"),
        ("review_html", f"{run.name}_review.html"),
        ("results", RESULTS_FILE),
    ):
        if (folder / file_name).is_file():
            run.paths[key] = folder / file_name
    run.paths["figures"] = sorted(folder.glob("*.png"))
    if "results" in run.paths:
        try:
            headline = json.loads(run.paths["results"].read_text(encoding="utf-8")).get("headline")
            run.headline = headline if isinstance(headline, dict) else None
        except (OSError, ValueError, AttributeError) as exc:
            run.status = "failed"
            run.error = run.error or f"unreadable {RESULTS_FILE}: {exc}"


def prepare_output_root(output_root: Path) -> None:
    """Create OUTPUT_DIR if needed; StudyError if it is a file or cannot be written."""
    if output_root.exists() and not output_root.is_dir():
        raise StudyError(f"output folder {output_root} is a file, not a folder")
    try:
        output_root.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StudyError(f"cannot create output folder {output_root}: {one_line(exc)}") from None
    try:
        probe = tempfile.mkdtemp(prefix=".write-test-", dir=output_root)
    except OSError as exc:
        raise StudyError(f"output folder {output_root} is not writable: {one_line(exc)}") from None
    os.rmdir(probe)


DASK_SCRATCH = ".dask-scratch"   # the workers' temporary folders during a -j run
_HELD: set[Path] = set()   # the output folders this process holds (output_lock is re-entrant)


@contextlib.contextmanager
def output_lock(output_root: Path):
    """Hold *output_root* for one run: a second run into the same folder is refused with a
    StudyError instead of silently replacing the first one's files. An advisory lock
    (``fcntl.flock``) on the folder itself, so it leaves no file behind, and the system
    releases it when the process ends, even by SIGKILL: a killed run never leaves it held."""
    output_root = Path(output_root).resolve()
    if output_root in _HELD:              # main() holds it across its passes already
        yield
        return
    folder = os.open(output_root, os.O_RDONLY)
    try:
        fcntl.flock(folder, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except BlockingIOError:
        os.close(folder)
        raise StudyError(f"output folder {output_root} is in use by another study run; wait "
                         "for it to finish or give another -o") from None
    _HELD.add(output_root)
    try:
        yield
    finally:
        _HELD.discard(output_root)
        os.close(folder)                 # closing releases the lock


def remove_leftovers(output_root: Path) -> list[str]:
    """Remove what a killed run left in *output_root*: its ``.NN_name.running-*`` folders (the
    partial run, with its kernel's connection file), the dask workers' ``.dask-scratch``, a
    ``.NN_name.previous-*`` folder (the
    run before, put back if the kill came between the two renames of :func:`_replace_folder`
    and ``NN_name/`` is missing) and half-written ``.*.writing`` files. A ``.running-*``
    folder that study_runs.json names (a run that could not be moved into place) is kept.
    Called under :func:`output_lock`, so no running study owns them. Returns their names."""
    named = {Path(str(rec.get(key))).parts[0] for rec in read_manifest(output_root).values()
             for key in ("html", "review_html", "results") if rec.get(key)}
    removed = []
    for path in sorted(output_root.glob(".*.previous-*")):
        final = output_root / path.name[1:].split(".previous-")[0]
        if path.is_dir() and not final.exists():
            path.rename(final)
            continue
        shutil.rmtree(path, ignore_errors=True)
        removed.append(path.name)
    for path in sorted(output_root.glob(".*.running-*")):
        if path.name in named:
            continue
        if path.is_dir():
            shutil.rmtree(path, ignore_errors=True)
        else:
            path.unlink(missing_ok=True)
        removed.append(path.name)
    for path in sorted(output_root.glob(".*.writing")):
        path.unlink(missing_ok=True)
        removed.append(path.name)
    if (output_root / DASK_SCRATCH).exists():
        shutil.rmtree(output_root / DASK_SCRATCH, ignore_errors=True)
        removed.append(DASK_SCRATCH)
    return removed


def runner_environment() -> dict[str, str | None]:
    """This process's values (None: unset) of the variables a dask nanny sets in its workers
    (``distributed.nanny.pre-spawn-environ`` and ``environ``: one BLAS thread,
    MALLOC_TRIM_THRESHOLD_, PYTHONHASHSEED), so that a kernel started by a worker runs in
    the environment a kernel started here would: same thread counts, same results."""
    names = {"PYTHONHASHSEED"}
    for key in ("distributed.nanny.pre-spawn-environ", "distributed.nanny.environ"):
        names |= set(dask.config.get(key, default={}) or {})
    return {name: os.environ.get(name) for name in sorted(names)}


def close_thread_event_loop() -> None:
    """Close the asyncio loop that nbclient left set in this thread (a worker's task thread
    is reused; the next notebook gets a new loop), so no loop is left unclosed at exit."""
    loop = ensure_event_loop()
    if loop.is_running():
        return
    # an interrupted run leaves nbclient's polling tasks pending: cancel them first, so that
    # closing the loop does not report each as "destroyed but pending"
    pending = [task for task in asyncio.all_tasks(loop) if not task.done()]
    for task in pending:
        task.cancel()
    with contextlib.suppress(Exception):
        loop.run_until_complete(asyncio.gather(*pending, return_exceptions=True))
    loop.close()
