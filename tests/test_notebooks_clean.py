"""Committed notebooks are clean and follow the parameters-cell convention.

The checks read the raw JSON themselves (they do not reuse strip_outputs), so
a bug in the strip tool cannot hide a dirty notebook.
"""

from __future__ import annotations

import ast
import importlib.util
import json
import re
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((REPO_ROOT / "notebooks").glob("*.ipynb"))
NOTEBOOK_PARAMS = [pytest.param(p, id=p.name) for p in NOTEBOOKS] or [
    pytest.param(None, id="no-notebooks", marks=pytest.mark.skip(reason="notebooks/ has no *.ipynb yet"))
]
ALLOWED_NOTEBOOK_METADATA = {"kernelspec", "language_info"}
ALLOWED_CELL_METADATA = {"tags"}


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def tags(cell: dict) -> list[str]:
    return cell.get("metadata", {}).get("tags", [])


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_notebook_is_named_for_the_runner(path):
    assert re.fullmatch(r"\d{2}_[a-z0-9_]+\.ipynb", path.name), (
        f"{path.name}: name notebooks NN_lower_case_name.ipynb so the study runner finds them"
    )


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_notebook_is_valid_for_its_format(path):
    """The runner refuses every notebook when one is invalid (notebook_parameters.discover_notebooks):
    a cell with an ``id`` in an nbformat 4.4 notebook, as nbformat.v4.new_markdown_cell writes, was one."""
    import nbformat

    nbformat.validate(nbformat.read(path, as_version=4))


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_notebook_has_no_outputs(path):
    nb = load(path)
    dirty = [
        i
        for i, cell in enumerate(nb["cells"])
        if cell["cell_type"] == "code" and (cell.get("outputs") or cell.get("execution_count") is not None)
    ]
    assert not dirty, f"{path.name}: cells {dirty} have outputs or execution counts; run `make strip`"


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_notebook_metadata_is_clean(path):
    nb = load(path)
    extra = set(nb.get("metadata", {})) - ALLOWED_NOTEBOOK_METADATA
    assert not extra, f"{path.name}: notebook metadata {sorted(extra)}; run `make strip`"
    language_info = nb.get("metadata", {}).get("language_info", {})
    assert set(language_info) <= {"name"}, f"{path.name}: language_info beyond 'name'; run `make strip`"
    for i, cell in enumerate(nb["cells"]):
        extra = set(cell.get("metadata", {})) - ALLOWED_CELL_METADATA
        assert not extra, f"{path.name}: cell {i} metadata {sorted(extra)}; run `make strip`"
        papermill = {"injected-parameters", "papermill-error-cell-tag"} & set(tags(cell))
        assert not papermill, f"{path.name}: cell {i} was added by papermill; run `make strip`"


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_parameters_cell(path):
    cells = load(path)["cells"]
    tagged = [i for i, cell in enumerate(cells) if "parameters" in tags(cell)]
    assert len(tagged) == 1, f"{path.name}: {len(tagged)} cells tagged 'parameters', need exactly one"
    index = tagged[0]
    cell = cells[index]
    assert cell["cell_type"] == "code"
    source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
    names = []
    for node in ast.parse(source).body:
        assert isinstance(node, (ast.Assign, ast.AnnAssign)), (
            f"{path.name}: parameters cell line {node.lineno} is not an assignment"
        )
        targets = node.targets if isinstance(node, ast.Assign) else [node.target]
        assert len(targets) == 1 and isinstance(targets[0], ast.Name), (
            f"{path.name}: parameters cell line {node.lineno}: assign one plain name"
        )
        assert node.value is not None, f"{path.name}: {targets[0].id} has no value"
        try:
            ast.literal_eval(node.value)
        except ValueError:
            pytest.fail(f"{path.name}: parameter {targets[0].id} is not a literal")
        names.append(targets[0].id)
    assert "output_dir" in names, f"{path.name}: the parameters cell must define output_dir (the runner sets it)"
    assert index + 1 < len(cells), f"{path.name}: the parameters cell is the last cell"
    assert "parameters" not in tags(cells[index + 1])


