"""What the study runner writes for a reader: each notebook's two HTML reports and the study's
``index.html``, and the record behind the index (``study_runs.json``).

* :func:`render_html`: ``<name>.html`` (full) and ``<name>_review.html`` (no code) of an
  executed notebook, by nbconvert's HTML exporter with the study's template
  (``templates/study_report``), opening with the notebook's findings box (:func:`report_top`).
* :func:`write_index`: ``index.html`` (``templates/index.html.j2``), which opens with the
  study's conclusion (:func:`study_summary`) and then has one row per notebook; it keeps the
  last run of every notebook in ``study_runs.json``, and :func:`mark_unfinished` marks the
  notebooks a run has started, so that a run killed before it could write its own record
  shows as not finished.

Nothing here runs a notebook (that is :mod:`suspension_helpers.notebook_run`). The sweep's
summary page (:mod:`suspension_helpers.sweep_pages`) shares :func:`templates`.
"""
from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any
from urllib.parse import quote

import jinja2
import nbformat
from nbconvert import HTMLExporter

from suspension_helpers.claims import CAUSES
from suspension_helpers.engine import utc_now
from suspension_helpers.notebook_outputs import RESULTS_FILE
from suspension_helpers.report import cell_text

MANIFEST_FILE = "study_runs.json"


TEMPLATES = Path(__file__).resolve().parent / "templates"


def templates():
    """The study's jinja2 templates (``suspension_helpers/templates``), HTML-escaping."""
    return jinja2.Environment(loader=jinja2.FileSystemLoader(TEMPLATES), autoescape=True,
                              keep_trailing_newline=True)


def render_html(
    executed: Path,
    out_dir: Path,
    name: str,
    notebook_dir: Path,
    finished: str | None = None,
    status: str | None = None,
    error: str | None = None,
    cell: str | None = None,
    parameters: Mapping[str, Any] | None = None,
) -> tuple[Path, Path]:
    """``<name>.html`` (full) and ``<name>_review.html`` (no code) from *executed*.

    nbconvert's HTML exporter with the study's template (``templates/study_report``: JupyterLab's
    page without the scripts it would fetch from a CDN, so a report opens offline; the
    notebooks' maths is plain text). Figures are inline PNG outputs, written as data: URIs, so
    both files are self-contained; images referenced from markdown cells are embedded too when
    they lie under the notebooks folder. Each report starts with a link back to the study's
    index (``../index.html``), one to the other report, a line naming the notebook, its
    *status* and its *finished* time, and the notebook's findings box: its key findings, its
    tally of the paper's claims and the *parameters* this run changed (:func:`report_top`).
    """
    nb = nbformat.read(executed, as_version=4)
    results = _read_results(out_dir / RESULTS_FILE)
    full_path = out_dir / f"{name}.html"
    review_path = out_dir / f"{name}_review.html"
    for path, other, title, options in (
        (full_path, (review_path, "review report (no code)"), name, {}),
        (
            review_path,
            (full_path, "full report (with code)"),
            f"{name} (review)",
            {"exclude_input": True, "exclude_input_prompt": True, "exclude_output_prompt": True},
        ),
    ):
        exporter = HTMLExporter(embed_images=True, template_name="study_report",
                                extra_template_basedirs=[str(TEMPLATES)], **options)
        top = report_top(name, finished, status, other, results, error, cell, parameters)
        body, _ = exporter.from_notebook_node(
            nb, resources={"metadata": {"name": title, "path": str(notebook_dir)},
                           "study_top": top})
        path.write_text(body, encoding="utf-8")
    return full_path, review_path


