"""Independent runs on dask.distributed, for the sweeps (:mod:`suspension_helpers.sweep`) and
the study runner's ``-j`` (:mod:`suspension_helpers.study`).

* :func:`local_client`: a LocalCluster of single-thread worker processes (one per core by
  default) that ignore Ctrl-C, with the few settings that differ from dask's
  (:data:`CLUSTER_CONFIG`); :func:`remote_client`: a running scheduler, or a clear error
  within a timeout.
* :func:`run_calls`: each call ``fn(*args, stop=token)`` on the cluster, its result handed back
  in the order they finish. A call whose worker died is run again by dask on another worker;
  one that never returns is a :class:`Lost`. Ctrl-C (or ``on_result`` returning True) asks every
  worker to stop this run's calls (``STOP``): the running ones stop where they allow it,
  the others never start, and what did finish is still handed back.

Nothing here is about suspensions: a call is any picklable function.
"""
from __future__ import annotations

import argparse
import contextlib
import dataclasses
import datetime
import logging
import os
import secrets
import shutil
import signal
import threading
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import dask
from distributed import Client, KilledWorker, LocalCluster, as_completed
from distributed.diagnostics.plugin import WorkerPlugin

INTERRUPTED = "interrupted"  # the error of a run a Ctrl-C (or request_stop) stopped

CONNECT_TIMEOUT = 5.0   # s: how long to try to reach a running scheduler
STOP_WAIT = 60.0        # s: how long a Ctrl-C waits for the running calls to stop
NOT_STARTED = "suspension_helpers.engine: not started"          # a stopped call that never ran
STOPPED = "suspension_helpers.engine: stopped outside its work"  # a stop that hit a call's edges


def one_line(exc: BaseException) -> str:
    """A short one-line description of *exc* for an error message."""
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


def utc_now() -> str:
    """The time now, UTC, to the second (ISO 8601): when a run or a sweep point finished."""
    return datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")


def default_jobs() -> int:
    """The number of cores this process may use (the default of ``-j``)."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


def count_argument(what: str) -> Callable[[str], int]:
    """An argparse ``type`` for ``-j N``: a whole number of *what* ("worker processes"), at
    least 1 (the study runner's and the sweep's)."""
    def count(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            value = 0
        if value < 1:
            raise argparse.ArgumentTypeError(f"must be a whole number of {what}, at least 1; got {text!r}")
        return value
    return count


class _Stop:
    """Lets another thread stop this process's running notebook (or sweep point), as Ctrl-C
    stops the serial runner: with a KeyboardInterrupt raised in the thread that runs it.

    A dask worker runs a notebook in a task thread, while ``Client.run`` calls reach its main
    thread; the worker processes ignore SIGINT (a Ctrl-C in the terminal reaches the whole
    process group), and the runner calls :func:`request_stop` on every worker instead. Work
    is stopped by run token: code inside ``interruptible(token)`` gets the KeyboardInterrupt
    (once), and work of a stopped token that has not started yet does not start. A token of
    None is never stopped (the serial runner).
    """

    def __init__(self):
        self._lock = threading.Lock()
        self._stopped: set[str] = set()
        self._running: dict[int, str] = {}  # thread id -> token, inside interruptible()

    def stopped(self, token: str | None) -> bool:
        with self._lock:
            return token is not None and token in self._stopped

    @contextlib.contextmanager
    def interruptible(self, token: str | None):
        """A block that :meth:`request` may interrupt; raises KeyboardInterrupt at once if
        *token* was stopped already."""
        if token is None:
            yield
            return
        thread = threading.get_ident()
        with self._lock:
            if token in self._stopped:
                raise KeyboardInterrupt
            self._running[thread] = token
        try:
            yield
        finally:
            with self._lock:
                self._running.pop(thread, None)

    def request(self, token: str) -> int:
        """Stop the work of *token*: a KeyboardInterrupt in each thread running it (it arrives
        at the thread's next Python instruction); returns how many were running."""
        # No library stops a thread: papermill runs a notebook in the calling thread and can
        # be neither cancelled nor interrupted from outside it, so the KeyboardInterrupt is
        # raised in that thread through CPython's PyThreadState_SetAsyncExc.
        import ctypes

        with self._lock:  # held: a thread leaving its block gets it in that block's finally
            self._stopped.add(token)
            threads = [t for t, tok in self._running.items() if tok == token]
            for t in threads:
                del self._running[t]  # one interrupt each
                ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(t), ctypes.py_object(KeyboardInterrupt))
        return len(threads)


STOP = _Stop()


def request_stop(token: str) -> int:
    """Stop this process's work of run *token* (:class:`_Stop`); for ``Client.run``."""
    return STOP.request(token)


