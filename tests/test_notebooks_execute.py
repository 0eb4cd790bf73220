"""Execute every notebook headless at its default settings and check it against references.

The study runs once per session (papermill, population 100, 50 generations: no smoke mode; two
notebooks at a time) into a temporary folder. Then, per notebook:
* the optimised values and costs equal ``data/reference/<name>.json`` to ``RTOL`` (a seeded run
  on the pinned environment should repeat exactly; the tolerance absorbs another CPU's last-bit
  BLAS differences, see ``RTOL``; notebook 09's NSGA-II results to ``SEARCH_RTOL``),
* every figure matches ``figures/<name>/<figure>.png`` with
  ``matplotlib.testing.compare.compare_images`` at ``FIGURE_TOL`` (RMS of the pixel difference,
  0-255 scale), with the fixed style of ``suspension_helpers.plotting`` and the Agg/inline
  backend,
* both HTML reports exist and embed the figures.
Regenerate the references on purpose with ``make references`` (and say why in the commit).
"""
from __future__ import annotations

import html
import json
import math
from pathlib import Path

import pytest

pytestmark = pytest.mark.notebooks

NOTEBOOKS = ["01_passive_quarter_car", "02_ga_lqr_quarter_car", "03_ga_cb_quarter_car",
             "04_passive_full_car", "05_ga_lqr_full_car", "06_ga_cb_full_car",
             "07_designs_compared", "08_random_roads", "09_design_space", "10_explorer",
             "11_robustness", "12_real_actuators"]
# the notebooks that test claims of the paper (09 and 10 go beyond it: findings only)
CLAIM_NOTEBOOKS = NOTEBOOKS[:8]
# A seeded run on the pinned environment repeats to the last bit on one machine; another CPU's
# BLAS kernels (OpenBLAS picks them at run time) change the last bits, and an ill-conditioned
# result carries them further: 5e-9 measured between two machines on notebook 08's near-unstable
# printed design's a_w. NSGA-II's selection (notebook 09) follows last-bit differences of its
# objectives into another path: its hypervolumes moved by 5e-5 between the same two machines
# (its fronts are checked by figure too, and the notebook reports the spread over 5 seeds).
RTOL = 1e-7
SEARCH_RTOL = {"09_design_space": 1e-3}
FIGURE_TOL = 2.0
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def study(tmp_path_factory):
    from suspension_helpers.study import run_study

    out = tmp_path_factory.mktemp("study")
    runs = run_study(output_dir=out, quiet=True, jobs=2)      # outputs identical to jobs=1
    return out, {r.name: r for r in runs}


def _compare(actual, expected, where):
    if isinstance(expected, dict):
        assert isinstance(actual, dict), where
        assert set(actual) == set(expected), f"{where}: keys differ"
        for k in expected:
            _compare(actual[k], expected[k], f"{where}[{k!r}]")
    elif isinstance(expected, list):
        assert len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected)):
            _compare(a, e, f"{where}[{i}]")
    elif isinstance(expected, float):
        rtol = SEARCH_RTOL.get(where.split(".", 1)[0], RTOL)
        assert math.isclose(actual, expected, rel_tol=rtol, abs_tol=1e-12), \
            f"{where}: {actual!r} != reference {expected!r} (rtol {rtol:g})"
    else:
        assert actual == expected, f"{where}: {actual!r} != reference {expected!r}"


