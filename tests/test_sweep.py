"""Sweeps (suspension_helpers.sweep): spec checks, GA and notebook points on real LocalClusters,
resuming, failed points, a worker killed mid-sweep, an unreachable scheduler."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import socket
import sys
import time
from pathlib import Path

import cloudpickle
import numpy as np
import pandas as pd
import psutil
import pytest

from suspension_helpers import notebook_parameters, problems, sweep, sweep_points, sweep_spec
from suspension_helpers.objectives import BOUNDS

# The scripted targets below are defined in this module, which the worker processes cannot
# import: send them by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

TINY_GA = {"population_size": 6, "generations": 2, "horizon": 6.0, "dt": 0.01}


class Scripted(problems.Target):
    """A point that logs each call as a file (so calls are counted across processes), and on
    request fails until a ``fixed`` marker exists, or kills its own worker the first time."""

    kind = "scripted"
    name = "scripted"
    description = "a scripted test target"
    metrics = ("J",)

    def __init__(self, log: Path):
        self.log = str(log)

    def defaults(self):
        return {"n": 0, "fail": False, "kill": False, "sleep": 0.0}

    def check(self, values):
        if isinstance(values["n"], bool) or not isinstance(values["n"], int):
            raise ValueError(f"parameter 'n' must be an int; got {values['n']!r}")

    def identity(self):
        return {"kind": self.kind, "log": self.log}

    def solve(self, values, out_dir, key, stop):
        log = Path(self.log)
        (log / f"call-{values['n']}-{os.getpid()}-{time.time_ns()}").write_text(_worker_folder())
        if values["kill"] and not (log / "killed").exists():
            (log / "killed").touch()
            os.kill(os.getpid(), signal.SIGKILL)
        if values["fail"] and not (log / "fixed").exists():
            raise ValueError(f"point n={values['n']} fails on purpose")
        time.sleep(values["sleep"])
        return {"J": float(values["n"]) ** 2, "pid": os.getpid()}


def _worker_folder() -> str:
    """The dask worker's own temporary folder ("" outside a worker)."""
    from distributed import get_worker

    try:
        return get_worker().local_directory
    except ValueError:
        return ""


def calls(log: Path) -> dict[int, int]:
    """How many times each point n was solved."""
    counts: dict[int, int] = {}
    for path in log.glob("call-*"):
        n = int(path.name.split("-")[1])
        counts[n] = counts.get(n, 0) + 1
    return counts


def mtimes(folder: Path) -> dict[str, int]:
    return {p.name: p.stat().st_mtime_ns for p in sorted(folder.iterdir())}


@pytest.fixture
def scripted(tmp_path, monkeypatch):
    log = tmp_path / "log"
    log.mkdir()
    monkeypatch.setitem(problems.PROBLEMS, "scripted", Scripted(log))
    return log


@pytest.fixture
def no_cluster(monkeypatch):
    """Fail the test if a cluster is started or a call submitted."""
    def refuse(*args, **kwargs):
        raise AssertionError("no cluster should be started and nothing run")
    monkeypatch.setattr(sweep, "local_client", refuse)
    monkeypatch.setattr(sweep, "remote_client", refuse)
    monkeypatch.setattr(sweep, "run_calls", refuse)


def _own_children() -> set[int]:
    """This process's child processes (but multiprocessing's resource tracker, which lives as
    long as this process once a process has been spawned)."""
    found = set()
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.Error):
            if "multiprocessing.resource_tracker" not in " ".join(child.cmdline()):
                found.add(child.pid)
    return found


@pytest.fixture(scope="module")
def client():
    """One LocalCluster of two single-thread worker processes for this module's sweeps; none
    of its processes may outlive it."""
    before = _own_children()
    with sweep.local_client(2) as connected:
        assert len(connected.scheduler_info()["workers"]) == 2
        assert {w["nthreads"] for w in connected.scheduler_info()["workers"].values()} == {1}
        yield connected
    deadline = time.monotonic() + 10
    while _own_children() - before and time.monotonic() < deadline:
        time.sleep(0.1)
    left = _own_children() - before
    assert not left, [psutil.Process(pid).cmdline() for pid in left]


