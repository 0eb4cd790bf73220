"""The study runner on throwaway notebooks, executed in real kernels."""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest

from suspension_helpers import notebook_parameters, notebook_run, references, study, study_pages
from suspension_helpers.notebook_outputs import FIGURE_DPI, save_figure, write_results
from suspension_helpers.notebook_parameters import parameter_names

CODE_TOKEN = "code_only_token_4711"
FINDING = "The line rises twice as fast as x."
REPO = Path(__file__).resolve().parents[1]

GOOD = [
    ("markdown", "# Good notebook\nIt draws a line."),
    ("code", 'output_dir = "."\nx = 1', ["parameters"]),
    (
        "code",
        "import os, sys\n"
        "import matplotlib.pyplot as plt\n"
        "from suspension_helpers.notebook_outputs import save_figure, write_results\n"
        f"{CODE_TOKEN} = 2 * x\n"
        "fig, ax = plt.subplots(figsize=(3, 2))\n"
        "ax.plot([0, 1], [0, x])\n"
        'figure = save_figure(fig, output_dir, "line")\n'
        'print("figures go to", output_dir)\n'
        "plt.show()\n"
        "# shown by plt.show(), or by displaying what save_figure returns if that is no path\n"
        "figure if not isinstance(figure, os.PathLike) else None",
    ),
    (
        "code",
        'write_results(output_dir, "01_good", {\n'
        f'    "headline": {{"x": x, "twice x": {CODE_TOKEN}}},\n'
        '    "kernel_prefix": sys.prefix,\n'
        '    "claims": [{"claim": "a", "verdict": "reproduced"}, {"claim": "b", "verdict": "partly"},\n'
        '               {"claim": "c", "verdict": "reproduced"}],\n'
        f'    "findings": ["{FINDING}", "A second finding, not on the index."],\n'
        "})",
    ),
]

BAD = [
    ("code", 'output_dir = "."', ["parameters"]),
    ("code", 'print("partial output before the failure")'),
    ("code", 'raise ValueError("x must be positive")'),
    ("code", 'print("never printed")'),
]


PARTIAL = [  # draws a figure, then fails
    ("code", 'output_dir = "."', ["parameters"]),
    (
        "code",
        "import matplotlib.pyplot as plt\n"
        "from suspension_helpers.notebook_outputs import save_figure\n"
        "fig, ax = plt.subplots(figsize=(2, 2))\n"
        'save_figure(fig, output_dir, "new")',
    ),
    ("code", 'raise RuntimeError("failed after drawing")'),
]

STOP = [  # does to the runner what Ctrl-C in its terminal does (the kernel has its own session)
    ("code", 'output_dir = "."', ["parameters"]),
    ("code", 'print("started")'),
    ("code", "import os, signal, time\nos.kill(os.getppid(), signal.SIGINT)\ntime.sleep(60)"),
    ("code", 'print("never printed")'),
]


def _default_sigint():
    """In the child before it runs the runner: Ctrl-C as a terminal's new job has it. A process
    started with SIGINT ignored keeps ignoring it (Python installs its KeyboardInterrupt handler
    only where SIGINT is not ignored at start), and the pytest process is not a terminal: in one
    full CI run both Ctrl-C tests saw SIGINT ignored, which no single test file reproduces."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def run_cli(*args, drop_root_powers=False):
    """``python -m suspension_helpers.study ARGS`` in a new process (real signals, real stderr)."""
    command = [sys.executable, "-m", "suspension_helpers.study", *map(str, args)]
    if drop_root_powers and os.geteuid() == 0:
        # root writes into read-only folders; without these capabilities it cannot either
        setpriv = shutil.which("setpriv")
        if setpriv is None:
            pytest.skip("running as root and no setpriv to drop the capability to ignore permissions")
        command = [setpriv, "--bounding-set", "-dac_override,-dac_read_search", *command]
    return subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=REPO,
                          preexec_fn=_default_sigint)


def assert_one_error_line(err, *fragments):
    assert "Traceback" not in err, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), err
    for fragment in fragments:
        assert str(fragment) in lines[0], (fragment, lines[0])


@pytest.fixture(scope="module")
def notebook_dir(tmp_path_factory, make_notebook):
    folder = tmp_path_factory.mktemp("notebooks")
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_bad.ipynb", BAD)
    make_notebook(folder / "scratch.ipynb", [("code", "1/0")])  # not NN_name: ignored
    (folder / "notes.txt").write_text("not a notebook: ignored\n")
    return folder


@pytest.fixture(scope="module")
def study_run(notebook_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("output")
    runs = study.run_study(output_dir=out, quiet=True, notebook_dir=notebook_dir)
    return out, {r.name: r for r in runs}


# --------------------------------------------------------------------------
# running notebooks
# --------------------------------------------------------------------------
@pytest.mark.notebooks
def test_discovers_numbered_notebooks_only(notebook_dir):
    found = notebook_parameters.discover_notebooks(notebook_dir)
    assert [nb.name for nb in found] == ["01_good", "02_bad"]
    assert found[0].parameters == ["output_dir", "x"]


@pytest.mark.notebooks
def test_good_notebook_outputs(study_run):
    out, runs = study_run
    good = runs["01_good"]
    assert good.status == "ok", good.error
    folder = out / "01_good"
    for name in ("01_good.ipynb", "01_good.html", "01_good_review.html", "results.json", "line.png"):
        assert (folder / name).is_file(), name
    assert (out / "index.html").is_file()
    assert good.paths["results"] == folder / "results.json"
    assert good.paths["figures"] == [folder / "line.png"]
    assert good.headline == {"x": 1, "twice x": 2}
    results = json.loads((folder / "results.json").read_text())
    assert results["notebook"] == "01_good"
    assert results["run"]["numpy"] == np.__version__
    # the kernel ran this environment's Python (the .venv), not some other one
    assert results["kernel_prefix"] == sys.prefix
    executed = json.loads((folder / "01_good.ipynb").read_text())
    injected = [c for c in executed["cells"] if "injected-parameters" in c["metadata"].get("tags", [])]
    assert len(injected) == 1 and f"output_dir = {str(folder)!r}" in "".join(injected[0]["source"]).replace('"', "'")
    # it ran in a temporary folder that replaced 01_good/; nothing a reader sees names that folder
    printed = [o for c in executed["cells"] for o in c.get("outputs", []) if o.get("name") == "stdout"]
    assert f"figures go to {folder}\n" in ["".join(o["text"]) for o in printed]
    assert executed["metadata"]["papermill"]["parameters"]["output_dir"] == str(folder)
    for page in ("01_good.ipynb", "01_good.html", "01_good_review.html"):
        assert ".running-" not in (folder / page).read_text(), page
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")], "no temporary folders left"


@pytest.mark.notebooks
def test_html_reports(study_run):
    out, _ = study_run
    full = (out / "01_good" / "01_good.html").read_text()
    review = (out / "01_good" / "01_good_review.html").read_text()
    assert CODE_TOKEN in full
    assert CODE_TOKEN not in review, "the review report must not show code"
    assert "Good notebook" in review, "markdown stays in the review report"
    for page in (full, review):
        # nbconvert's own CSS holds a PNG data URI too: look for the figure's <img>
        assert re.search(r'<img\b[^>]*src="data:image/png;base64,', page), "the inline figure must be embedded"


EXTERNAL_LOAD = re.compile(r"""<(?:script|link)\b[^>]*\s(?:src|href)\s*=\s*["']?(?:https?:)?//""", re.I)


@pytest.mark.notebooks
def test_html_reports_open_offline_and_link_back_to_the_index(study_run):
    out, runs = study_run
    for name in ("01_good", "02_bad"):
        for page_name, other in ((f"{name}.html", f"{name}_review.html"), (f"{name}_review.html", f"{name}.html")):
            page = (out / name / page_name).read_text()
            assert 'src="http' not in page and 'href="http' not in page, page_name
            assert not EXTERNAL_LOAD.search(page), page_name
            assert "text/x-mathjax-config" not in page and "MathJax.js" not in page and "require.min.js" not in page
            # at the top of the body: back to the index, to the other report, notebook and finish time
            body = page[page.index("<body"):]
            top = body[: body.index("</nav>")]
            assert 'href="../index.html"' in top and f'href="{other}"' in top, top
            assert f"<strong>{name}</strong>" in top and f"finished {runs[name].finished} (UTC)" in top, top
            assert runs[name].status in top
            assert (out / name / "../index.html").resolve() == (out / "index.html").resolve()


