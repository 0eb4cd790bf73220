"""The package's structure, as README.md's "Layout" draws it: four groups whose imports flow one
way (a module imports from its own group or the ones above it), no import cycle, every import
of the package's own modules at the top of its module, and no module using another's private
names. Read from the source with ast, so nothing is imported or run."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "suspension_helpers"
GROUPS = {   # README.md, "Layout": the model, the design methods, what the notebooks show, the runners
    "the model": ["parameters", "models", "roads", "simulation", "metrics", "comfort", "frequency",
                  "random_roads", "ride_response"],
    "the design methods": ["ga", "objectives", "pareto", "lqr_bound", "actuators"],
    "what the notebooks show": ["declarations", "inputs", "notebook", "flows", "design_space_flows",
                                "robustness_flows", "actuator_flows", "report", "claims", "plotting",
                                "explorer", "notebook_outputs"],
    "the runners": ["study", "notebook_parameters", "notebook_run", "study_pages", "references", "sweep",
                    "sweep_spec", "sweep_points", "sweep_pages", "problems", "engine"],
}
RANK = {module: rank for rank, modules in enumerate(GROUPS.values()) for module in modules}
MODULES = sorted(p.stem for p in PACKAGE.glob("*.py") if p.stem != "__init__")


def _own_imports(node: ast.AST) -> list[str]:
    """The package's modules an import statement names (``from .x import``, ``from . import x``,
    ``from suspension_helpers.x import``, ``import suspension_helpers.x``)."""
    if isinstance(node, ast.ImportFrom):
        module = node.module or ""
        if node.level == 1 or module == "suspension_helpers" or module.startswith("suspension_helpers."):
            module = module.removeprefix("suspension_helpers").removeprefix(".")
            return [module.split(".")[0]] if module else [a.name for a in node.names if a.name in RANK]
    if isinstance(node, ast.Import):
        return [a.name.split(".")[1] for a in node.names if a.name.startswith("suspension_helpers.")]
    return []


def _tree(module: str) -> ast.Module:
    return ast.parse((PACKAGE / f"{module}.py").read_text(encoding="utf-8"))


def test_every_module_is_in_one_group():
    assert sorted(RANK) == MODULES


@pytest.mark.parametrize("module", MODULES)
def test_imports_flow_from_a_group_to_the_ones_above_it(module):
    back = [name for node in _tree(module).body for name in _own_imports(node)
            if name != module and RANK.get(name, -1) > RANK[module]]
    assert back == [], f"{module} ({list(GROUPS)[RANK[module]]}) imports {back}, of a group below it"


@pytest.mark.parametrize("module", MODULES)
def test_the_package_is_imported_at_the_top_of_each_module(module):
    inner = [ast.unparse(node) for fn in ast.walk(_tree(module))
             if isinstance(fn, (ast.FunctionDef, ast.AsyncFunctionDef))
             for node in ast.walk(fn) if _own_imports(node)]
    assert inner == []


def test_no_import_cycle():
    graph = {m: {n for node in _tree(m).body for n in _own_imports(node) if n in RANK and n != m}
             for m in MODULES}
    done, path = set(), []

    def visit(m):
        assert m not in path, f"import cycle: {' -> '.join(path[path.index(m):] + [m])}"
        if m in done:
            return
        path.append(m)
        for n in sorted(graph[m]):
            visit(n)
        path.pop()
        done.add(m)

    for m in MODULES:
        visit(m)


@pytest.mark.parametrize("module", MODULES)
def test_no_module_uses_another_modules_private_names(module):
    tree = _tree(module)
    private = [f"{alias.name} from {node.module}" for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
               and _own_imports(node) for alias in node.names if alias.name.startswith("_")
               and alias.name != "__version__"]
    modules = {alias.asname or alias.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)
               and _own_imports(node) for alias in node.names if alias.name in RANK}
    private += [f"{node.value.id}.{node.attr}" for node in ast.walk(tree) if isinstance(node, ast.Attribute)
                and isinstance(node.value, ast.Name) and node.value.id in modules and node.attr.startswith("_")]
    assert private == []


# what shows a table or a sentence only if it is displayed: a call whose value is thrown away
SHOWN_ONLY_IF_DISPLAYED = ("report.titled", "report.markdown", "report.readable", "claims.ledger", "Markdown")


def _discarded_displays(source: str, last_is_shown: bool) -> list[str]:
    """The calls of SHOWN_ONLY_IF_DISPLAYED made as a statement of their own, whose value nothing
    shows: anywhere in a module; in a notebook cell, anywhere but its last top-level line (which
    IPython displays). Not caught: such a call passed on by name (``df.pipe(report.titled, ...)``
    as a statement), and a last line that a ``;`` silences."""
    tree = ast.parse(source)
    last = tree.body[-1] if last_is_shown and tree.body else None
    return [ast.unparse(node)[:80] for node in ast.walk(tree)
            if isinstance(node, ast.Expr) and isinstance(node.value, ast.Call) and node is not last
            and ast.unparse(node.value.func).endswith(SHOWN_ONLY_IF_DISPLAYED)]


def test_no_table_or_sentence_is_built_and_thrown_away():
    """Notebook 08's check of its exact a_w against a simulation, and the random-road sentences of
    01 and 04, were built in the middle of a cell, so IPython never showed them."""
    import nbformat

    found = {module.name: _discarded_displays(module.read_text(encoding="utf-8"), False)
             for module in sorted(PACKAGE.glob("*.py"))}
    for path in sorted((PACKAGE.parent / "notebooks").glob("*.ipynb")):
        for k, cell in enumerate(nbformat.read(path, as_version=4).cells):
            if cell.cell_type == "code":
                found[f"{path.name} cell {k}"] = _discarded_displays(cell.source, True)
    assert {where: calls for where, calls in found.items() if calls} == {}
    # the check itself: such a line in the middle of a cell is found, the cell's last line is not
    assert _discarded_displays("report.markdown(['a'])\nx = 1", True) == ["report.markdown(['a'])"]
    assert _discarded_displays("x = 1\nreport.markdown(['a'])", True) == []
