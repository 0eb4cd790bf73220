"""Refresh the committed references: each notebook's results.json into ``data/reference/`` and
its figures into ``figures/`` (``make references``, ``study --update-references``).

Only what changed is rewritten: a result that differs beyond its run metadata, a figure whose
pixels differ beyond :data:`FIGURE_UNCHANGED_RMS`. So an unchanged run leaves git clean.
"""

from __future__ import annotations

import filecmp
import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from matplotlib.image import imread
from matplotlib.testing.compare import compare_images

from suspension_helpers.notebook_outputs import RESULTS_FILE
from suspension_helpers.notebook_parameters import REPO_ROOT, StudyError
from suspension_helpers.notebook_run import NotebookRun


def _format_value(value: Any) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value)
    return str(value)


RUN_ONLY_KEYS = ("run", "run_time_s")   # where/when/how long: not part of a result


def _without_run_metadata(data: Any) -> Any:
    if not isinstance(data, dict):
        return data
    return {k: v for k, v in data.items() if k not in RUN_ONLY_KEYS}


def update_references(runs: Sequence[NotebookRun], repo_root: Path | str | None = None) -> list[str]:
    """Copy each run's results.json and PNGs into data/reference/ and figures/.

    Only results that differ (ignoring the ``run`` metadata) are rewritten,
    and only PNGs whose bytes differ are replaced, so an unchanged result
    leaves git clean. Returns a description of every change.
    """
    root = Path(repo_root) if repo_root is not None else REPO_ROOT
    problems = [f"{r.name}: {r.status}" for r in runs if not r.ok]
    problems += [f"{r.name}: wrote no {RESULTS_FILE} in this run" for r in runs if r.ok and "results" not in r.paths]
    if problems:
        raise StudyError("not updating references:\n  " + "\n  ".join(problems))

    # Decide every change first and only then touch the files, so that an error on the way
    # (an unreadable figure, say) leaves the references as they were.
    changes: list[str] = []
    copies: list[tuple[Path, Path]] = []
    removals: list[Path] = []
    ref_dir = root / "data" / "reference"
    for run in runs:
        src = Path(run.paths["results"])
        dest = ref_dir / f"{run.name}.json"
        new = json.loads(src.read_text(encoding="utf-8"))
        if dest.is_file():
            old = json.loads(dest.read_text(encoding="utf-8"))
            if _without_run_metadata(old) != _without_run_metadata(new):
                copies.append((src, dest))
                changes.append(f"updated {dest.relative_to(root)}{_headline_diff(old, new)}")
        else:
            copies.append((src, dest))
            changes.append(f"added {dest.relative_to(root)}")

        figures = {Path(p).name: Path(p) for p in run.paths.get("figures", [])}
        fig_dir = root / "figures" / run.name
        existing = {p.name: p for p in fig_dir.glob("*.png")} if fig_dir.is_dir() else {}
        for fname in sorted(set(existing) - set(figures)):
            removals.append(existing[fname])
            changes.append(f"removed {(fig_dir / fname).relative_to(root)}")
        for fname, src_png in sorted(figures.items()):
            dest_png = fig_dir / fname
            if fname not in existing:
                copies.append((src_png, dest_png))
                changes.append(f"added {dest_png.relative_to(root)}")
            elif _figure_changed(src_png, dest_png):
                copies.append((src_png, dest_png))
                changes.append(f"updated {dest_png.relative_to(root)}")
    for path in removals:
        path.unlink()
    for src, dest in copies:
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(src, dest)
    return changes


FIGURE_UNCHANGED_RMS = 0.05     # 0-255 scale: anti-aliasing of last-bit changes, not a change


def _figure_changed(new: Path, old: Path) -> bool:
    """True unless the two PNGs are identical or differ by at most FIGURE_UNCHANGED_RMS (a
    result that moved in its last bits redraws a few edge pixels; the tests' tolerance is
    40 times larger), so that an unchanged figure is not rewritten."""
    if filecmp.cmp(new, old, shallow=False):
        return False
    if imread(new).shape != imread(old).shape:      # another size (dpi): changed
        return True
    return compare_images(str(old), str(new), tol=FIGURE_UNCHANGED_RMS, in_decorator=True) is not None


def _headline_diff(old: dict, new: dict) -> str:
    a, b = old.get("headline") or {}, new.get("headline") or {}
    diffs = [
        f"{k}: {_format_value(a[k]) if k in a else '-'} -> {_format_value(b[k]) if k in b else '-'}"
        for k in dict.fromkeys([*a, *b])
        if a.get(k, object()) != b.get(k, object())
    ]
    if diffs:
        return " (headline " + "; ".join(diffs) + ")"
    return " (details changed, headline unchanged)"
