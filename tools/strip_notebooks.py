#!/usr/bin/env python3
"""Strip outputs, execution counts and non-essential metadata from notebooks.

    python tools/strip_notebooks.py            # strip notebooks/*.ipynb in place
    python tools/strip_notebooks.py --check    # exit 1 listing notebooks that are not clean
    python tools/strip_notebooks.py a.ipynb b.ipynb [--check]

Kept: cell sources, cell ids, cell tags (the ``parameters`` tag matters),
markdown attachments, ``metadata.kernelspec`` and ``metadata.language_info.name``.
Notebooks are committed clean; executed copies live in output/ (ignored by git).
"""

from __future__ import annotations

import argparse
import copy
import sys
from pathlib import Path
from typing import Any

import nbformat

REPO_ROOT = Path(__file__).resolve().parents[1]
# Notebook-level metadata kept by strip_outputs(); everything else is dropped.
KEPT_KERNELSPEC_KEYS = ("display_name", "language", "name")
# Cell-level metadata kept by strip_outputs().
KEPT_CELL_METADATA = ("tags",)
# Cells papermill inserts into executed copies; strip_outputs() removes them.
PAPERMILL_TAGS = frozenset({"injected-parameters", "papermill-error-cell-tag"})


def strip_outputs(nb):
    """Strip *nb* (a NotebookNode) in place and return it.

    Removes outputs and execution counts, all cell metadata but ``tags``, and
    all notebook metadata but ``kernelspec`` and ``language_info.name``. Cells
    that papermill added to an executed copy (injected parameters, error
    banners) are dropped, so an executed notebook strips back to its source.
    """
    nb.cells = [
        cell
        for cell in nb.cells
        if not PAPERMILL_TAGS.intersection(cell.get("metadata", {}).get("tags", []))
    ]
    for cell in nb.cells:
        if cell.get("cell_type") == "code":
            cell["outputs"] = []
            cell["execution_count"] = None
        metadata = cell.get("metadata", {})
        kept = {k: metadata[k] for k in KEPT_CELL_METADATA if metadata.get(k)}
        metadata.clear()
        metadata.update(kept)
        cell["metadata"] = metadata
    meta = nb.get("metadata", {})
    kept_nb: dict[str, Any] = {}
    if "kernelspec" in meta:
        kept_nb["kernelspec"] = {
            k: meta["kernelspec"][k] for k in KEPT_KERNELSPEC_KEYS if k in meta["kernelspec"]
        }
    name = meta.get("language_info", {}).get("name")
    if name:
        kept_nb["language_info"] = {"name": name}
    meta.clear()
    meta.update(kept_nb)
    nb["metadata"] = meta
    return nb


def default_notebooks() -> list[Path]:
    return sorted((REPO_ROOT / "notebooks").glob("*.ipynb"))


def is_clean(path: Path) -> bool:
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    return strip_outputs(copy.deepcopy(nb)) == nb


def strip_file(path: Path) -> bool:
    """Strip *path* in place; return True if it changed."""
    nb = nbformat.read(path, as_version=nbformat.NO_CONVERT)
    stripped = strip_outputs(copy.deepcopy(nb))
    if stripped == nb:
        return False
    nbformat.write(stripped, path)
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("notebooks", nargs="*", type=Path, help="default: notebooks/*.ipynb")
    parser.add_argument(
        "--check", action="store_true", help="change nothing; exit 1 if a notebook is not clean"
    )
    args = parser.parse_args(argv)
    paths = args.notebooks or default_notebooks()

    if args.check:
        dirty = [p for p in paths if not is_clean(p)]
        for p in dirty:
            print(f"not clean: {p}")
        if dirty:
            print(f"{len(dirty)} notebook(s) have outputs or extra metadata; run `make strip`.")
            return 1
        print(f"{len(paths)} notebook(s) clean.")
        return 0

    changed = [p for p in paths if strip_file(p)]
    for p in changed:
        print(f"stripped: {p}")
    print(f"{len(changed)} of {len(paths)} notebook(s) changed.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