def test_all_notebooks_present():
    assert sorted(p.stem for p in (REPO / "notebooks").glob("*.ipynb")) == NOTEBOOKS


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_notebook_runs_and_matches_reference(study, name):
    out, runs = study
    run = runs[name]
    assert run.ok, f"{name} failed: {run.error} at {run.cell}"
    results = json.loads((out / name / "results.json").read_text())
    reference_file = REPO / "data" / "reference" / f"{name}.json"
    assert reference_file.exists(), f"missing {reference_file}: run `make references`"
    reference = json.loads(reference_file.read_text())
    for key in ("optimised", "cost", "paper_cost", "constraints", "metrics", "headline",
                "claims"):
        if key in reference:
            _compare(results[key], reference[key], f"{name}.{key}")
    assert results["parameters"] == reference["parameters"]


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_figures_match_baselines(study, name):
    from matplotlib.testing.compare import compare_images

    out, _ = study
    produced = sorted((out / name).glob("*.png"))
    baselines = sorted((REPO / "figures" / name).glob("*.png"))
    assert produced, f"{name} wrote no figures"
    assert [p.name for p in produced] == [b.name for b in baselines], \
        "figure set differs from figures/ (run `make references` if that is intended)"
    for png, base in zip(produced, baselines):
        diff = compare_images(str(base), str(png), tol=FIGURE_TOL, in_decorator=True)
        assert diff is None, f"{png.name}: RMS {diff['rms']:.2f} > {FIGURE_TOL}"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_every_figure_shown_is_a_saved_one(study, name):
    """A figure is shown as the image save_figure wrote (HTML with its alt text); a raw PNG
    output is a figure left open at the end of a cell, shown by the inline backend but in no
    file: notebook 04's random-road wheels figure was one."""
    import nbformat

    out, _ = study
    executed = nbformat.read(out / name / f"{name}.ipynb", as_version=4)
    raw = [k for k, cell in enumerate(executed.cells) if cell.cell_type == "code"
           for output in cell.get("outputs", []) if "image/png" in output.get("data", {})]
    assert raw == [], f"cells {raw} show figures that no file holds"


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_html_reports_written_with_figures(study, name):
    out, _ = study
    full = (out / name / f"{name}.html").read_text(encoding="utf-8")
    review = (out / name / f"{name}_review.html").read_text(encoding="utf-8")
    n_figures = len(list((out / name).glob("*.png")))
    assert full.count("data:image/png;base64") >= n_figures
    assert review.count("data:image/png;base64") >= n_figures
    setup = "suspension_helpers.notebook"     # the import of every notebook's first code cell
    assert setup in full and setup not in review                 # code cells only in full
    index = (out / "index.html").read_text(encoding="utf-8")
    assert f"{name}_review.html" in index


def _papermill_error(tmp_path, notebook, overrides):
    """Run notebook *notebook* with plain papermill, as in JupyterLab or a user's own batch run
    (no study runner, so no check before the kernel): the error it stops with."""
    import papermill
    from papermill.exceptions import PapermillExecutionError

    (path,) = (REPO / "notebooks").glob(f"{notebook}_*.ipynb")
    with pytest.raises(PapermillExecutionError) as caught:
        papermill.execute_notebook(str(path), str(tmp_path / path.name),
                                   parameters={**overrides, "output_dir": str(tmp_path)},
                                   cwd=str(path.parent), progress_bar=False, kernel_name="python3")
    return caught.value


# values the declarations judge: the runner refuses them before any kernel starts (issue 21),
# and each notebook's own check cell refuses them too when it runs without the runner
DECLARED_BAD = [
    ("01", {"road_speed": 1e6}, "parameter 'road_speed' must be a number in [0.1, 70] m/s"),
    ("02", {"bounds": {"kp": [1, 1e30]}}, "parameter 'bounds' for 'kp' must be [low, high] "
                                          "with low < high, both in [0, 1e6] N/m"),
    ("03", {"bounds": {"ks": [1000, 1.0e12], "kp": [1, 1.0e12]}},
     "parameter 'bounds' for 'ks' must be [low, high] with low < high, both in [100, 1e7] N/m"),
    ("02", {"population_size": 1}, "parameter 'population_size' must be an integer in [2, 10000]"),
    ("01", {"random_speed": 0.0}, "parameter 'random_speed' must be a number in [0.1, 70] m/s"),
    ("01", {"random_class": None, "random_speed": -1.0},
     "parameter 'random_speed' must be a number in [0.1, 70] m/s"),   # checked though unused
    ("08", {"road_classes": ["A", "I"]}, "parameter 'road_classes' must be a non-empty list of "
                                         "values of ('A', 'B', 'C', 'D', 'E', 'F', 'G', 'H')"),
    ("08", {"speeds": [10.0, 0.0]}, "parameter 'speeds' must be a non-empty list of numbers in "
                                    "[0.1, 70] m/s"),
    ("09", {"random_speed": 0.0}, "parameter 'random_speed' must be a number in [0.1, 70] m/s"),
    ("12", {"bandwidth": 0.0}, "parameter 'bandwidth' must be a number in [0.1, 1000] Hz"),
    ("12", {"force_limit": -5.0}, "parameter 'force_limit' must be a number in [1, 1e+06] N"),
    ("12", {"controller_rate": 5.0}, "parameter 'controller_rate' must be a number in [10, 10000] Hz"),
    ("12", {"c_max": 2e6}, "parameter 'c_max' must be a number in [0, 1e+06] N s/m"),
]
# values only the objects the notebook builds can judge: refused in the cell after the parameters
NOTEBOOK_BAD = [
    ("01", {"horizon": 1.0}, "parameter 'horizon' (1 s) must be longer than the time the last "
                             "wheel leaves the last bump (5.5 s)"),
    ("01", {"vehicle": {"ms": True}}, "parameter 'ms' (sprung mass) must be a number in "
                                      "[10, 50000] kg; got True"),
    ("01", {"random_length": 5e5}, "parameter 'random_length' must be at most 40000 m at 20 m/s "
                                   "(2,000,000 samples of 1 ms); got 500000.0"),
    ("04", {"random_length": 500.0}, "parameter 'random_length' must be a number in [1000, 1e+06] m (at "
                                     "least the longest wavelength of the band, 1 / 0.001 cycles/m); got 500.0"),
    ("12", {"c_min": 6000.0}, "'c_min' (6000) must not exceed 'c_max' (5500) N s/m"),
    ("12", {"controller_rates": [2000.0, 300.0]}, "parameter 'controller_rates': 300 Hz gives a sample "
                                                  "of 0.00333333 s, not a whole multiple"),
    # checked though unused: random_class None turns the random road off (issue 22)
    ("01", {"random_class": None, "random_length": 5e5}, "parameter 'random_length' must be at most "
                                                         "40000 m at 20 m/s"),
    ("04", {"random_class": None, "random_length": 500.0}, "parameter 'random_length' must be a number "
                                                           "in [1000, 1e+06] m"),
]