def test_the_report_template_loads_nothing_from_elsewhere(tmp_path):
    """The study's nbconvert template (templates/study_report) renders a notebook whose cells
    would make JupyterLab's page fetch require.js, MathJax and mermaid, with no tag that loads
    anything from another host; links and images in the cells stay, and the top of the body
    holds the banner and the findings box."""
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[
        nbformat.v4.new_markdown_cell("Maths $x^2$ and [the paper](https://example.org/paper) "
                                      "![a figure](https://example.org/i.png)"),
        nbformat.v4.new_markdown_cell("```mermaid\ngraph TD; A-->B\n```"),
        nbformat.v4.new_code_cell("1 + 1")])
    executed = tmp_path / "01_t.ipynb"
    nbformat.write(nb, executed)
    (tmp_path / "results.json").write_text(json.dumps({"key_findings": ["Comfort improves by a third."],
                                                        "claims": [{"verdict": "reproduced"}]}))
    full, review = study_pages.render_html(executed, tmp_path, "01_t", tmp_path, finished="2024-05-01T10:00:00+00:00",
                                     status="ok", parameters={"seed": 7})
    for page in (full.read_text(), review.read_text()):
        assert not EXTERNAL_LOAD.search(page), EXTERNAL_LOAD.search(page)
        for gone in ("require.min.js", "mathjax", "mermaid.esm", "cdn.jsdelivr"):
            assert gone not in page.lower(), gone
        assert '<a href="https://example.org/paper">' in page and 'src="https://example.org/i.png"' in page
        top = page[page.index("<body"):page.index("</section>")]
        assert 'href="../index.html"' in top and "<strong>01_t</strong>" in top
        assert "Comfort improves by a third." in top and "1 reproduced" in top and "seed = 7" in top


@pytest.mark.notebooks
def test_failing_notebook_is_reported_and_rendered(study_run):
    out, runs = study_run
    bad = runs["02_bad"]
    assert bad.status == "failed"
    assert bad.error == "ValueError: x must be positive"
    assert bad.cell.startswith("In [") and "raise ValueError" in bad.cell
    page = (out / "02_bad" / "02_bad.html").read_text()
    assert "partial output before the failure" in page
    assert "x must be positive" in page
    executed = json.loads((out / "02_bad" / "02_bad.ipynb").read_text())
    assert executed["cells"][-1]["outputs"] == [], "execution stops at the failing cell"
    assert (out / "02_bad" / "02_bad_review.html").is_file()
    # the good notebook ran first; its outputs are still there
    assert runs["01_good"].status == "ok"
    assert (out / "01_good" / "results.json").is_file()


@pytest.mark.notebooks
def test_index(study_run):
    out, runs = study_run
    index = (out / "index.html").read_text()
    assert 'href="01_good/01_good.html"' in index
    assert 'href="01_good/01_good_review.html"' in index
    assert 'href="02_bad/02_bad.html"' in index
    assert "twice x" in index and "failed" in index and "x must be positive" in index
    assert "2 of 3 reproduced (1 partly)" in index
    assert FINDING in index and "A second finding" not in index
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    assert manifest["01_good"]["status"] == "ok" and manifest["02_bad"]["status"] == "failed"
    assert manifest["01_good"]["finished"] == runs["01_good"].finished
    assert manifest["02_bad"]["finished"] == runs["02_bad"].finished
    assert runs["01_good"].finished <= runs["02_bad"].finished


def test_index_records_each_notebooks_own_finish_time(tmp_path):
    runs = [
        notebook_run.NotebookRun("01_a", "ok", 1.0, finished="2024-05-01T10:00:00+00:00"),
        notebook_run.NotebookRun("02_b", "failed", 2.0, error="ValueError: no", finished="2024-05-01T10:07:30+00:00"),
    ]
    index = study_pages.write_index(tmp_path, runs).read_text()
    manifest = json.loads((tmp_path / study_pages.MANIFEST_FILE).read_text())
    assert manifest["01_a"]["finished"] == "2024-05-01T10:00:00+00:00"
    assert manifest["02_b"]["finished"] == "2024-05-01T10:07:30+00:00"
    assert "2024-05-01T10:00:00+00:00" in index and "2024-05-01T10:07:30+00:00" in index
    assert sorted(p.name for p in tmp_path.iterdir()) == ["index.html", study_pages.MANIFEST_FILE]


def test_index_shows_claims_and_the_first_finding(tmp_path):
    results = {
        "01_claims": {"headline": {"a": 1.0}, "findings": ["Ride comfort improves by a third.", "More."],
                      "claims": [{"verdict": "reproduced"}, {"verdict": "not reproduced"},
                                 {"verdict": "partly"}, {"verdict": "not testable"}, {"verdict": "reproduced"}]},
        "02_plain": {"headline": {"b": 2.0}},
        "03_odd": {"headline": {"c": 3.0}, "findings": [], "claims": [{"verdict": "maybe"}, "text", {"verdict": "partly"}]},
    }
    runs = []
    for name, data in results.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "results.json").write_text(json.dumps(data))
        runs.append(notebook_run.NotebookRun(name, "ok", 1.0, finished="2024-05-01T10:00:00+00:00",
                                      paths={"results": tmp_path / name / "results.json"}))
    index = study_pages.write_index(tmp_path, runs).read_text()
    rows = {name: next(line for line in index.splitlines() if f"<td>{name}</td>" in line) for name in results}
    assert "2 of 5 reproduced (1 partly, 1 not testable)" in rows["01_claims"]
    assert '<p class="finding">Ride comfort improves by a third.</p>' in rows["01_claims"]
    assert "More." not in index
    assert "reproduced" not in rows["02_plain"] and "finding" not in rows["02_plain"]
    assert "0 of 3 reproduced (1 partly, 2 unrecognised)" in rows["03_odd"]
    assert "finding" not in rows["03_odd"]


@pytest.mark.notebooks
def test_cli_parameter_reaches_notebook(notebook_dir, tmp_path, capsys):
    out = tmp_path / "out"
    code = study.main(["--notebook-dir", str(notebook_dir), "-n", "01", "-p", "x", "5", "-o", str(out), "-q"])
    assert code == 0, capsys.readouterr()
    results = json.loads((out / "01_good" / "results.json").read_text())
    assert results["headline"] == {"x": 5, "twice x": 10}
    assert "01_good" in capsys.readouterr().out


@pytest.mark.notebooks
def test_cli_exits_nonzero_when_a_notebook_fails_and_leaves_other_folders_alone(notebook_dir, tmp_path, capsys):
    out = tmp_path / "out"
    (out / "01_good").mkdir(parents=True)
    (out / "01_good" / "keep.txt").write_text("earlier run")
    (out / "02_bad").mkdir()
    (out / "02_bad" / "earlier.txt").write_text("earlier run")
    code = study.main(["--notebook-dir", str(notebook_dir), "-n", "02_bad", "-o", str(out), "-q"])
    printed = capsys.readouterr().out
    assert code == 1
    assert "FAILED" in printed and "x must be positive" in printed
    assert (out / "01_good" / "keep.txt").is_file(), "a notebook that did not run keeps its folder"
    # the failed run replaced 02_bad/: the folder holds that run only
    assert sorted(p.name for p in (out / "02_bad").iterdir()) == ["02_bad.html", "02_bad.ipynb", "02_bad_review.html"]