def _read_results(path: Path) -> dict[str, Any]:
    """A notebook's results.json, or {} if it has none (a failed run) or it cannot be read."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def report_top(name: str, finished: str | None, status: str | None,
               other: tuple[Path, str] | None = None, results: Mapping[str, Any] | None = None,
               error: str | None = None, cell: str | None = None,
               parameters: Mapping[str, Any] | None = None) -> str:
    """The top of a report: back to ``../index.html`` (and to the other report), a line naming
    the notebook, its status and when it finished, and its findings box: the key findings and
    the tally of the paper's claims from its *results*, and the *parameters* that differ from
    the study's defaults (``templates/report_top.html.j2``)."""
    results = results or {}
    return templates().get_template("report_top.html.j2").render(
        name=name, status=status, finished=finished,
        other={"href": quote(other[0].name), "label": other[1]} if other else None,
        findings=key_findings(results), tally=claims_sentence(results.get("claims")),
        error=error, cell=cell, changed=_changed_text(parameters))


def key_findings(results: Mapping[str, Any]) -> list[str]:
    """results.json's ``"key_findings"`` (the notebook's own pick), else its first finding."""
    for key in ("key_findings", "findings"):
        found = results.get(key)
        if isinstance(found, list) and found and all(isinstance(f, str) for f in found):
            return list(found) if key == "key_findings" else found[:1]
    return []


def claims_sentence(claims: Any) -> str:
    """The tally of a notebook's claims in a sentence ("" if it has none)."""
    counts = claims_count(claims)
    if counts is None:
        return ""
    parts = [f"{counts['reproduced']} reproduced", f"{counts['partly']} partly",
             f"{counts['not reproduced']} not reproduced"]
    if counts["not testable"]:
        parts.append(f"{counts['not testable']} not testable")
    return (f"The paper's claims this notebook tests: {', '.join(parts)}, of {counts['total']} "
            "(the ledger at the end gives each with its numbers and reason).")


def _changed_text(parameters: Mapping[str, Any] | None) -> str:
    """The parameters a run set, as ``name = value`` ("" when none)."""
    return ", ".join(f"{k} = {cell_text(v) if not isinstance(v, (dict, list)) else json.dumps(v)}"
                     for k, v in (parameters or {}).items())


def mark_unfinished(output_root: Path, names: Sequence[str]) -> None:
    """Record in ``study_runs.json`` that the notebooks *names* have started: each keeps its last
    finished run's record, with ``"unfinished"`` set to this start time until this run writes
    its own. A run killed before that leaves the mark, and the index says so."""
    records = read_manifest(output_root)
    started = utc_now()
    for name in names:
        records[name] = {**records.get(name, {}), "unfinished": started}
    write_manifest(output_root, records)


# --------------------------------------------------------------------------
# index.html
# --------------------------------------------------------------------------
def _record(run: Any, output_root: Path) -> dict[str, Any]:
    def rel(key):
        path = run.paths.get(key)
        return Path(path).relative_to(output_root).as_posix() if path else None

    return {
        "status": run.status,
        "seconds": run.seconds,
        "error": run.error,
        "cell": run.cell,
        "parameters": run.parameters,
        "finished": run.finished or utc_now(),
        "html": rel("html"),
        "review_html": rel("review_html"),
        "results": rel("results"),
    }


def read_manifest(output_root: Path) -> dict[str, dict[str, Any]]:
    """``study_runs.json`` of *output_root*: the last record of every notebook run into it
    ({} if there is none or it cannot be read)."""
    path = output_root / MANIFEST_FILE
    try:
        records = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else {}
    except (OSError, ValueError):
        return {}
    return records if isinstance(records, dict) else {}


def write_manifest(output_root: Path, records: Mapping[str, Mapping[str, Any]]) -> dict:
    """Write *records* as ``study_runs.json`` of *output_root*, by notebook name, whole (never
    half written); returns them so sorted."""
    records = dict(sorted(records.items()))
    write_text_whole(output_root / MANIFEST_FILE, json.dumps(records, indent=2, default=str) + "\n")
    return records


