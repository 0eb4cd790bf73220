"""Shared test set-up: headless matplotlib and a builder for throwaway notebooks."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# Same as `make test`, so a bare `python -m pytest` behaves identically.
os.environ.setdefault("MPLBACKEND", "Agg")

REPO_ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="session")
def repo_root() -> Path:
    return REPO_ROOT


def build_notebook(cells):
    """A clean nbformat-4.5 notebook from ``(cell_type, source[, tags])`` tuples."""
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata = {
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
    }
    for cell_type, source, *rest in cells:
        make = nbformat.v4.new_code_cell if cell_type == "code" else nbformat.v4.new_markdown_cell
        cell = make(source)
        if rest and rest[0]:
            cell.metadata["tags"] = list(rest[0])
        nb.cells.append(cell)
    return nb


@pytest.fixture(scope="session")
def make_notebook():
    """``make_notebook(path, cells)`` writes a notebook built by build_notebook()."""
    import nbformat

    def _make(path: Path, cells) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        nbformat.write(build_notebook(cells), path)
        return path

    return _make