# --------------------------------------------------------------------------
# the strip tool
# --------------------------------------------------------------------------
def _strip_tool():
    spec = importlib.util.spec_from_file_location("strip_notebooks", REPO_ROOT / "tools" / "strip_notebooks.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _dirty_notebook(make_notebook, path):
    import nbformat

    make_notebook(
        path,
        [
            ("markdown", "# A notebook"),
            ("code", 'output_dir = "."\nx = 1', ["parameters"]),
            ("code", "print(x)"),
        ],
    )
    nb = nbformat.read(path, as_version=4)
    nb.metadata["language_info"].update({"version": "3.11.7", "mimetype": "text/x-python"})
    nb.metadata["widgets"] = {"state": {}}
    nb.cells[1].metadata["papermill"] = {"duration": 0.1}
    nb.cells[2].execution_count = 3
    nb.cells[2].outputs = [nbformat.v4.new_output("stream", name="stdout", text="1\n")]
    nb.cells[2].metadata["collapsed"] = False
    injected = nbformat.v4.new_code_cell("x = 5")
    injected.metadata["tags"] = ["injected-parameters"]
    nb.cells.insert(2, injected)
    nbformat.write(nb, path)
    return path


def test_strip_check_flags_dirty_and_strip_cleans_it(tmp_path, make_notebook, capsys):
    tool = _strip_tool()
    dirty = _dirty_notebook(make_notebook, tmp_path / "01_dirty.ipynb")
    assert tool.main(["--check", str(dirty)]) == 1
    assert "01_dirty.ipynb" in capsys.readouterr().out

    assert tool.main([str(dirty)]) == 0
    assert tool.main(["--check", str(dirty)]) == 0
    nb = load(dirty)
    assert nb["metadata"] == {
        "kernelspec": {"display_name": "Python 3", "language": "python", "name": "python3"},
        "language_info": {"name": "python"},
    }
    assert len(nb["cells"]) == 3, "papermill's injected-parameters cell must go"
    assert nb["cells"][1]["metadata"] == {"tags": ["parameters"]}, "tags must survive stripping"
    assert nb["cells"][2]["outputs"] == [] and nb["cells"][2]["execution_count"] is None
    assert nb["cells"][2]["metadata"] == {}
    assert "".join(nb["cells"][2]["source"]) == "print(x)"


def test_strip_check_passes_clean_notebook(tmp_path, make_notebook):
    tool = _strip_tool()
    clean = make_notebook(
        tmp_path / "01_clean.ipynb",
        [("code", 'output_dir = "."', ["parameters"]), ("code", "print(output_dir)")],
    )
    before = clean.read_bytes()
    assert tool.main(["--check", str(clean)]) == 0
    assert tool.main([str(clean)]) == 0
    assert clean.read_bytes() == before, "stripping a clean notebook must not rewrite it"


def parameter_values(path: Path) -> dict:
    """The literal values of a notebook's parameters cell."""
    cell = next(c for c in load(path)["cells"] if "parameters" in tags(c))
    source = "".join(cell["source"]) if isinstance(cell["source"], list) else cell["source"]
    values = {}
    for node in ast.parse(source).body:
        target = node.targets[0] if isinstance(node, ast.Assign) else node.target
        values[target.id] = ast.literal_eval(node.value)
    return values


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_every_parameter_has_one_declaration_and_the_literal_cell_matches_it(path):
    """Every parameter of every notebook is declared once (declarations.PARAMETERS, its
    default, kind, unit, range or choices and meaning) and the notebook's literal parameters
    cell holds that default; the default itself passes the declaration's check."""
    from suspension_helpers.declarations import OUTPUT_DIR, PARAMETERS

    values = parameter_values(path)
    assert OUTPUT_DIR in values, f"{path.name}: no {OUTPUT_DIR}"
    for name, value in values.items():
        if name == OUTPUT_DIR:
            continue
        assert name in PARAMETERS, f"{path.name}: parameter {name!r} has no declaration"
        declared = PARAMETERS[name]
        assert value == declared.default and type(value) is type(declared.default), (
            f"{path.name}: {name} = {value!r} but its declaration holds {declared.default!r}")
        assert declared.check(value) == value
        assert declared.meaning and declared.unit


def test_every_declaration_is_used_by_a_notebook():
    from suspension_helpers.declarations import PARAMETERS

    used = {name for path in NOTEBOOKS for name in parameter_values(path)}
    sweep_only = {"road_shape"}             # a road setting the sweeps take (problems.py)
    assert set(PARAMETERS) - used == sweep_only


@pytest.mark.parametrize("path", NOTEBOOK_PARAMS)
def test_no_cell_but_the_parameters_cell_assigns_a_parameter_name(path):
    """The check cell reads the notebook's parameters from its namespace
    (inputs.notebook_inputs(globals(), ...)); so no other cell may bind a declared parameter's
    name, or re-running the check cell in JupyterLab would check a derived value."""
    import ast

    from suspension_helpers.declarations import PARAMETERS

    for cell in load(path)["cells"]:
        if cell["cell_type"] != "code" or "parameters" in tags(cell):
            continue
        for node in ast.walk(ast.parse("".join(cell["source"]))):
            if isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                assert node.id not in PARAMETERS, f"{path.name}: a cell binds {node.id!r}"


def test_the_notebooks_setup_line_binds_no_parameter_name():
    """`from suspension_helpers.notebook import *` must not shadow a parameter (the check cell
    reads the parameters from the namespace)."""
    from suspension_helpers import notebook
    from suspension_helpers.declarations import PARAMETERS

    assert not set(notebook.__all__) & set(PARAMETERS)