@pytest.mark.notebooks
def test_rerun_replaces_the_notebook_folder_whether_ok_or_failed(tmp_path, make_notebook):
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "03_partial.ipynb", PARTIAL)
    out = tmp_path / "out"
    for name in ("01_good", "03_partial"):  # an earlier successful run of each
        (out / name).mkdir(parents=True)
        (out / name / "results.json").write_text('{"notebook": "%s", "headline": {"old": 1}}' % name)
        (out / name / "old.png").write_bytes(b"earlier run")
    runs = {r.name: r for r in study.run_study(output_dir=out, quiet=True, notebook_dir=folder)}

    assert runs["01_good"].ok and runs["01_good"].headline == {"x": 1, "twice x": 2}
    assert sorted(p.name for p in (out / "01_good").iterdir()) == [
        "01_good.html", "01_good.ipynb", "01_good_review.html", "line.png", "results.json"]
    partial = runs["03_partial"]
    assert partial.status == "failed" and partial.error == "RuntimeError: failed after drawing"
    # the failed run's notebook, report and figure; no results.json or figure of the earlier run
    assert sorted(p.name for p in (out / "03_partial").iterdir()) == [
        "03_partial.html", "03_partial.ipynb", "03_partial_review.html", "new.png"]
    assert partial.paths["figures"] == [out / "03_partial" / "new.png"] and "results" not in partial.paths
    assert "failed after drawing" in (out / "03_partial" / "03_partial.html").read_text()
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    assert manifest["03_partial"]["results"] is None
    assert manifest["03_partial"]["html"] == "03_partial/03_partial.html"
    index = (out / "index.html").read_text()
    assert "<th>old</th>" not in index and "results.json is from an earlier run" not in index
    assert "no results.json" in index
    assert sorted(p.name for p in out.iterdir()) == ["01_good", "03_partial", "index.html", study_pages.MANIFEST_FILE]


@pytest.mark.notebooks
def test_file_in_place_of_a_notebook_folder_fails_only_that_notebook(notebook_dir, tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "02_bad").write_text("someone's file")
    code = study.main(["--notebook-dir", str(notebook_dir), "-o", str(out), "-q"])
    printed = capsys.readouterr().out
    assert code == 1
    assert (out / "02_bad").read_text() == "someone's file", "the file is left alone"
    assert (out / "01_good" / "results.json").is_file(), "the other notebook ran"
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    assert manifest["01_good"]["status"] == "ok"
    assert manifest["02_bad"]["status"] == "failed" and manifest["02_bad"]["html"] is None
    assert f"{out / '02_bad'} is a file, not a folder" in manifest["02_bad"]["error"]
    assert "02_bad FAILED" in printed and f"{out / '02_bad'} is a file" in printed
    assert "x must be positive" not in printed, "02_bad was not run"


@pytest.mark.notebooks
def test_ctrl_c_records_the_finished_notebooks_and_exits_130(tmp_path, make_notebook):
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_stop.ipynb", STOP)
    make_notebook(folder / "03_later.ipynb", GOOD)
    out = tmp_path / "out"
    result = run_cli("--notebook-dir", folder, "-o", out, "-q", "-j", "1")  # serial: the kernel's parent is the runner
    assert result.returncode == 130, result
    assert "Traceback" not in result.stderr + result.stdout, result.stderr
    assert result.stderr.strip().splitlines() == [
        f"interrupted: study stopped; 1 notebook of this run finished; every notebook's last run is in {out / 'index.html'}"]
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    assert sorted(manifest) == ["01_good", "02_stop"], "03_later never started"
    assert manifest["01_good"]["status"] == "ok"
    assert manifest["02_stop"]["status"] == "failed" and manifest["02_stop"]["error"] == "interrupted"
    index = (out / "index.html").read_text()
    assert "02_stop" in index and "interrupted" in index and "twice x" in index
    # the interrupted run's partial notebook is in its folder, which names no temporary folder
    executed = (out / "02_stop" / "02_stop.ipynb").read_text()
    assert ".running-" not in executed
    printed = ["".join(o.get("text", "")) for c in json.loads(executed)["cells"] for o in c.get("outputs", [])]
    assert "started\n" in printed and "never printed\n" not in printed
    assert sorted(p.name for p in out.iterdir()) == ["01_good", "02_stop", "index.html", study_pages.MANIFEST_FILE]


# --------------------------------------------------------------------------
# -j: notebooks in parallel on dask workers
# --------------------------------------------------------------------------
def _listing(folder: Path) -> dict[str, list[str]]:
    return {p.name: sorted(q.name for q in p.iterdir()) if p.is_dir() else None for p in sorted(folder.iterdir())}


def _index_rows(out: Path) -> list[str]:
    """index.html's rows without the times (finished, seconds) that differ between runs."""
    rows = [line for line in (out / "index.html").read_text().splitlines() if line.startswith("<tr")]
    return [re.sub(r'<td class="num">[^<]*</td><td>[^<]*</td>', "", row) for row in rows]


@pytest.mark.notebooks
def test_parallel_run_gives_the_serial_runs_outputs(notebook_dir, study_run, tmp_path, capsys):
    serial_out, serial = study_run
    out = tmp_path / "out"
    code = study.main(["--notebook-dir", str(notebook_dir), "-o", str(out), "-j", "2"])
    printed = capsys.readouterr().out
    assert code == 1, "02_bad fails, as in the serial run"
    assert "running 2 notebooks, up to 2 at a time (-j 2)" in printed
    assert "01_good ok in" in printed and "02_bad FAILED after" in printed and "x must be positive" in printed
    summary = printed[printed.index("\nnotebook  "):].splitlines()
    assert [line.split()[:2] for line in summary[2:4]] == [["01_good", "ok"], ["02_bad", "failed"]], summary
    assert _listing(out) == _listing(serial_out)
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    expected = json.loads((serial_out / study_pages.MANIFEST_FILE).read_text())
    for record in (*manifest.values(), *expected.values()):
        del record["seconds"], record["finished"]
    assert manifest == expected
    assert _index_rows(out) == _index_rows(serial_out)
    assert json.loads((out / "01_good" / "results.json").read_text())["headline"] == serial["01_good"].headline
    assert ".running-" not in (out / "01_good" / "01_good.ipynb").read_text()


KERNEL_VARIABLES = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MALLOC_TRIM_THRESHOLD_", "PYTHONHASHSEED")
SEEN_VARIABLES = (*KERNEL_VARIABLES, "MALLOC_TOP_PAD_", "MALLOC_MMAP_THRESHOLD_")
TIMED = (  # records when it ran, in which process (the kernel's parent: the runner or a worker), its environment
    "import json, os, pathlib, time\n"
    "start = time.time()\n"
    "time.sleep(2)\n"
    "found = sorted(p.parent.name for p in pathlib.Path(output_dir).parent.glob('*/results.json'))\n"
    "from suspension_helpers.notebook_outputs import write_results\n"
    "write_results(output_dir, pathlib.Path(output_dir).name, {'headline': {'x': 1},\n"
    "    'start': start, 'end': time.time(), 'parent': os.getppid(), 'found': found,\n"
    f"    'environment': {{name: os.environ.get(name) for name in {SEEN_VARIABLES!r}}}}})"
)