def test_workers_keep_64_mb_at_the_top_of_the_heap_and_no_trim_threshold(client):
    """engine.CLUSTER_CONFIG: MALLOC_TOP_PAD_ and MALLOC_MMAP_THRESHOLD_ set (this process's own
    values win), dask's MALLOC_TRIM_THRESHOLD_ not (it would fix glibc's mmap threshold at its
    128 kB default)."""
    seen = client.run(lambda: (os.environ.get("MALLOC_TOP_PAD_"), os.environ.get("MALLOC_TRIM_THRESHOLD_"),
                               os.environ.get("MALLOC_MMAP_THRESHOLD_")))
    pad = os.environ.get("MALLOC_TOP_PAD_", str(64 * 2**20))
    mmap = os.environ.get("MALLOC_MMAP_THRESHOLD_", str(32 * 2**20))
    assert set(seen.values()) == {(pad, os.environ.get("MALLOC_TRIM_THRESHOLD_"), mmap)}


# --------------------------------------------------------------------------
# specs rejected before anything runs
# --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "spec, fragments",
    [
        ({"problem": "qc_cb", "grid": {"road_sped": [2.5]}},
         ["problem 'qc_cb' has no parameter 'road_sped'; did you mean 'road_speed'?"]),
        ({"problem": "qc_cb", "fixed": {"populaton_size": 10}, "grid": {"seed": [1]}},
         ["fixed: problem 'qc_cb' has no parameter 'populaton_size'; did you mean 'population_size'?"]),
        ({"problem": "qc_cb", "grid": {}}, ["the grid is empty"]),
        ({"problem": "qc_cb", "grid": {"seed": [1, 2], "road_speed": []}},
         ["grid parameter 'road_speed' has no values: the grid is empty"]),
        ({"problem": "qc_cb", "fixed": {"seed": 1}}, ["no points: give grid:"]),
        ({"problem": "qc_cb", "points": []}, ["points: must be a non-empty list"]),
        ({"problem": "qc_cb", "grid": {"seed": 3}}, ["grid parameter 'seed' must be a list of values; got 3"]),
        ({"problem": "qc_cb", "fixed": TINY_GA, "grid": {"road_speed": [2.5, 80.0]}},
         ["point 2 of 2 (road_speed=80.0)", "parameter 'road_speed' must be a number in [0.1, 70] m/s; got 80.0"]),
        ({"problem": "qc_cb", "fixed": TINY_GA, "grid": {"seed": [1, 2.5, "x"]}},
         ["point 2 of 3 (seed=2.5): parameter 'seed' must be an integer", "got 2.5",
          "point 3 of 3 (seed=x)", "got 'x'"]),
        ({"problem": "qc_cb", "fixed": TINY_GA, "grid": {"seed": [1, 2], "variant": ["printed", "phisical"]}},
         ["(seed=1, variant=phisical)", "parameter 'variant' must be one of ('printed', 'physical'); "
          "got 'phisical' (and 1 more points)"]),
        ({"problem": "fc_lqr", "fixed": TINY_GA, "grid": {"vehicle": [{}, {"ms": -5}]}},
         ["point 2 of 2 (vehicle={\"ms\": -5.0})", "'ms'"]),
        ({"problem": "qc_cbb", "grid": {"seed": [1]}},
         ["unknown problem 'qc_cbb'; did you mean 'qc_cb'? (problems: qc_cb, qc_lqr, fc_cb, fc_lqr"]),
        ({"grid": {"seed": [1]}}, ["give exactly one of problem:"]),
        ({"problem": "qc_cb", "grdi": {"seed": [1]}}, ["unknown key 'grdi'; did you mean 'grid'?"]),
        ({"problem": "qc_cb", "fixed": {"seed": 1}, "grid": {"seed": [2]}},
         ["parameter 'seed' is both fixed and in the grid"]),
        ({"problem": "qc_cb", "fixed": TINY_GA, "grid": {"seed": [1, 1]}},
         ["points 1 and 2 are the same (seed=1)"]),
        ({"problem": "qc_cb", "fixed": TINY_GA, "grid": {"road_speed": [5, 5.0]}},
         ["points 1 and 2 are the same (road_speed=5.0)"]),
        ({"problem": "qc_random", "fixed": TINY_GA, "grid": {"road_class": ["C", "I"]}},
         ["problem 'qc_random' has no parameter 'horizon'"]),
        ({"problem": "qc_random", "grid": {"road_class": ["C", "I"]}},
         ["point 2 of 2 (road_class=I)", "'road_class' must be one of the ISO 8608 classes"]),
        ({"problem": "fc_random", "grid": {"random_speed": [20.0, 0.0]}},
         ["point 2 of 2 (random_speed=0.0)", "parameter 'random_speed' must be a number in [0.1, 70] m/s; got 0.0"]),
        ({"problem": "fc_random", "grid": {"coherence": ["same"]}},
         ["parameter 'coherence' must be one of ('independent', 'identical'); got 'same'"]),
        ({"problem": "qc_random", "grid": {"road_speed": [2.5]}},
         ["problem 'qc_random' has no parameter 'road_speed'; did you mean 'random_speed'?"]),
    ],
    ids=["unknown-parameter", "unknown-fixed", "empty-grid", "empty-list", "no-points", "empty-points",
         "not-a-list", "speed-out-of-range", "seed-not-int", "bad-variant", "bad-vehicle",
         "unknown-problem", "no-problem", "unknown-key", "fixed-and-grid", "duplicate", "duplicate-int-float",
         "random-no-bump", "random-bad-class", "random-bad-speed", "random-bad-coherence", "random-bump-speed"],
)
def test_bad_specs_are_rejected_before_anything_runs(tmp_path, no_cluster, spec, fragments):
    out = tmp_path / "out"
    start = time.perf_counter()
    with pytest.raises(sweep.SweepError) as caught:
        sweep.run_sweep(spec, out)
    message = str(caught.value)
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message, (fragment, message)
    assert time.perf_counter() - start < 10
    assert not out.exists() or not any((out / "points").iterdir()), "nothing was stored"