@pytest.mark.parametrize("notebook, overrides, message", DECLARED_BAD)
def test_declared_bad_values_are_refused_before_any_kernel(tmp_path, notebook, overrides, message):
    from suspension_helpers.study import StudyError, run_study

    with pytest.raises(StudyError) as caught:
        run_study([notebook], overrides=overrides, output_dir=tmp_path, quiet=True)
    assert message in str(caught.value), caught.value
    assert not any(tmp_path.iterdir()), "nothing may be written for a refused run"


@pytest.mark.parametrize("notebook, overrides, message", NOTEBOOK_BAD)
def test_values_the_check_cell_judges_together_are_refused_before_any_kernel_too(tmp_path, notebook,
                                                                                 overrides, message):
    """The runner makes the notebook's check cell's own checks too (notebook_parameters.check_inputs, with the
    car the cell names) before any kernel starts: a horizon shorter than the road used to fail
    only in the kernel, after its start-up."""
    from suspension_helpers.study import StudyError, run_study

    with pytest.raises(StudyError) as caught:
        run_study([notebook], overrides=overrides, output_dir=tmp_path, quiet=True)
    assert message in str(caught.value), caught.value
    assert not any(tmp_path.iterdir()), "nothing may be written for a refused run"


@pytest.mark.parametrize("notebook, overrides, message", DECLARED_BAD[:3] + NOTEBOOK_BAD)
def test_bad_parameters_fail_in_the_cell_after_the_parameters(tmp_path, notebook, overrides,
                                                              message):
    """Without the runner (plain papermill, JupyterLab) the notebook's check cell refuses bad
    values before any work: the error names the parameter, its value and the allowed range."""
    error = _papermill_error(tmp_path, notebook, overrides)
    assert message in error.evalue, error.evalue
    assert "Derived values" in error.source, error.source      # the cell after the parameters


@pytest.mark.parametrize("notebook, bounds, limits", [
    ("03", {"kp": [1, 1000]}, {"kp": (1, 1000)}),
    ("03", {"ks": [20000, 30000], "kd": [1, 100]}, {"ks": (20000, 30000), "kd": (1, 100)}),
    ("06", {"ksr": [20000, 30000], "ki": [1, 500]},
     {"ksr": (20000, 30000), **{f"ki_{c}": (1, 500) for c in ("fl", "fr", "rl", "rr")}}),
])
def test_valid_bounds_overrides_run_on_the_staged_notebooks(tmp_path, notebook, bounds, limits):
    """Issue 22: a `bounds` override of one stage's variables used to fail on the other stage
    (one dict went to every stage's objective); each stage now takes its own entries, and every
    optimum that has the variable lies within the override (a small GA: the point is the
    bounds, not the optimum)."""
    from suspension_helpers.study import run_study

    small = {"population_size": 6, "generations": 2, "elite_count": 1, "polish": False,
             "bounds": bounds}
    (run,) = run_study([notebook], overrides=small, output_dir=tmp_path, quiet=True, html=False)
    assert run.status == "ok", run.error
    results = json.loads((tmp_path / run.name / "results.json").read_text(encoding="utf-8"))
    checked = 0
    for stage, design in results["optimised"].items():
        for variable, (low, high) in limits.items():
            if variable in design:
                assert low <= design[variable] <= high, (stage, variable, design[variable])
                checked += 1
    assert checked >= 2 * len(limits), checked     # both variants' stages that have them