@pytest.mark.notebooks
def test_parallel_notebooks_run_at_once_and_a_study_reader_runs_last(tmp_path, make_notebook):
    folder = tmp_path / "nb"
    for name in ("01_a", "02_b"):
        make_notebook(folder / f"{name}.ipynb", [("code", 'output_dir = "."', ["parameters"]), ("code", TIMED)])
    make_notebook(folder / "03_reader.ipynb",
                  [("code", 'output_dir = "."\ndesigns_from = "references"', ["parameters"]), ("code", TIMED)])
    out = tmp_path / "out"
    runs = study.run_study(output_dir=out, quiet=True, notebook_dir=folder, jobs=2,
                           overrides={"designs_from": "study"})
    assert [r.name for r in runs] == ["01_a", "02_b", "03_reader"] and all(r.ok for r in runs), runs
    results = {r.name: json.loads(r.paths["results"].read_text()) for r in runs}
    a, b, reader = results["01_a"], results["02_b"], results["03_reader"]
    assert a["start"] < b["end"] and b["start"] < a["end"], "01 and 02 ran at the same time"
    assert len({a["parent"], b["parent"], os.getpid()}) == 3, "in two worker processes, not in this one"
    assert reader["start"] >= max(a["end"], b["end"]), "the notebook reading the study's results ran last"
    assert reader["found"] == ["01_a", "02_b"]
    assert runs[2].parameters == {"designs_from": "study"}
    # the kernels see this process's environment, not the one dask gives its workers, with
    # 64 MB at the top of malloc's heap and a 32 MB mmap threshold unless this process sets its
    # own (engine.MALLOC_ENVIRONMENT)
    expected = {name: os.environ.get(name) for name in KERNEL_VARIABLES}
    expected["MALLOC_TOP_PAD_"] = os.environ.get("MALLOC_TOP_PAD_", str(64 * 2**20))
    expected["MALLOC_MMAP_THRESHOLD_"] = os.environ.get("MALLOC_MMAP_THRESHOLD_", str(32 * 2**20))
    assert a["environment"] == expected


STOP_PARALLEL = [  # Ctrl-C in the terminal: SIGINT to the runner's process group (kernels have their own)
    ("code", 'output_dir = "."', ["parameters"]),
    ("code", "import os, pathlib, signal, time\n"
             "marker = pathlib.Path(output_dir).parent / 'slow-started'\n"
             "deadline = time.time() + 60\n"
             "while not marker.exists() and time.time() < deadline:\n"
             "    time.sleep(0.1)\n"
             "os.killpg(os.getpgid(os.getppid()), signal.SIGINT)\n"
             "time.sleep(60)"),
    ("code", 'print("never printed")'),
]
SLOW = [
    ("code", 'output_dir = "."', ["parameters"]),
    # the print in a cell of its own: the runner has its output before the marker exists
    # (in one cell with the marker, a Ctrl-C could overtake the output on a loaded machine)
    ("code", "import pathlib, time\nprint('started')"),
    ("code", "(pathlib.Path(output_dir).parent / 'slow-started').touch()\ntime.sleep(60)"),
    ("code", 'print("never printed")'),
]