@pytest.mark.parametrize(
    "content, fragment",
    [(None, "no such file"), ("problem: [qc_cb\n", "not valid YAML"), ("- qc_cb\n", "expected a mapping")],
    ids=["missing", "not-yaml", "not-a-mapping"],
)
def test_bad_spec_files_are_one_error_line(tmp_path, capsys, no_cluster, content, fragment):
    path = tmp_path / "spec.yaml"
    if content is not None:
        path.write_text(content)
    assert sweep.main([str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith(f"error: spec {path}: ") and fragment in err[0], err


def test_spec_file_floats_and_expansion(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("problem: qc_cb\nfixed: {population_size: 6, generations: 2, alpha: 1e4}\n"
                    "points: [{vehicle: {}}, {vehicle: {ms: 300}}]\ngrid: {seed: [1, 2]}\n")
    parsed = sweep_spec.parse_spec(path)
    assert [p.given for p in parsed.points] == [
        {"population_size": 6, "generations": 2, "alpha": 10000.0, "vehicle": {}, "seed": 1},
        {"population_size": 6, "generations": 2, "alpha": 10000.0, "vehicle": {}, "seed": 2},
        {"population_size": 6, "generations": 2, "alpha": 10000.0, "vehicle": {"ms": 300.0}, "seed": 1},
        {"population_size": 6, "generations": 2, "alpha": 10000.0, "vehicle": {"ms": 300.0}, "seed": 2},
    ]
    assert parsed.swept == ["vehicle", "seed"]
    assert parsed.points[0].values["road_speed"] == 2.5, "defaults filled in"
    assert sweep.default_output_dir(path) == notebook_parameters.REPO_ROOT / "output" / "sweeps" / "s"


def test_notebook_parameters_are_checked_like_the_study_runner(tmp_path, make_notebook, no_cluster):
    make_notebook(tmp_path / "nb" / "01_tiny.ipynb", TINY_NOTEBOOK)
    with pytest.raises(sweep.SweepError, match=r"point 2 of 2 \(x=two\): parameter 'x' must be an int"):
        sweep.run_sweep({"notebook": "01", "grid": {"x": [1, "two"]}}, tmp_path / "out", notebook_dir=tmp_path / "nb")
    with pytest.raises(sweep.SweepError, match=r"notebook '01_tiny' has no parameter 'y'"):
        sweep.run_sweep({"notebook": "01", "grid": {"y": [1]}}, tmp_path / "out", notebook_dir=tmp_path / "nb")
    with pytest.raises(sweep.SweepError, match=r"unknown notebook '02'.*available: 01_tiny"):
        sweep.run_sweep({"notebook": "02", "grid": {"x": [1]}}, tmp_path / "out", notebook_dir=tmp_path / "nb")


def test_study_notebook_ranges_are_checked_before_running(no_cluster, tmp_path):
    with pytest.raises(sweep.SweepError, match=r"03_ga_cb_quarter_car.*point 1 of 1 \(road_speed=90.0\): "
                                               r"parameter 'road_speed' must be a number in \[0.1, 70\]"):
        sweep.run_sweep({"notebook": "03", "points": [{"road_speed": 90.0}]}, tmp_path / "out")


def test_unreachable_scheduler_is_a_clear_error_within_the_timeout(tmp_path, capsys):
    with socket.socket() as probe:  # a port nobody listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    address = f"tcp://127.0.0.1:{port}"
    spec = tmp_path / "s.yaml"
    spec.write_text("problem: qc_cb\nfixed: {population_size: 6, generations: 2}\ngrid: {seed: [1]}\n")
    start = time.perf_counter()
    code = sweep.main([str(spec), "-o", str(tmp_path / "out"), "--scheduler", address, "--connect-timeout", "1.5"])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith(f"error: cannot reach the dask scheduler at {address!r} within 1.5 s"), err
    assert elapsed < 10, elapsed
    assert list((tmp_path / "out" / "points").iterdir()) == [] and not (tmp_path / "out" / "results.csv").exists()


# --------------------------------------------------------------------------
# running sweeps
# --------------------------------------------------------------------------
def test_ga_sweep_table_outputs_and_resume(tmp_path, client, monkeypatch):
    spec = {"problem": "qc_cb", "fixed": TINY_GA, "grid": {"seed": [1, 2], "road_speed": [2.5, 5.0]}}
    out = tmp_path / "out"
    table = sweep.run_sweep(spec, out, client=client, quiet=True)

    assert list(table[["seed", "road_speed"]].itertuples(index=False, name=None)) == [
        (1, 2.5), (1, 5.0), (2, 2.5), (2, 5.0)]
    assert (table["status"] == "ok").all() and not table["cached"].any()
    for column in ("J", "a_w", "peak_sprung_acc", "peak_travel", "peak_tyre_deflection", "seconds"):
        assert np.isfinite(table[column]).all() and (table[column] > 0).all(), column
    for variable in ("ks", "cs", "kp", "ki", "kd"):
        low, high = BOUNDS[variable]
        assert table[variable].between(low, high).all(), variable
    assert (table["generations"] == 2).all() and table["error"].isna().all()
    assert table["key"].nunique() == 4
    # the same seed reproduces the same optimum; another speed gives another result
    assert table.loc[0, "J"] != table.loc[1, "J"]

    stored = sorted(p.name for p in (out / "points").iterdir())
    assert stored == sorted(f"{k}.json" for k in table["key"])
    record = json.loads((out / "points" / stored[0]).read_text())
    assert record["status"] == "ok" and len(record["code_version"]) == 16
    assert record["parameters"]["population_size"] == 6 and record["parameters"]["road_height"] == 0.1
    assert set(record["result"]["optimum"]) == {"ks", "cs", "kp", "ki", "kd"}
    csv = pd.read_csv(out / "results.csv")
    assert list(csv.columns) == list(table.columns) and np.allclose(csv["J"], table["J"])
    page = (out / "summary.html").read_text()
    assert page.count('<img src="data:image/png;base64,') == 1, "one figure: road_speed (seeds are the spread)"
    assert "<script" not in page and "road_speed" in page and "population_size" in page
    assert not (out / "results.parquet").exists(), "pyarrow is not installed"

    # the same spec again: no work, no cluster, nothing rewritten
    before = mtimes(out / "points")
    monkeypatch.setattr(sweep, "run_calls", lambda *a, **k: pytest.fail("nothing should run"))
    monkeypatch.setattr(sweep, "local_client", lambda *a, **k: pytest.fail("no cluster should start"))
    again = sweep.run_sweep(spec, out, quiet=True)
    assert again["cached"].all() and (again["status"] == "ok").all()
    pd.testing.assert_frame_equal(again.drop(columns="cached"), table.drop(columns="cached"))
    assert mtimes(out / "points") == before


def test_random_road_sweep_over_classes_and_speeds(tmp_path, client):
    """GA points on ISO 8608 roads: the row's metrics are the optimum's exact stationary
    response, and a rougher road costs more at the same seed."""
    from suspension_helpers import objectives, ride_response

    spec = {"problem": "qc_random", "fixed": {"population_size": 10, "generations": 2},
            "grid": {"road_class": ["B", "D"], "random_speed": [10.0, 30.0]}}
    table = sweep.run_sweep(spec, tmp_path / "out", client=client, quiet=True)
    assert (table["status"] == "ok").all(), table["error"].tolist()
    for column in ("J", "a_w", "rms_tyre_load", "rms_travel", "travel_exceedance"):
        assert np.isfinite(table[column]).all(), column
    for _, row in table.iterrows():
        objective = objectives.QuarterCarRandomRoad(road_class=row["road_class"], speed=row["random_speed"])
        x = np.array([[row[v] for v in objective.variables]])
        r = ride_response.stationary_response(objective.system(x), row["road_class"], row["random_speed"])
        assert row["a_w"] == pytest.approx(r.a_w[0], rel=1e-12)
        assert row["rms_tyre_load"] == pytest.approx(r.tyre_load[0, 0], rel=1e-12)
        assert row["J"] == pytest.approx(objective(x)[0], rel=1e-12)
    by = table.set_index(["road_class", "random_speed"])["a_w"]
    assert by["D", 10.0] > by["B", 10.0] and by["D", 30.0] > by["B", 30.0]
    assert "rms_tyre_load" in (tmp_path / "out" / "summary.html").read_text()


def test_a_failed_point_is_reported_the_others_go_on_and_it_is_retried(tmp_path, client, scripted, capsys):
    spec = {"problem": "scripted", "grid": {"n": [1, 2, 3]}, "points": [{"fail": False}, {"fail": True}]}
    # points: n=1..3 with fail False, then n=1..3 with fail True
    out = tmp_path / "out"
    table = sweep.run_sweep(spec, out, client=client)
    printed = capsys.readouterr().out
    assert list(table["status"]) == ["ok"] * 3 + ["failed"] * 3
    assert list(table["J"][:3]) == [1.0, 4.0, 9.0] and table["J"][3:].isna().all()
    assert table.loc[3, "error"] == "ValueError: point n=1 fails on purpose"
    assert "fail=True, n=2: FAILED: ValueError: point n=2 fails on purpose" in printed
    assert "6 points: 3 ok, 3 failed" in printed
    failed = [json.loads(p.read_text()) for p in (out / "points").iterdir()]
    assert sorted(r["status"] for r in failed) == ["failed"] * 3 + ["ok"] * 3
    assert "fails on purpose" in (out / "summary.html").read_text()
    first = calls(scripted)

    (scripted / "fixed").touch()  # the next run retries only the failed points, which now succeed
    again = sweep.run_sweep(spec, out, client=client, quiet=True)
    assert (again["status"] == "ok").all()
    assert list(again["cached"]) == [True] * 3 + [False] * 3
    assert sum(calls(scripted).values()) == sum(first.values()) + 3
    assert sweep.main([str(_write_spec(tmp_path, spec)), "-o", str(out), "-q", "--dry-run"]) == 0


def _write_spec(tmp_path, spec) -> Path:
    import yaml

    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_a_point_stored_by_a_worker_that_then_died_is_not_computed_again(tmp_path, scripted):
    target = problems.PROBLEMS["scripted"]
    out = tmp_path / "out"
    (out / "points").mkdir(parents=True)
    values = target.values({"n": 4})
    key = sweep_points.point_key(target, values, sweep_points.code_version())
    first = sweep_points.compute_point(target, values, key, out, sweep_points.code_version())
    assert first["status"] == "ok" and (out / "points" / f"{key}.json").is_file()
    # dask runs the point again (its worker died before the client got the result): no new call
    second = sweep_points.compute_point(target, values, key, out, sweep_points.code_version())
    assert second == first and calls(scripted) == {4: 1}


def test_a_worker_killed_mid_sweep_loses_no_finished_point(tmp_path, scripted):
    points = [{"n": n, "sleep": 0.3, "kill": n == 3} for n in range(6)]
    out = tmp_path / "out"
    before = _own_children()
    with sweep.local_client(2) as own:
        table = sweep.run_sweep({"problem": "scripted", "points": points}, out, client=own, quiet=True)
        assert len(own.scheduler_info()["workers"]) >= 1
    assert (scripted / "killed").exists(), "the point killed its worker"
    assert list(table["status"]) == ["ok"] * 6 and list(table["J"]) == [float(n * n) for n in range(6)]
    # every point was computed once, the killed one twice (killed, then again on a worker)
    assert calls(scripted) == {0: 1, 1: 1, 2: 1, 3: 2, 4: 1, 5: 1}
    assert len(list((out / "points").iterdir())) == 6
    deadline = time.monotonic() + 10
    while _own_children() - before and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _own_children() - before, "no worker outlives its cluster"
    # and the whole sweep again is stored: nothing more is computed
    again = sweep.run_sweep({"problem": "scripted", "points": points}, out, quiet=True)
    assert again["cached"].all() and sum(calls(scripted).values()) == 7


def test_a_sweeps_workers_keep_their_scratch_in_its_folder_and_it_goes_when_it_ends(tmp_path, scripted):
    """Issue 22: a sweep's own LocalCluster kept dask's default scratch, /tmp/dask-scratch-space
    (left behind by a killed run); its workers now keep their temporary folders in the sweep's
    OUTPUT_DIR/.dask-scratch, removed when the sweep ends (as the study runner's -j does)."""
    out = tmp_path / "out"
    table = sweep.run_sweep({"problem": "scripted", "points": [{"n": 1}, {"n": 2}]}, out, workers=1,
                            quiet=True)
    assert list(table["status"]) == ["ok", "ok"]
    folders = {path.read_text() for path in scripted.glob("call-*")}
    assert len(folders) == 1 and "" not in folders, folders
    assert Path(folders.pop()).is_relative_to(out.resolve() / ".dask-scratch")
    assert not (out / ".dask-scratch").exists(), "the scratch goes with the cluster"


TINY_NOTEBOOK = [
    ("code", 'output_dir = "."\nx = 1', ["parameters"]),
    ("code", "from suspension_helpers.notebook_outputs import write_results\n"
             'write_results(output_dir, "01_tiny", {"headline": {"x": x, "square": x * x}})'),
]


@pytest.mark.notebooks
def test_notebook_sweep(tmp_path, make_notebook, client, monkeypatch):
    make_notebook(tmp_path / "nb" / "01_tiny.ipynb", TINY_NOTEBOOK)
    spec = {"notebook": "01_tiny", "grid": {"x": [2, 3]}}
    out = tmp_path / "out"
    table = sweep.run_sweep(spec, out, client=client, quiet=True, notebook_dir=tmp_path / "nb")
    assert list(table["status"]) == ["ok", "ok"], table["error"].tolist()
    assert list(table["x"]) == [2, 3] and list(table["headline: x"]) == [2, 3]
    assert list(table["square"]) == [4, 9]
    for key, report in zip(table["key"], table["report"]):
        assert report == f"runs/{key}/01_tiny/01_tiny.html" and (out / report).is_file()
        results = json.loads((out / "runs" / key / "01_tiny" / "results.json").read_text())
        assert results["headline"]["square"] == results["headline"]["x"] ** 2
    assert '<img src="data:image/png;base64,' in (out / "summary.html").read_text()
    monkeypatch.setattr(sweep, "run_calls", lambda *a, **k: pytest.fail("nothing should run"))
    again = sweep.run_sweep(spec, out, quiet=True, notebook_dir=tmp_path / "nb")
    assert again["cached"].all() and list(again["square"]) == [4, 9]


def test_cli_runs_a_sweep_and_prints_progress(tmp_path, capsys, monkeypatch, client):
    spec = _write_spec(tmp_path, {"problem": "qc_lqr", "fixed": TINY_GA, "grid": {"seed": [3, 4]}})
    # the CLI's local cluster: this module's (starting one more would only cost time)
    monkeypatch.setattr(sweep, "local_client", lambda workers, scratch=None: _same(client))
    assert sweep.main([str(spec), "-o", str(tmp_path / "out"), "-j", "2"]) == 0
    printed = capsys.readouterr().out
    assert "sweep: 2 points, 0 stored, 2 to run on 2 local workers" in printed
    assert "[1/2] seed=" in printed and "[2/2] seed=" in printed and "2 points: 2 ok" in printed
    assert sweep.main([str(spec), "-o", str(tmp_path / "out")]) == 0
    assert "all 2 points are stored" in capsys.readouterr().out


class _same:
    """A context manager that gives an existing client and leaves it open."""

    def __init__(self, client):
        self.client = client

    def __enter__(self):
        return self.client

    def __exit__(self, *exc):
        return False


def test_list_problems(capsys):
    assert sweep.main(["--list-problems"]) == 0
    printed = capsys.readouterr().out
    for name in ("qc_cb", "qc_lqr", "fc_cb", "fc_lqr"):
        assert f"\n{name}: " in "\n" + printed
    assert "    road_speed = 2.5" in printed and "    variant = 'printed'" in printed