def write_index(output_root: Path, runs: Sequence[Any],
                wall_seconds: float | None = None, not_run: Sequence[str] = ()) -> Path:
    """Write ``index.html`` for *runs* plus earlier runs recorded in the same folder.

    ``study_runs.json`` keeps the last record of every notebook run into this
    folder, so running one notebook again does not drop the others from the
    index. The page opens with the study's conclusion (:func:`study_summary`), generated
    from the notebooks' results, then one row per notebook (``templates/index.html.j2``).
    """
    records = read_manifest(output_root)
    current = {run.name for run in runs}
    for run in runs:
        records[run.name] = _record(run, output_root)
    for name in not_run:                   # selected, but this run ended before them
        records.get(name, {}).pop("unfinished", None)
    records = write_manifest(output_root, {name: rec for name, rec in records.items() if rec})

    rows, results = [], {}
    for name, rec in records.items():
        if "status" not in rec:            # only a mark: its first run was killed
            rec = {**rec, "status": "did not finish", "seconds": math.nan, "finished": "-"}
        row = {"name": name, "status": rec["status"], "seconds": f"{rec['seconds']:.1f}"
               if math.isfinite(rec["seconds"]) else "-",
               "finished": rec["finished"], "earlier": name not in current,
               "error": (rec["error"] + (f" in {rec['cell']}" if rec.get("cell") else "")) if rec.get("error") else "",
               "parameters": ", ".join(f"{k}={v!r}" for k, v in (rec.get("parameters") or {}).items()) or "defaults",
               "links": [{"href": quote(rec[key]), "label": label}
                         for key, label in (("review_html", "review"), ("html", "full")) if rec.get(key)],
               "claims": "", "finding": "", "headline": [], "note": ""}
        if rec.get("results"):
            data = _read_results(output_root / rec["results"])
            if data:
                results[name] = data
                row["claims"] = _claims_summary(data.get("claims"))
                row["finding"] = (key_findings(data) or [""])[0]
                headline = data.get("headline")
                row["headline"] = ([(str(k), cell_text(v)) for k, v in headline.items()]
                                   if isinstance(headline, dict) else [])
                row["note"] = "" if row["headline"] else "no headline"
            else:
                row["note"] = "results.json unreadable"
        elif (output_root / name / RESULTS_FILE).is_file():
            row["note"] = "results.json is from an earlier run"
        else:
            row["note"] = "no results.json"
        if rec.get("unfinished") and name not in current:
            if rec["status"] == "did not finish":      # its only run was killed
                row["note"] = (f"its run started {rec['unfinished']} and did not finish (its "
                               "runner was killed); no run of it has finished")
            else:
                row["note"] = "; ".join(filter(None, [
                    f"a later run started {rec['unfinished']} and did not finish (its runner "
                    "was killed); this row and the folder are the last run that did",
                    row["note"]]))
        rows.append(row)
    page = templates().get_template("index.html.j2").render(
        generated=utc_now(), rows=rows,
        **study_summary(records, results, {name for name in records if name in current}, wall_seconds))
    index = output_root / "index.html"
    write_text_whole(index, page)
    return index


# the notebooks whose key finding the index's summary quotes, in this order (the ones that
# answer the paper's question; every notebook's own finding is in its row)
SUMMARY_NOTEBOOKS = ("07_designs_compared", "03_ga_cb_quarter_car", "06_ga_cb_full_car",
                     "08_random_roads", "09_design_space", "11_robustness", "12_real_actuators")
PAPER = ("The paper: S. R. Mudduluru and M. Chizari, \u201cQuarter and Full Car Models Optimisation "
         "of Passive and Active Suspension System Using Genetic Algorithm\u201d (University of "
         "Hertfordshire): a genetic algorithm with two objectives tunes the springs, dampers and "
         "PID gains of a quarter car and a full car crossing a double cosine bump, and the paper "
         "concludes that active suspension gives superior ride comfort and road holding.")