class ClusterError(Exception):
    """A worker count or a scheduler address that cannot be used: nothing was run."""


def default_workers() -> int:
    """One worker per core this process may use."""
    return default_jobs()


def check_workers(workers: Any) -> int:
    """The number of local worker processes (None: :func:`default_workers`), or ClusterError."""
    if workers is None:
        return default_workers()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ClusterError(f"workers (-j) must be a whole number of worker processes, at least 1; got {workers!r}")
    return workers


def _ignore_sigint() -> None:
    """Worker processes ignore Ctrl-C: it reaches the whole process group, and the client
    stops their work itself (:func:`run_calls`), so that finished work is recorded."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)


class _IgnoreSigint(WorkerPlugin):
    """Worker plugin: :func:`_ignore_sigint` in every worker, restarted ones included."""

    name = "suspension-helpers-ignore-sigint"
    idempotent = True

    def setup(self, worker) -> None:
        _ignore_sigint()


@contextlib.contextmanager
def _sigint_ignored_here() -> Iterator[None]:
    """SIGINT ignored in this process while worker processes are spawned (they inherit it)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def local_client(workers: int | None = None, scratch: Path | str | None = None):
    """A ``distributed.Client`` on a new LocalCluster of *workers* (default: one per core)
    single-thread worker processes, closed with all its processes on exit.

    The scheduler's HTTP server listens on a free loopback port (the dashboard needs bokeh,
    which is not installed), logs below ERROR are silenced, the workers ignore SIGINT, and
    :data:`CLUSTER_CONFIG` holds the settings that differ from dask's defaults. This
    process's environment is left as it was (dask's nanny copies the workers' variables
    into it). *scratch*: the folder for the workers' temporary files (dask's
    ``temporary-directory``) instead of dask's ``/tmp/dask-scratch-space``, which a killed
    run leaves behind; removed when the cluster closes.
    """
    n = check_workers(workers)
    config = dict(CLUSTER_CONFIG)
    if scratch is not None:
        config["temporary-directory"] = str(scratch)
    environment = dict(os.environ)
    try:
        with dask.config.set(config), _sigint_ignored_here():
            # the scheduler's HTTP server always starts: on a free loopback port, never a fixed one
            cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   dashboard_address="127.0.0.1:0", silence_logs=logging.ERROR)
        _restore_environment(environment)
        with cluster, Client(cluster, set_as_default=False) as client:
            client.register_plugin(_IgnoreSigint())
            yield client
    finally:
        _restore_environment(environment)
        if scratch is not None:
            shutil.rmtree(scratch, ignore_errors=True)


def _restore_environment(environment: Mapping[str, str]) -> None:
    for name in set(os.environ) - set(environment):
        del os.environ[name]
    os.environ.update(environment)


# glibc's malloc hands memory freed at the top of its heap back to the system as soon as
# 128 kB are free there, and takes it back a page at a time (a page fault each) for the next
# large array. A simulation allocates and frees a few MB per population, so a GA run spent a
# fifth of its time in those faults: a quarter-car GA-CB run took 1.10 s, 0.85 s with
# MALLOC_TOP_PAD_ (system time of six runs 1.4 s -> 0.1 s), a full-car one 8 % less. It keeps
# 64 MB free at the top instead; no result changes. An array above glibc's mmap threshold is
# a fresh mmap, page-faulted in again each time; that threshold starts at 128 kB and rises
# only as large blocks are freed, so how fast a simulation ran depended on what the process
# had done before: in make bench's process a full-car population took 0.034 s, 0.039 s once
# pandas had been imported first (any code: d23438d shows the same), and 0.034 s again with
# the threshold fixed at 32 MB (MALLOC_MMAP_THRESHOLD_), above any array of a population.
# glibc reads both when a process starts, so they are set in the environment of the
# processes this project starts: dask workers (below), the runner's kernels (study) and
# everything `make` runs (Makefile).
MALLOC_ENVIRONMENT = {"MALLOC_TOP_PAD_": str(64 * 2**20), "MALLOC_MMAP_THRESHOLD_": str(32 * 2**20)}