@pytest.mark.notebooks
def test_ctrl_c_with_parallel_notebooks_stops_every_running_one(tmp_path, make_notebook):
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_stop.ipynb", STOP_PARALLEL)
    make_notebook(folder / "03_slow.ipynb", SLOW)
    make_notebook(folder / "04_later.ipynb", GOOD)
    out = tmp_path / "out"
    start = time.perf_counter()
    # in a process group of its own, as a terminal's foreground job
    runner = subprocess.Popen([sys.executable, "-m", "suspension_helpers.study", "--notebook-dir", str(folder),
                               "-o", str(out), "-q", "-j", "2"], cwd=REPO, start_new_session=True, preexec_fn=_default_sigint,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        stdout, stderr = runner.communicate(timeout=120)
    finally:
        if runner.poll() is None:
            os.killpg(runner.pid, signal.SIGKILL)
            runner.wait()
    assert time.perf_counter() - start < 50, "the sleeping notebooks were stopped, not waited for"
    assert runner.returncode == 130, (stdout, stderr)
    assert "Traceback" not in stdout + stderr, stderr
    # jupyter_client interrupts every kernel it shuts down; one busy with a message then logs
    # "[IPKernelApp] ERROR | KeyboardInterrupt caught in kernel" (serial runs too): not ours
    ours = [line for line in stderr.strip().splitlines() if not line.startswith("[IPKernelApp] ")]
    assert ours == [f"interrupted: study stopped; 1 notebook of this run finished; every notebook's last run is in {out / 'index.html'}"], stderr
    manifest = json.loads((out / study_pages.MANIFEST_FILE).read_text())
    assert sorted(manifest) == ["01_good", "02_stop", "03_slow"], "04_later never started"
    assert manifest["01_good"]["status"] == "ok"
    for name in ("02_stop", "03_slow"):
        assert manifest[name]["status"] == "failed" and manifest[name]["error"] == "interrupted", name
    executed = (out / "03_slow" / "03_slow.ipynb").read_text()
    printed = ["".join(o.get("text", "")) for c in json.loads(executed)["cells"] for o in c.get("outputs", [])]
    assert "started\n" in printed and "never printed\n" not in printed
    assert ".running-" not in executed
    assert sorted(p.name for p in out.iterdir()) == [
        "01_good", "02_stop", "03_slow", "index.html", "slow-started", study_pages.MANIFEST_FILE]
    deadline = time.monotonic() + 10
    while _live_in_group(runner.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not _live_in_group(runner.pid), "no worker of the runner's process group is left"


def _start_slow_run(folder: Path, out: Path, temporary: Path | None = None) -> subprocess.Popen:
    """``study -n 02_slow`` in a session of its own (its temporary files in *temporary*),
    returned once its notebook is running."""
    env = {**os.environ, **({"TMPDIR": str(temporary)} if temporary else {})}
    runner = subprocess.Popen([sys.executable, "-m", "suspension_helpers.study", "--notebook-dir", str(folder),
                               "-n", "02_slow", "-o", str(out), "-q", "-j", "1"], cwd=REPO,
                              start_new_session=True, preexec_fn=_default_sigint, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env=env)
    deadline = time.monotonic() + 90
    while not (out / "slow-started").exists():
        if runner.poll() is not None or time.monotonic() > deadline:
            runner.kill()
            pytest.fail(f"the slow notebook did not start: {runner.communicate()}")
        time.sleep(0.1)
    return runner


def _kill(runner: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(runner.pid, signal.SIGKILL)
    runner.communicate()


@pytest.mark.notebooks
def test_a_killed_run_leaves_nothing_the_next_run_does_not_remove(tmp_path, make_notebook):
    """Issue 22: a SIGKILLed runner left kernel connection files in /tmp and its hidden
    `.running-*` folder, which survived a later successful run, and index.html had no trace of
    the run that died. Now the connection file is inside the run's folder, the next run removes
    that folder, and the index says the notebook's run did not finish."""
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_slow.ipynb", SLOW)
    out = tmp_path / "out"
    temporary = tmp_path / "tmp"          # the runner's TMPDIR (jupyter_client's default place)
    temporary.mkdir()
    runner = _start_slow_run(folder, out, temporary)
    (running,) = out.glob(".02_slow.running-*")
    assert list(running.glob("kernel-*.json")), "the kernel's connection file is in the run's folder"
    _kill(runner)
    assert list(temporary.glob("*.json")) == [], "no connection file in the temporary folder"
    assert json.loads((out / study_pages.MANIFEST_FILE).read_text())["02_slow"].keys() == {"unfinished"}

    result = run_cli("--notebook-dir", folder, "-n", "01_good", "-o", out, "-q", "-j", "1")
    assert result.returncode == 0, result
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")], "the killed run's folder is gone"
    index = (out / "index.html").read_text()
    row = next(line for line in index.splitlines() if "<td>02_slow</td>" in line)
    assert "did not finish" in row and "was killed" in row and "no run of it has finished" in row, row
    assert "<td>01_good</td>" in index


@pytest.mark.notebooks
def test_a_killed_parallel_run_leaves_nothing_in_the_temporary_folder(tmp_path, make_notebook):
    """-j 2: dask's workers keep their scratch folders in OUTPUT_DIR/.dask-scratch (not in
    /tmp/dask-scratch-space, which a SIGKILL left behind), so after a kill the temporary
    folder holds nothing of the run, and the next run into the folder removes the rest."""
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_slow.ipynb", SLOW)
    make_notebook(folder / "03_slow.ipynb", SLOW)
    out, temporary = tmp_path / "out", tmp_path / "tmp"
    temporary.mkdir()
    runner = subprocess.Popen([sys.executable, "-m", "suspension_helpers.study", "--notebook-dir", str(folder),
                               "-n", "02", "-n", "03", "-o", str(out), "-q", "-j", "2"], cwd=REPO,
                              start_new_session=True, preexec_fn=_default_sigint, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                              text=True, env={**os.environ, "TMPDIR": str(temporary)})
    deadline = time.monotonic() + 120
    while len(list(out.glob(".0*.running-*/kernel-*.json"))) < 2:
        if runner.poll() is not None or time.monotonic() > deadline:
            _kill(runner)
            pytest.fail("the two slow notebooks did not start")
        time.sleep(0.1)
    _kill(runner)
    time.sleep(2)                              # the kernels notice their parent is gone
    assert list(temporary.iterdir()) == [], sorted(p.name for p in temporary.rglob("*"))
    assert (out / ".dask-scratch").is_dir()
    assert run_cli("--notebook-dir", folder, "-n", "01_good", "-o", out, "-q").returncode == 0
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")]


@pytest.mark.notebooks
def test_a_second_run_into_a_folder_in_use_is_refused(tmp_path, make_notebook):
    """Two runs into one folder used to replace each other's files silently."""
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    make_notebook(folder / "02_slow.ipynb", SLOW)
    out = tmp_path / "out"
    runner = _start_slow_run(folder, out)
    try:
        second = run_cli("--notebook-dir", folder, "-n", "01_good", "-o", out, "-q", "-j", "1")
    finally:
        _kill(runner)
    assert second.returncode == 2, second
    assert_one_error_line(second.stderr, f"output folder {out} is in use by another study run")
    assert not (out / "01_good").exists(), "the second run ran nothing"
    # the lock went with the killed runner: the folder can be used again at once
    assert run_cli("--notebook-dir", folder, "-n", "01_good", "-o", out, "-q", "-j", "1").returncode == 0


def _live_in_group(pgid: int) -> list[int]:
    """The live (not zombie) processes of process group *pgid*."""
    import psutil

    found = []
    for process in psutil.process_iter():
        with contextlib.suppress(psutil.Error, OSError):
            if os.getpgid(process.pid) == pgid and process.status() != psutil.STATUS_ZOMBIE:
                found.append(process.pid)
    return found


@pytest.mark.parametrize("value", ["0", "-2", "two"])
def test_bad_jobs_is_rejected(notebook_dir, tmp_path, capsys, value):
    with pytest.raises(SystemExit) as exit_:
        study.main(["--notebook-dir", str(notebook_dir), "-o", str(tmp_path / "out"), "-j", value])
    assert exit_.value.code == 2
    assert f"argument -j/--jobs: must be a whole number of notebooks at a time, at least 1; got {value!r}" \
        in capsys.readouterr().err
    with pytest.raises(notebook_parameters.StudyError, match="jobs"):
        study.run_study(notebook_dir=notebook_dir, output_dir=tmp_path / "out", jobs=0)
    assert not (tmp_path / "out").exists()


# --------------------------------------------------------------------------
# errors before anything runs
# --------------------------------------------------------------------------
def test_output_dir_that_is_a_file_is_rejected(notebook_dir, tmp_path, capsys):
    out = tmp_path / "out"
    out.write_text("a file")
    code = study.main(["--notebook-dir", str(notebook_dir), "-o", str(out), "-q"])
    assert code == 2
    assert_one_error_line(capsys.readouterr().err, out, "is a file, not a folder")
    assert out.read_text() == "a file"


def test_read_only_output_dir_is_rejected(notebook_dir, tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    out.chmod(0o555)
    try:
        result = run_cli("--notebook-dir", notebook_dir, "-o", out, "-q", drop_root_powers=True)
    finally:
        out.chmod(0o755)
    assert result.returncode == 2, result
    assert_one_error_line(result.stderr, f"output folder {out} is not writable", "Permission denied")
    assert list(out.iterdir()) == [], "nothing was run"


@pytest.mark.parametrize(
    "content, problem",
    [
        (None, "no such file"),
        ("seed: 3\n  alpha: [1, 2\n", "not valid YAML: "),
        ("- seed\n- 3\n", "expected a mapping of parameter: value, got a list"),
    ],
    ids=["missing", "malformed", "not-a-mapping"],
)
def test_bad_parameter_file_is_one_line_error(notebook_dir, tmp_path, capsys, content, problem):
    params = tmp_path / "params.yaml"
    if content is not None:
        params.write_text(content)
    out = tmp_path / "out"
    code = study.main(["--notebook-dir", str(notebook_dir), "-f", str(params), "-o", str(out)])
    assert code == 2
    assert_one_error_line(capsys.readouterr().err, f"parameters file {params}: {problem}")
    assert not out.exists(), "nothing may run or be written"


def test_malformed_yaml_says_where(tmp_path):
    params = tmp_path / "params.yaml"
    params.write_text("seed: 3\nalpha: [1, 2\n")
    with pytest.raises(notebook_parameters.StudyError, match=r"line 3, column 1"):
        notebook_parameters.load_parameter_file(params)


def test_cli_value_that_is_not_yaml_is_one_line_error(notebook_dir, tmp_path, capsys):
    code = study.main(["--notebook-dir", str(notebook_dir), "-p", "x", "[1,", "-o", str(tmp_path / "o")])
    assert code == 2
    assert_one_error_line(capsys.readouterr().err, "-p x [1,: not a YAML value")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize(
    "content, problem",
    [
        ("not json at all", "is not a notebook: not valid JSON"),
        ("[1, 2]", "is not a notebook: its JSON is a list, not an object"),
        ('{"nbformat": 4, "nbformat_minor": 5, "cells": []}', "is not a valid notebook: "),
        (None, "its parameters cell is not valid Python (line 2"),
    ],
    ids=["not-json", "json-list", "not-a-notebook", "parameters-syntax-error"],
)
def test_unreadable_notebook_is_one_line_error_before_running(tmp_path, make_notebook, capsys, content, problem):
    folder = tmp_path / "nb"
    make_notebook(folder / "01_good.ipynb", GOOD)
    broken = folder / "07_broken.ipynb"
    if content is None:
        make_notebook(broken, [("code", 'output_dir = "."\nx = (', ["parameters"])])
    else:
        broken.write_text(content)
    out = tmp_path / "out"
    code = study.main(["--notebook-dir", str(folder), "-o", str(out), "-q"])
    assert code == 2
    assert_one_error_line(capsys.readouterr().err, f"{broken}", problem)
    assert not out.exists(), "nothing may run or be written"


def test_unknown_parameter_is_rejected_before_running(notebook_dir, tmp_path):
    out = tmp_path / "out"
    with pytest.raises(notebook_parameters.StudyError, match="no_such_parameter"):
        study.run_study(overrides={"no_such_parameter": 1}, output_dir=out, quiet=True, notebook_dir=notebook_dir)
    assert not out.exists(), "nothing may run or be written"


def test_parameter_of_unselected_notebook_is_rejected(notebook_dir, tmp_path):
    # x belongs to 01_good only
    with pytest.raises(notebook_parameters.StudyError, match="'x'"):
        study.run_study(notebooks=["02"], overrides={"x": 3}, output_dir=tmp_path, notebook_dir=notebook_dir)


def test_cli_rejects_unknown_parameter(notebook_dir, tmp_path, capsys):
    code = study.main(["--notebook-dir", str(notebook_dir), "-p", "nope", "1", "-o", str(tmp_path / "o")])
    assert code == 2
    assert "nope" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()


def test_unknown_notebook_lists_available(notebook_dir):
    with pytest.raises(notebook_parameters.StudyError) as info:
        study.run_study(notebooks=["07_missing"], notebook_dir=notebook_dir)
    assert "07_missing" in str(info.value)
    assert "01_good" in str(info.value) and "02_bad" in str(info.value)


def test_output_dir_cannot_be_overridden(notebook_dir):
    with pytest.raises(notebook_parameters.StudyError, match="output_dir"):
        study.run_study(overrides={"output_dir": "/tmp/x"}, notebook_dir=notebook_dir)


def test_update_references_refuses_overrides(notebook_dir, capsys):
    code = study.main(["--notebook-dir", str(notebook_dir), "-p", "x", "2", "--update-references"])
    assert code == 2
    assert "default parameters" in capsys.readouterr().err


# --------------------------------------------------------------------------
# parameter types, suggestions, --list: all decided before any kernel starts
# --------------------------------------------------------------------------
TYPED = [
    ("code",
     'output_dir = "."\nseed = 2024\nalpha = 10000.0\nlog_genes = False\ncomfort = "weighted"\n'
     'wheel_constraint = None\nrear_spring = "3800"\nroad_speed = 2.5\nvehicle = {}\n'
     'weights = [1, 2]\nlabel = "plain"\nanything = None\nrandom_class = "C"',
     ["parameters"]),
    ("code", 'raise RuntimeError("typed notebooks are never run")'),
]
OTHER = [
    ("code", 'output_dir = "."\nseed = 1\nroad_height = 0.1', ["parameters"]),
    ("code", 'raise RuntimeError("typed notebooks are never run")'),
]


@pytest.fixture(scope="module")
def typed_dir(tmp_path_factory, make_notebook):
    folder = tmp_path_factory.mktemp("typed")
    make_notebook(folder / "01_typed.ipynb", TYPED)
    make_notebook(folder / "02_other.ipynb", OTHER)
    return folder


def refused_before_running(capsys, folder, tmp_path, *args):
    """Run the CLI in-process; return its one error line after checking exit status 2, that it
    took under 2 s (no kernel started) and that no output folder was created."""
    out = tmp_path / "out"
    start = time.perf_counter()
    code = study.main(["--notebook-dir", str(folder), "-o", str(out), "-q", *map(str, args)])
    elapsed = time.perf_counter() - start
    err = capsys.readouterr().err
    assert code == 2, err
    assert elapsed < 2.0, f"took {elapsed:.1f} s: a kernel was started?"
    assert not out.exists(), "nothing may run or be written"
    assert_one_error_line(err)
    return err.strip()


def test_list_honours_selection_and_shows_types_and_allowed_values(typed_dir, capsys):
    assert study.main(["--notebook-dir", str(typed_dir), "--list", "-n", "01"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "01_typed" and "02_other" not in lines
    for expected in (
        "    seed = 2024  (int)",
        "    alpha = 10000.0  (float)",
        "    log_genes = False  (bool)",
        "    comfort = 'weighted'  (str, one of 'weighted', 'unweighted')",
        "    wheel_constraint = None  (None or one of 'printed', 'road', 'off'; None: each variant's own)",
        "    road_speed = 2.5  (float, in [0.1, 70] m/s)",
        "    weights = [1, 2]  (list)",
        "    label = 'plain'  (str)",
        "    anything = None  (None)",
        "    random_class = 'C'  (str, one of 'A', 'B', 'C', 'D', 'E', 'F', 'G', 'H'; ISO 8608; None: the bump alone)",
    ):
        assert expected in lines, (expected, lines)
    assert any(line.startswith("    rear_spring = '3800'  (str, one of '3800', '38000'") for line in lines), lines
    assert any(line.startswith("    vehicle = {}  (dict") for line in lines), lines
    assert study.main(["--notebook-dir", str(typed_dir), "--list"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert "01_typed" in listed and "02_other" in listed
    assert "    road_height = 0.1  (float, in [0.001, 0.5] m)" in listed


def test_list_of_an_unknown_notebook_is_an_error(typed_dir, capsys):
    assert study.main(["--notebook-dir", str(typed_dir), "--list", "-n", "01_typd"]) == 2
    assert_one_error_line(capsys.readouterr().err, "unknown notebook '01_typd'; did you mean '01_typed'?")


@pytest.mark.parametrize(
    "name, text, message",
    [
        ("seed", "7.5", "01_typed: parameter 'seed' must be an int (its default is 2024); got 7.5 (float)"),
        ("seed", "true", "01_typed: parameter 'seed' must be an int (its default is 2024); got True (bool)"),
        ("alpha", "yes", "01_typed: parameter 'alpha' must be a number (int or float) (its default is 10000.0); "
                         "got True (bool)"),
        ("alpha", "lots", "parameter 'alpha' must be a number (int or float) (its default is 10000.0); got 'lots' (str)"),
        ("log_genes", "1", "01_typed: parameter 'log_genes' must be a bool (true or false) (its default is False); "
                           "got 1 (int)"),
        ("vehicle", "3", "01_typed: parameter 'vehicle' must be a mapping (dict) (its default is {}); got 3 (int)"),
        ("weights", "{a: 1}", "01_typed: parameter 'weights' must be a list (its default is [1, 2]); got {'a': 1} (dict)"),
        ("label", "7", "01_typed: parameter 'label' must be a string (its default is 'plain'); got 7 (int)"),
        ("wheel_constraint", "roads", "01_typed: parameter 'wheel_constraint' must be one of 'printed', 'road', 'off' "
                                      "or None (its default is None); got 'roads' (str)"),
        ("comfort", "null", "01_typed: parameter 'comfort' must be one of 'weighted', 'unweighted' "
                            "(its default is 'weighted'); got None (None)"),
        ("rear_spring", "380", "01_typed: parameter 'rear_spring' must be one of '3800', '38000'"),
        ("random_class", "c", "01_typed: parameter 'random_class' must be one of 'A', 'B', 'C', 'D', 'E', "
                              "'F', 'G', 'H' or None (its default is 'C'); got 'c' (str)"),
    ],
)
def test_wrong_parameter_type_is_rejected_before_running(typed_dir, tmp_path, capsys, name, text, message):
    line = refused_before_running(capsys, typed_dir, tmp_path, "-n", "01", "-p", name, text)
    assert message in line, line


def test_wrong_type_names_every_notebook_it_reaches(typed_dir, tmp_path, capsys):
    line = refused_before_running(capsys, typed_dir, tmp_path, "-p", "seed", "1.5")
    assert line == "error: 01_typed: parameter 'seed' must be an int (its default is 2024); got 1.5 (float); " \
                   "02_other: parameter 'seed' must be an int (its default is 1); got 1.5 (float)"


def test_wrong_type_in_a_parameter_file_section_is_rejected_before_running(typed_dir, tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_text("02_other:\n  road_height: high\n")
    line = refused_before_running(capsys, typed_dir, tmp_path, "-f", params)
    assert "02_other: parameter 'road_height' must be a number (int or float) (its default is 0.1); " \
           "got 'high' (str)" in line


def test_accepted_types(typed_dir):
    available = notebook_parameters.discover_notebooks(typed_dir)
    typed = [nb for nb in available if nb.name == "01_typed"]
    assert typed[0].defaults["seed"] == 2024 and typed[0].defaults["wheel_constraint"] is None
    resolved = notebook_parameters.resolve_parameters(typed, available, [
        {"seed": "not an int", "alpha": True},   # a later layer wins: only the final value is checked
        {"seed": 7, "alpha": 3, "road_speed": 1, "log_genes": True, "comfort": "unweighted",
         "wheel_constraint": None, "rear_spring": 38000, "vehicle": {"ms": 300}, "weights": [],
         "label": "other", "anything": {"x": [1]}},
    ])["01_typed"]
    assert resolved == {"seed": 7, "alpha": 3, "road_speed": 1, "log_genes": True, "comfort": "unweighted",
                        "wheel_constraint": None, "rear_spring": "38000", "vehicle": {"ms": 300}, "weights": [],
                        "label": "other", "anything": {"x": [1]}}
    assert type(resolved["alpha"]) is int, "an int is passed as it is where a float is expected"
    assert notebook_parameters.resolve_parameters(typed, available, {"wheel_constraint": "road"})["01_typed"] == {
        "wheel_constraint": "road"}
    assert notebook_parameters.resolve_parameters(typed, available, {"random_class": None})["01_typed"] == {
        "random_class": None}, "None: the bump alone"


def test_unknown_parameter_suggests_the_closest(typed_dir, tmp_path, capsys):
    line = refused_before_running(capsys, typed_dir, tmp_path, "-p", "road_sped", "1")
    assert line == "error: no selected notebook has a parameter 'road_sped'; did you mean 'road_speed'?"
    line = refused_before_running(capsys, typed_dir, tmp_path, "-p", "zzz", "1", "-n", "02")
    assert line == "error: no selected notebook has a parameter 'zzz' (their parameters: seed, road_height)"
    line = refused_before_running(capsys, typed_dir, tmp_path, "-p", "road_speed", "1", "-n", "02")
    assert line == ("error: no selected notebook has a parameter 'road_speed' "
                    "(it is a parameter of 01_typed; select with -n)")


def test_unknown_notebook_suggests_the_closest(typed_dir, tmp_path, capsys):
    line = refused_before_running(capsys, typed_dir, tmp_path, "-n", "01_typd")
    assert line == "error: unknown notebook '01_typd'; did you mean '01_typed'? (available: 01_typed, 02_other)"
    line = refused_before_running(capsys, typed_dir, tmp_path, "-n", "othr")
    assert "unknown notebook 'othr'; did you mean '02_other'?" in line
    line = refused_before_running(capsys, typed_dir, tmp_path, "-n", "9")
    assert line == "error: unknown notebook '9' (available: 01_typed, 02_other)"


def test_unknown_names_in_a_parameter_file_suggest_the_closest(typed_dir, tmp_path, capsys):
    params = tmp_path / "params.yaml"
    params.write_text("01_typd:\n  seed: 3\n")
    line = refused_before_running(capsys, typed_dir, tmp_path, "-f", params)
    assert "section '01_typd' names no notebook; did you mean '01_typed'? (available: 01_typed, 02_other)" in line
    params.write_text("02_other:\n  sed: 3\n")
    line = refused_before_running(capsys, typed_dir, tmp_path, "-f", params)
    assert line == "error: 02_other has no parameter 'sed'; did you mean 'seed'?"


# --------------------------------------------------------------------------
# make lab
# --------------------------------------------------------------------------
def _make_lab(fake_venv: Path, as_user: int | None = None):
    command = ["make", "--no-print-directory", "lab", f"VENV={fake_venv}", "PYTHON=/bin/false", "VPY=/bin/false"]
    if as_user is not None:
        command = ["setpriv", f"--reuid={as_user}", f"--regid={as_user}", "--clear-groups", *command]
    return subprocess.run(command, capture_output=True, text=True, timeout=60, cwd=REPO)


@pytest.mark.skipif(shutil.which("make") is None, reason="needs make")
def test_make_lab_allows_root_only_as_root():
    with tempfile.TemporaryDirectory() as folder:
        fake_venv = Path(folder)
        fake_venv.chmod(0o755)
        (fake_venv / "bin").mkdir(mode=0o755)
        jupyter = fake_venv / "bin" / "jupyter"
        jupyter.write_text('#!/bin/sh\necho "ARGS:$*"\necho "CWD:$(pwd)"\n')
        jupyter.chmod(0o755)
        # an up-to-date stamp, so `venv` installs nothing (and could not: PYTHON/VPY are false)
        stamp = fake_venv / ".installed"
        stamp.touch()
        newest = max(time.time(), *((REPO / f).stat().st_mtime for f in ("requirements.txt", "pyproject.toml")))
        os.utime(stamp, (newest + 1, newest + 1))

        result = _make_lab(fake_venv)
        assert result.returncode == 0, result
        expected = "ARGS:lab --allow-root" if os.geteuid() == 0 else "ARGS:lab"
        assert expected in result.stdout.splitlines() and f"CWD:{REPO / 'notebooks'}" in result.stdout
        if os.geteuid() == 0 and shutil.which("setpriv"):
            result = _make_lab(fake_venv, as_user=65534)
            if result.returncode == 0:  # nobody may not be able to read the checkout
                assert "ARGS:lab" in result.stdout.splitlines(), result


# --------------------------------------------------------------------------
# parameters: values, files, precedence
# --------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, value",
    [("7", 7), ("1e4", 1e4), ("-2.5E-3", -2.5e-3), ("0.08", 0.08), ("lqr", "lqr"), ("true", True),
     ("[1, 2]", [1, 2]), ("'7'", "7")],
)
def test_parse_value(text, value):
    parsed = notebook_parameters.parse_value(text)
    assert parsed == value and type(parsed) is type(value)


def test_parameter_file_sections_and_precedence(tmp_path, make_notebook):
    folder = tmp_path / "nb"
    make_notebook(folder / "01_a.ipynb", [("code", 'output_dir = "."\nseed = 1\nalpha = 1.0', ["parameters"])])
    make_notebook(folder / "02_b.ipynb", [("code", 'output_dir = "."\nseed = 1', ["parameters"])])
    params = tmp_path / "params.yaml"
    params.write_text("seed: 3\nalpha: 1e4\n02_b:\n  seed: 4\n")
    available = notebook_parameters.discover_notebooks(folder)
    file_layer = notebook_parameters.load_parameter_file(params)
    assert notebook_parameters.resolve_parameters(available, available, file_layer) == {
        "01_a": {"seed": 3, "alpha": 1e4},
        "02_b": {"seed": 4},
    }
    # a later layer (-p on the command line) beats the file's sections
    assert notebook_parameters.resolve_parameters(available, available, [file_layer, {"seed": 9}]) == {
        "01_a": {"seed": 9, "alpha": 1e4},
        "02_b": {"seed": 9},
    }
    bad = tmp_path / "bad.yaml"
    bad.write_text("02_b:\n  alpha: 2\n")
    with pytest.raises(notebook_parameters.StudyError, match="02_b has no parameter 'alpha'"):
        notebook_parameters.resolve_parameters(available, available, notebook_parameters.load_parameter_file(bad))
    typo = tmp_path / "typo.yaml"
    typo.write_text("03_c:\n  seed: 2\n")
    with pytest.raises(notebook_parameters.StudyError, match="names no notebook"):
        notebook_parameters.resolve_parameters(available, available, notebook_parameters.load_parameter_file(typo))


# --------------------------------------------------------------------------
# references
# --------------------------------------------------------------------------
@pytest.mark.notebooks
def test_update_references(study_run, tmp_path):
    out, runs = study_run
    with pytest.raises(notebook_parameters.StudyError, match="02_bad"):
        references.update_references([runs["01_good"], runs["02_bad"]], repo_root=tmp_path)
    assert not (tmp_path / "data").exists(), "nothing is copied when a run failed"

    (tmp_path / "figures" / "01_good").mkdir(parents=True)
    (tmp_path / "figures" / "01_good" / "old.png").write_bytes(b"stale")
    changes = references.update_references([runs["01_good"]], repo_root=tmp_path)
    assert (tmp_path / "data" / "reference" / "01_good.json").read_bytes() == (out / "01_good" / "results.json").read_bytes()
    assert (tmp_path / "figures" / "01_good" / "line.png").read_bytes() == (out / "01_good" / "line.png").read_bytes()
    assert not (tmp_path / "figures" / "01_good" / "old.png").exists()
    assert sorted(changes) == sorted([
        "added data/reference/01_good.json",
        "added figures/01_good/line.png",
        "removed figures/01_good/old.png",
    ])
    # same results again (only the run metadata would differ): nothing changes
    assert references.update_references([runs["01_good"]], repo_root=tmp_path) == []
    # a changed headline is reported
    ref = tmp_path / "data" / "reference" / "01_good.json"
    data = json.loads(ref.read_text())
    data["headline"]["x"] = 0
    ref.write_text(json.dumps(data))
    (changed,) = references.update_references([runs["01_good"]], repo_root=tmp_path)
    assert changed.startswith("updated data/reference/01_good.json") and "x: 0 -> 1" in changed

    # a figure of another size (a new dpi) is an update, not an error
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(1, 1))
    ax.plot([0, 1])
    fig.savefig(tmp_path / "figures" / "01_good" / "line.png", dpi=50)
    plt.close(fig)
    assert references.update_references([runs["01_good"]], repo_root=tmp_path) == [
        "updated figures/01_good/line.png"]
    assert (tmp_path / "figures" / "01_good" / "line.png").read_bytes() == (out / "01_good" / "line.png").read_bytes()


@pytest.mark.notebooks
def test_update_references_changes_nothing_when_a_figure_cannot_be_read(study_run, tmp_path):
    out, runs = study_run
    references.update_references([runs["01_good"]], repo_root=tmp_path)
    ref = tmp_path / "data" / "reference" / "01_good.json"
    data = json.loads(ref.read_text())
    data["headline"]["x"] = 0
    ref.write_text(json.dumps(data))
    before = ref.read_bytes()
    (tmp_path / "figures" / "01_good" / "line.png").write_bytes(b"not a png")
    with pytest.raises(Exception):
        references.update_references([runs["01_good"]], repo_root=tmp_path)
    assert ref.read_bytes() == before, "the results were copied before the figures were checked"


# --------------------------------------------------------------------------
# notebook_outputs
# --------------------------------------------------------------------------
def test_write_results_converts_numpy_and_keeps_precision(tmp_path):
    value = 0.1 + 0.2  # 0.30000000000000004
    path = write_results(
        tmp_path / "o",
        "01_x",
        {"headline": {"rms": np.float64(value), "n": np.int64(3), "ok": np.bool_(True)},
         "series": np.array([1.5, 2.5]), "gains": (np.float32(0.5),)},
    )
    data = json.loads(path.read_text())
    assert data["notebook"] == "01_x"
    assert data["headline"] == {"rms": value, "n": 3, "ok": True}
    assert type(data["headline"]["n"]) is int and data["headline"]["rms"] == value
    assert data["series"] == [1.5, 2.5] and data["gains"] == [0.5]
    assert set(data["run"]) >= {"python", "numpy", "timestamp"}
    with pytest.raises(ValueError, match="headline"):
        write_results(tmp_path, "01_x", {"rms": 1.0})


def test_save_figure_is_reproducible(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "a", "fig")
    fig, ax = plt.subplots(figsize=(2, 2))  # the same figure again (save_figure may close it)
    ax.plot([0, 1], [1, 0])
    save_figure(fig, tmp_path / "b", "fig.png")
    plt.close("all")
    first, second = ((tmp_path / d / "fig.png").read_bytes() for d in ("a", "b"))
    assert first == second
    assert first.startswith(b"\x89PNG") and b"Software" not in first and b"matplotlib" not in first.lower()
    from matplotlib.image import imread

    assert imread(tmp_path / "a" / "fig.png").shape[:2] == (2 * FIGURE_DPI, 2 * FIGURE_DPI)  # 2 in


def test_parameter_names(tmp_path, make_notebook):
    path = make_notebook(
        tmp_path / "01_p.ipynb",
        [("code", "import os"), ("code", 'output_dir = "."\nseed: int = 3\na = b = 2.0', ["parameters"])],
    )
    assert parameter_names(path) == ["output_dir", "seed", "a", "b"]
    assert parameter_names(make_notebook(tmp_path / "02_none.ipynb", [("code", "x = 1")])) == []


def test_the_lines_a_dead_kernel_repeats_are_dropped_and_nothing_else():
    """After a Ctrl-C (or any kernel death) the run's own error says what happened; nbclient's
    "Kernel died while waiting for execute reply." and asyncio's "Task exception was never
    retrieved" for the abandoned cell task (a DeadKernelError) are not printed as well."""
    import logging

    from nbclient.exceptions import DeadKernelError

    notebook_run._quiet_repeated_kernel_death()
    notebook_run._quiet_repeated_kernel_death()                   # once a process, not twice
    assert sum(isinstance(f, notebook_run._RepeatedKernelDeath) for f in logging.getLogger("asyncio").filters) == 1

    def record(logger, message, exc=None):
        exc_info = (type(exc), exc, None) if exc else None
        return logging.getLogger(logger).makeRecord(logger, logging.ERROR, __file__, 1, message, (), exc_info)

    def kept(rec):
        return logging.getLogger(rec.name).filter(rec)

    assert not kept(record("papermill", "Kernel died while waiting for execute reply."))
    assert not kept(record("asyncio", "Task exception was never retrieved\nfuture: <Task ...>",
                           DeadKernelError("Kernel died")))
    assert kept(record("asyncio", "Task exception was never retrieved\nfuture: <Task ...>", ValueError("x")))
    assert kept(record("papermill", "Executing notebook with kernel: python3"))
    assert kept(record("asyncio", "Unclosed client session"))


def test_a_value_out_of_its_declared_range_is_refused_before_any_kernel(typed_dir, tmp_path, capsys):
    """`-p road_speed -5`: one error line naming the notebook, the parameter, its declared range
    and the value, exit status 2, no kernel started, and the previous output left as it was."""
    out = tmp_path / "out"
    (out / "01_typed").mkdir(parents=True)
    (out / "01_typed" / "results.json").write_text('{"headline": {"x": 1}}')
    before = sorted((p.relative_to(out), p.read_bytes()) for p in out.rglob("*") if p.is_file())
    start = time.perf_counter()
    code = study.main(["--notebook-dir", str(typed_dir), "-o", str(out), "-q", "-n", "01",
                       "-p", "road_speed", "-5"])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - start < 2.0, err
    assert_one_error_line(err, "error: 01_typed: parameter 'road_speed' must be a number in [0.1, 70] m/s "
                               "(its default is 2.5); got -5 (int)")
    assert sorted((p.relative_to(out), p.read_bytes()) for p in out.rglob("*") if p.is_file()) == before


@pytest.mark.parametrize("notebook, name, value, message", [
    ("01", "random_speed", "-1", "parameter 'random_speed' must be a number in [0.1, 70] m/s "
                                 "(its default is 20.0); got -1 (int)"),
    ("01", "random_length", "5e5", "parameter 'random_length' must be at most 40000 m at 20 m/s "
                                   "(2,000,000 samples of 1 ms); got 500000.0"),
    ("04", "random_length", "500", "parameter 'random_length' must be a number in [1000, 1e+06] m"),
    ("04", "road_seed", "-3", "parameter 'road_seed' must be an integer in [0, 2**32 - 1]"),
])
def test_values_random_class_null_leaves_unused_are_refused_before_any_kernel(tmp_path, capsys, notebook,
                                                                             name, value, message):
    """`-n 01 -p random_class null -p random_speed -1` used to exit 0 with the -1 ignored (issue
    22): the random road's values are checked whether or not random_class turns it off."""
    out = tmp_path / "out"
    start = time.perf_counter()
    code = study.main(["-n", notebook, "-o", str(out), "-q", "-p", "random_class", "null",
                       "-p", name, value])
    err = capsys.readouterr().err
    assert code == 2 and time.perf_counter() - start < 10.0, err   # generous: the machine is shared
    assert_one_error_line(err, message)
    assert not out.exists(), "refused before the output folder is made, so before any kernel"


def test_leftovers_of_a_killed_run_are_removed_and_a_named_or_previous_run_kept(tmp_path):
    """remove_leftovers: a `.running-*` folder no record names goes; one that study_runs.json
    names (a run that could not be moved into place) stays; a `.previous-*` folder goes, or is
    put back if the kill came between the two renames and the notebook's folder is missing."""
    out = tmp_path
    for name in (".01_a.running-1111", ".02_b.running-2222", ".03_c.previous-3333",
                 ".04_d.previous-4444", "04_d"):
        (out / name).mkdir()
    (out / ".index.html.writing").write_text("half")
    (out / study_pages.MANIFEST_FILE).write_text(json.dumps(
        {"02_b": {"status": "failed", "results": ".02_b.running-2222/results.json"}}))
    removed = notebook_run.remove_leftovers(out)
    assert sorted(removed) == [".01_a.running-1111", ".04_d.previous-4444", ".index.html.writing"]
    assert sorted(p.name for p in out.iterdir()) == [".02_b.running-2222", "03_c", "04_d",
                                                     study_pages.MANIFEST_FILE]