def test_notebook_01_without_the_random_road(tmp_path):
    """random_class None: the bump alone, no random-road figure, headline or finding."""
    from suspension_helpers.study import run_study

    (run,) = run_study(["01"], overrides={"random_class": None}, output_dir=tmp_path, quiet=True)
    assert run.status == "ok", run.error
    results = json.loads((tmp_path / "01_passive_quarter_car" / "results.json").read_text())
    assert results["random_road"] is None
    assert not any("random road" in k for k in results["headline"])
    assert not any("ISO 8608" in f for f in results["findings"])
    assert not (tmp_path / "01_passive_quarter_car" / "passive_quarter_car_random_road.png").exists()


def test_rear_spring_given_as_a_number_runs_notebook_04(tmp_path):
    """Regression: ``-p rear_spring 3800`` (YAML reads a number) crashed the last cell."""
    from suspension_helpers.study import run_study

    (run,) = run_study(["04"], overrides={"rear_spring": 38000}, output_dir=tmp_path, quiet=True)
    assert run.ok, run.error
    results = json.loads((tmp_path / run.name / "results.json").read_text())
    assert results["parameters"]["rear_spring"] == "38000"
    assert results["vehicle"]["ksr"] == 38000.0


@pytest.mark.parametrize("name", CLAIM_NOTEBOOKS)
def test_every_notebook_states_the_papers_claims_with_verdicts(study, name):
    """results.json holds the notebook's claims: id, a quote, the paper's figure, ours under
    each variant, a verdict and its reason; and findings, sentences made from the results."""
    from suspension_helpers.claims import VERDICTS

    out, _ = study
    results = json.loads((out / name / "results.json").read_text())
    assert results["claims"], name
    for claim in results["claims"]:
        assert set(claim) >= {"id", "claim", "paper", "ours", "verdict", "reason"}, claim
        assert claim["verdict"] in VERDICTS and claim["reason"] and claim["ours"]
    assert len({c["id"] for c in results["claims"]}) == len(results["claims"])
    assert results["findings"] and all(isinstance(f, str) and f for f in results["findings"])


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_every_notebook_states_its_findings(study, name):
    """Sentences made from the results, stored with them and shown in the review report."""
    out, _ = study
    findings = json.loads((out / name / "results.json").read_text())["findings"]
    assert findings and all(isinstance(f, str) and f for f in findings)
    review = (out / name / f"{name}_review.html").read_text(encoding="utf-8")
    assert findings[0].split(":")[0] in html.unescape(review)


def test_the_study_covers_the_papers_claims(study):
    """About 35 claims of the paper, across the notebooks, and the index counts them."""
    out, _ = study
    total = sum(len(json.loads((out / n / "results.json").read_text())["claims"])
                for n in CLAIM_NOTEBOOKS)
    assert total >= 35
    index = (out / "index.html").read_text(encoding="utf-8")
    assert "reproduced" in index


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_review_reports_read_well_offline(study, name):
    """No paths, object reprs or raw parameter objects; no external script or stylesheet;
    the run's parameters at the top; figures with alternative text."""
    import re

    out, _ = study
    review = (out / name / f"{name}_review.html").read_text(encoding="utf-8")
    for bad in ("PosixPath", "object at 0x", "QuarterCarParameters(", "FullCarParameters(",
                "RoadSettings(", "NotebookInputs(", "GAOptions("):
        assert bad not in review, bad
    assert not re.search(r"<script[^>]+src=[\"']https?:", review)
    assert not re.search(r"<link[^>]+href=[\"']https?:", review)
    assert "changed" in review                               # the parameters table
    images = re.findall(r"<img [^>]*>", review)
    assert images and all('alt="' in img and 'alt=""' not in img for img in images)