# What a LocalCluster of ours changes in dask's configuration, and why.
CLUSTER_CONFIG = {
    # one task per single-thread worker at a time: the next goes to the first worker free
    "distributed.scheduler.worker-saturation": 1.0,
    # no statistical profiler sampling every task thread's stack every 10 ms
    "distributed.worker.profile.enabled": False,
    # no MALLOC_TRIM_THRESHOLD_ in the workers: set, it fixes glibc's mmap threshold at its
    # 128 kB default, and every large numpy array of a simulation is then a fresh mmap (page
    # faults each time); MALLOC_ENVIRONMENT fixes it at 32 MB instead
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
    # instead, 64 MB kept at the top of the heap (MALLOC_ENVIRONMENT; a value set in this
    # process's environment wins, as for every pre-spawn variable)
    "distributed.nanny.pre-spawn-environ.MALLOC_TOP_PAD_": MALLOC_ENVIRONMENT["MALLOC_TOP_PAD_"],
    "distributed.nanny.pre-spawn-environ.MALLOC_MMAP_THRESHOLD_": MALLOC_ENVIRONMENT["MALLOC_MMAP_THRESHOLD_"],
    # fewer wake-ups of the bookkeeping threads, which on a machine with as many workers as
    # cores take their time from the workers: the event-loop health check (a blocked loop is
    # still reported after 3 s), the dashboard's CPU/memory samples (no dashboard here) and
    # the memory-limit checks (a point needs tens of MB)
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
    "distributed.worker.memory.monitor-interval": "2s",
}


def remote_client(address: str, timeout: float = CONNECT_TIMEOUT):
    """A ``distributed.Client`` connected to the running scheduler at *address* (close it,
    or use it in a ``with``); ClusterError naming the address if it cannot be reached within
    *timeout* seconds."""
    try:
        return Client(address, timeout=timeout, set_as_default=False)
    except Exception as exc:  # noqa: BLE001 - OSError, TimeoutError, ValueError for a bad address ...
        raise ClusterError(
            f"cannot reach the dask scheduler at {address!r} within {timeout:g} s "
            f"({one_line(exc)}); start one with `dask scheduler` and its workers with "
            f"`dask worker ADDRESS --nthreads 1`"
        ) from None


@dataclasses.dataclass
class Lost:
    """A call whose result never came back: its worker died too often, it raised, or it
    was stopped outside its own handling (``error == INTERRUPTED``)."""

    error: str


def _call(fn: Callable, args: tuple, token: str):
    """What a worker runs: ``fn(*args, stop=token)``, unless run *token* was stopped first."""
    if STOP.stopped(token):
        return NOT_STARTED
    try:
        return fn(*args, stop=token)
    except KeyboardInterrupt:
        return STOPPED


def _outcome(future) -> Any:
    """A finished future's result; None for a call that never started; :class:`Lost`."""
    try:
        result = future.result()
    except KilledWorker:
        return Lost("its worker process died every time it ran it (distributed.KilledWorker)")
    except Exception as exc:  # noqa: BLE001 - the call raised, or was cancelled
        return Lost(f"{type(exc).__name__}: {one_line(exc)}")
    if isinstance(result, str) and result == NOT_STARTED:
        return None
    if isinstance(result, str) and result == STOPPED:
        return Lost(INTERRUPTED)
    return result


def run_calls(client, calls: Sequence[tuple[Any, Callable, tuple]],
              on_result: Callable[[Any, Any], bool | None], *, stop_wait: float = STOP_WAIT) -> None:
    """Run each ``(name, fn, args)`` of *calls* on *client*'s cluster as ``fn(*args, stop=token)``
    and call ``on_result(name, result)`` here as each finishes (in that order; *result* is a
    :class:`Lost` for a call that did not return). *fn* makes the parts it can stop
    ``STOP.interruptible(stop)``.

    If ``on_result`` returns True, or on Ctrl-C (KeyboardInterrupt), every worker is asked to
    stop this run's calls (:func:`request_stop`): the running ones
    stop, the others do not start. Their results (for at most *stop_wait* s) still go to
    ``on_result``, then KeyboardInterrupt is raised.
    """
    token = secrets.token_hex(8)
    futures = {client.submit(_call, fn, args, token, key=f"call-{i}-{token}", pure=False): name
               for i, (name, fn, args) in enumerate(calls)}
    remaining = dict(futures)
    try:
        for future in as_completed(list(futures), loop=client.loop):
            name = remaining.pop(future)
            result = _outcome(future)
            if result is not None and on_result(name, result):
                raise KeyboardInterrupt
    except KeyboardInterrupt:
        _stop_calls(client, token, remaining, on_result, stop_wait)
        raise
    finally:
        if remaining:
            client.cancel(list(remaining))


def _stop_calls(client, token: str, remaining: dict, on_result, stop_wait: float) -> None:
    """Ask every worker to stop run *token* and hand the results of the calls that still
    come back (within *stop_wait* s) to *on_result*."""
    with contextlib.suppress(Exception):
        client.run(request_stop, token)
    if not remaining:
        return
    with contextlib.suppress(TimeoutError):  # the calls still running then are cancelled
        for future in as_completed(list(remaining), loop=client.loop, timeout=stop_wait):
            name = remaining.pop(future)
            result = _outcome(future)
            if result is not None:
                on_result(name, result)
