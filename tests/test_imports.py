"""Imports at module top (issue 17, item 3): no delmesh module imports another delmesh
module inside a function, so that the import graph is what the top of each file says,
and has no hidden cycles.

The lazy imports left are of optional third-party packages (matplotlib, meshio,
scikit-fem, shapely, and numba inside the engine, which imports it only when a kernel
runs compiled): they stay inside functions so that ``import delmesh`` and small jobs
never pay for them, and this test does not look at them. ``delmesh/__init__.py`` loads
its public names on first use (PEP 562, ``importlib``), which is no import statement.
One delmesh import inside a function is allowed, and listed in ``ALLOWED``: cli.py
loads commands.py (and with it numpy and the mesher) only once the arguments are
parsed, so that ``delmesh -h`` and usage errors are answered at once;
test_cli_help_does_not_load_the_mesher checks that this holds.
"""
from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

import delmesh

PACKAGE = Path(delmesh.__file__).parent
MODULES = sorted(PACKAGE.rglob("*.py"))


def _module_name(path: Path, root: Path = PACKAGE) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imported(node: ast.Import | ast.ImportFrom, module: str, is_package: bool) -> list[str]:
    """The absolute names an import statement of ``module`` imports from."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if node.level == 0:
        return [node.module or ""]
    base = module.split(".") if is_package else module.split(".")[:-1]
    base = base[:len(base) - (node.level - 1)]
    return [".".join(base + ([node.module] if node.module else []))]


def function_level_imports(path: Path, root: Path = PACKAGE) -> list[str]:
    """'file:line: imported module' for each import of a delmesh module inside a
    function (``root``: the package folder)."""
    module = _module_name(path, root)
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    found = []
    for func in ast.walk(tree):
        if not isinstance(func, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda)):
            continue
        for node in ast.walk(func):
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                for name in _imported(node, module, path.name == "__init__.py"):
                    if name == "delmesh" or name.startswith("delmesh."):
                        found.append(f"{path.relative_to(root.parent)}:{node.lineno}: {name}")
    return found


def test_the_scan_sees_function_level_imports(tmp_path):
    """The scan itself: relative and absolute imports of delmesh inside functions and
    methods are found; imports of other packages, and at module top, are not."""
    source = ("import numpy as np\nfrom .. import inputs\n\ndef f():\n    from ..grid import Grid\n"
              "    import delmesh.io.meshio_io\n    import meshio\n\nclass C:\n    def m(self):\n"
              "        from . import skfem_io\n")
    path = tmp_path / "delmesh" / "io" / "x.py"
    path.parent.mkdir(parents=True)
    path.write_text(source)
    found = function_level_imports(path, tmp_path / "delmesh")
    assert [line.split(": ")[1] for line in found] == ["delmesh.grid", "delmesh.io.meshio_io", "delmesh.io"]


# file -> the delmesh modules it may import inside a function (see the module docstring)
ALLOWED = {"cli.py": {"delmesh.commands"}}


@pytest.mark.parametrize("path", MODULES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_delmesh_module_is_imported_inside_a_function(path):
    allowed = ALLOWED.get(str(path.relative_to(PACKAGE)), set())
    assert [found for found in function_level_imports(path) if found.split(": ")[1] not in allowed] == []
    for name in allowed:  # an allowance that is no longer used goes
        assert any(found.endswith(f": {name}") for found in function_level_imports(path)), name


def test_cli_help_does_not_load_the_mesher():
    """``delmesh -h`` and a usage error import neither numpy nor the mesher."""
    import subprocess
    import sys

    code = ("import sys\nfrom delmesh.cli import main\nassert main(['-h']) == 0\nassert main(['-pq', 'a', 'b']) == 2\n"
            "loaded = sorted(m for m in sys.modules if m == 'numpy' or m.startswith('delmesh.'))\n"
            "print(' '.join(loaded))\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split("\n")[-2].split() == ["delmesh.cli", "delmesh.errors", "delmesh.options"]


def test_every_module_imports_on_its_own():
    """Each module imports in a fresh interpreter state order-independently: no module
    relies on another having been imported first (what a cycle would hide)."""
    import subprocess
    import sys

    names = [_module_name(p) for p in MODULES if p.name != "__main__.py"]
    code = "import importlib, sys\nfor name in sys.argv[1:]:\n" \
           "    for loaded in [m for m in sys.modules if m.startswith('delmesh')]:\n" \
           "        del sys.modules[loaded]\n    importlib.import_module(name)\n"
    done = subprocess.run([sys.executable, "-c", code, *names], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr


def test_grid_and_the_io_modules_import_one_way():
    """grid.py imports io.meshio_io and io.skfem_io; they (and voronoi_cells, which
    meshio_io writes) never import grid.py."""
    for name in ("delmesh.io.meshio_io", "delmesh.io.skfem_io", "delmesh.voronoi_cells", "delmesh.inputs"):
        path = PACKAGE.parent / (name.replace(".", "/") + ".py")
        tree = ast.parse(path.read_text(encoding="utf-8"))
        top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
        imported = {i for n in top for i in _imported(n, name, False)}
        assert "delmesh.grid" not in imported, name
    grid = importlib.import_module("delmesh.grid")
    assert grid.meshio_io.__name__ == "delmesh.io.meshio_io"
    assert grid.skfem_io.__name__ == "delmesh.io.skfem_io"