def test_a_rerun_with_other_road_parameters_reads_true(tmp_path):
    """Notebook 01 at road_speed 5: the review report states this run's values (the crossing
    time, the settling times), not the defaults'."""
    from suspension_helpers.study import run_study

    (run,) = run_study(["01"], overrides={"road_speed": 5.0}, output_dir=tmp_path, quiet=True)
    assert run.ok, run.error
    results = json.loads((tmp_path / run.name / "results.json").read_text())
    review = (tmp_path / run.name / f"{run.name}_review.html").read_text(encoding="utf-8")
    assert "a 1.00 s crossing" in review and "a 2.00 s crossing" not in review
    settle = results["metrics"]["settling_time"]
    assert f"{settle:.2f} s" in review or f"{settle:.1f} s" in review
    assert results["claims"][0]["ours"]["passive"] == f"{settle:.2f} s"


# --------------------------------------------------------------------------
# what a reader of the review reports and of the index sees
# --------------------------------------------------------------------------

def _visible_text(page: str) -> str:
    """The text a browser shows: the page without its tags, styles and scripts, unescaped."""
    from html.parser import HTMLParser

    class Text(HTMLParser):
        def __init__(self):
            super().__init__()
            self.parts, self.skip = [], 0

        def handle_starttag(self, tag, attrs):
            self.skip += tag in ("style", "script")

        def handle_endtag(self, tag):
            self.skip -= tag in ("style", "script") and self.skip > 0

        def handle_data(self, data):
            if not self.skip:
                self.parts.append(data)

    parser = Text()
    parser.feed(page)
    return " ".join(parser.parts)


# the code names a review report must not show (its full report keeps the code)
IDENTIFIERS = ("suspension_helpers", 'variant="', "since=", "Wrote results.json", "from_table(",
               "metrics.", "models.", "objectives.", "NotebookInputs", "GAResult")


@pytest.mark.parametrize("name", NOTEBOOKS)
def test_review_reports_have_no_loose_ends(study, name):
    """Every table by the study's formatter (no pandas index or name rows), no NaN, no
    exponent below e-99 (a "< 1e-6" instead), no True/False cells, no code names (the
    identifier list above and the notebook's own claim ids)."""
    import re

    out, _ = study
    page = (out / name / f"{name}_review.html").read_text(encoding="utf-8")
    text = _visible_text(page)
    assert 'class="dataframe"' not in page                   # pandas' own table, index rows and all
    assert not re.search(r"<th[^>]*>\s*</th>", page.split("<main>", 1)[-1])   # a blank header cell
    assert not re.search(r"\b(?:NaN|nan)\b", text), re.search(r".{40}\b(?:NaN|nan)\b.{40}", text)
    assert not re.search(r"\d[eE]-\d{3}", text), re.search(r".{40}\d[eE]-\d{3}", text)
    assert not re.search(r"<td[^>]*>\s*(?:True|False)\s*</td>", page)
    for word in IDENTIFIERS:
        assert word not in text, (word, text[max(0, text.find(word) - 80):text.find(word) + 80])
    results = json.loads((out / name / "results.json").read_text())
    for claim in results.get("claims", []):
        assert not re.search(rf"\b{re.escape(claim['id'])}\b", text), claim["id"]


def test_index_opens_with_the_conclusion(study):
    """index.html's first section holds the tally over every notebook, the causes of most
    disagreements and the key findings, each linked to the report that shows it."""
    from suspension_helpers.study_pages import SUMMARY_NOTEBOOKS

    out, _ = study
    index = (out / "index.html").read_text(encoding="utf-8")
    body = index[index.index("<body>"):]
    first = body[body.index("<section"):body.index("</section>")]
    assert body.index("<section") < body.index("<table")
    total = sum(len([c for c in json.loads((out / n / "results.json").read_text()).get("claims", [])
                     if not c.get("extension")]) for n in NOTEBOOKS)
    assert f"of the {total} claims of the paper that the notebooks test" in html.unescape(first)
    assert "What accounts for most" in first
    for name in SUMMARY_NOTEBOOKS:
        key = json.loads((out / name / "results.json").read_text())["key_findings"][0]
        assert f'<a href="{name}/{name}_review.html">' in first and key in html.unescape(first), name
    assert "s of notebook time" in first