def study_summary(records: Mapping[str, Mapping[str, Any]], results: Mapping[str, Mapping[str, Any]],
                  current: set[str], wall_seconds: float | None = None) -> dict[str, Any]:
    """What the index opens with, from the notebooks' results: the paper in one line, the tally
    of the paper's claims over every notebook with the causes that account for most of those
    not reproduced (claims.CAUSES), the key findings of :data:`SUMMARY_NOTEBOOKS` linked to
    their reports, and a line on this run (notebooks, time, parameters changed)."""
    every = [c for data in results.values() for c in (data.get("claims") or []) if isinstance(c, dict)]
    paper_claims = [c for c in every if not c.get("extension")]
    counts = claims_count(paper_claims)
    tally = ""
    if counts:
        tally = (f"of the {counts['total']} claims of the paper that the notebooks test, "
                 f"{counts['reproduced']} are reproduced, {counts['partly']} partly and "
                 f"{counts['not reproduced']} not"
                 + (f"; {counts['not testable']} cannot be tested" if counts["not testable"] else "")
                 + (f" ({len(every) - len(paper_claims)} more claims test the paper's aim on roads it did not use)"
                    if len(every) > len(paper_claims) else "") + ".")
    causes = {}
    for claim in paper_claims:
        if claim.get("verdict") in ("not reproduced", "partly") and claim.get("cause") in CAUSES:
            causes[claim["cause"]] = causes.get(claim["cause"], 0) + 1
    top = sorted(causes.items(), key=lambda kv: -kv[1])[:4]
    found = []
    for name in SUMMARY_NOTEBOOKS:
        data = results.get(name)
        rec = records.get(name, {})
        if data and key_findings(data):
            found.append({"notebook": name, "href": quote(rec.get("review_html") or rec.get("html") or ""),
                          "text": key_findings(data)[0]})
    ran = [records[name] for name in current]
    seconds = sum(float(rec["seconds"]) for rec in ran)
    changed = sorted({f"{k}={v!r}" for rec in ran for k, v in (rec.get("parameters") or {}).items()})
    run_line = (f"This run: {len(ran)} notebook{'s' if len(ran) != 1 else ''}, "
                f"{sum(rec['status'] == 'ok' for rec in ran)} ok, {seconds:.0f} s of notebook time"
                + (f" ({wall_seconds:.0f} s of wall time)" if wall_seconds is not None else "")
                + "; " + (f"parameters changed from the defaults: {', '.join(changed)}." if changed
                          else "every parameter at the study's defaults."))
    return {"paper": PAPER, "tally": tally,
            "causes": [f"{CAUSES[cause][:1].upper() + CAUSES[cause][1:]} ({n} claim{'s' if n > 1 else ''})"
                       for cause, n in top],
            "key_findings": found, "run_line": run_line}


def write_text_whole(path: Path, text: str) -> None:
    """Write *path* through a temporary file, so that it is never left half written."""
    temporary = path.with_name(f".{path.name}.writing")
    temporary.write_text(text, encoding="utf-8")
    os.replace(temporary, path)


CLAIM_VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")


def claims_count(claims: Any) -> dict[str, int] | None:
    """``{verdict: count}`` over results.json's ``"claims"`` (dicts with a ``"verdict"`` in
    :data:`CLAIM_VERDICTS`), plus ``"total"`` and ``"unrecognised"`` (items without a known
    verdict); None if there is no list of claims."""
    if not isinstance(claims, list) or not claims:
        return None
    counts = dict.fromkeys(CLAIM_VERDICTS, 0)
    counts["unrecognised"] = 0
    for claim in claims:
        verdict = claim.get("verdict") if isinstance(claim, dict) else None
        counts[verdict if verdict in CLAIM_VERDICTS else "unrecognised"] += 1
    counts["total"] = len(claims)
    return counts


def _claims_summary(claims: Any) -> str:
    """``2 of 3 reproduced (1 partly)``, for the index ("" if there are no claims)."""
    counts = claims_count(claims)
    if counts is None:
        return ""
    details = [f"{counts['partly']} partly"]
    for key in ("not testable", "unrecognised"):
        if counts[key]:
            details.append(f"{counts[key]} {key}")
    return f"{counts['reproduced']} of {counts['total']} reproduced ({', '.join(details)})"
