"""The examples in delmesh's docstrings run and print what they show.

Every module of the package (found by pkgutil.walk_packages, the numba kernels under
delmesh.kernels excepted: their docstrings describe arrays, not sessions) is run
through doctest with ELLIPSIS and NORMALIZE_WHITESPACE; a module whose examples fail
fails its test. Modules that need an optional extra (matplotlib, meshio, scikit-fem)
are skipped when it is missing. And every public function of ``delmesh.__all__`` must
have at least one example, so that the API's documentation cannot lose them silently.
"""
from __future__ import annotations

import doctest
import importlib
import inspect
import pkgutil
import sys
import warnings

import pytest

import delmesh

OPTIONAL = ("matplotlib", "meshio", "skfem")


def _modules() -> list[str]:
    names = ["delmesh"]
    for info in pkgutil.walk_packages(delmesh.__path__, prefix="delmesh."):
        if info.name == "delmesh.kernels" or info.name.startswith("delmesh.kernels."):
            continue
        if info.name == "delmesh.__main__":
            continue  # running it would run the command line
        names.append(info.name)
    return sorted(names)


MODULES = _modules()


def _import(name: str):
    try:
        return importlib.import_module(name)
    except ImportError as exc:
        if exc.name and exc.name.split(".")[0] in OPTIONAL:
            pytest.skip(f"{name} needs the optional {exc.name.split('.')[0]}")
        raise


@pytest.mark.parametrize("name", MODULES)
def test_module_examples_run(name, monkeypatch):
    module = _import(name)
    monkeypatch.chdir(_scratch_dir())  # examples that write files write them there
    finder = doctest.DocTestFinder()
    tests = [t for t in finder.find(module, name) if t.examples]
    needs = {extra for t in tests for extra in OPTIONAL if _mentions(t, extra)}
    for extra in needs:
        pytest.importorskip(extra)
    if "matplotlib" in needs:
        import matplotlib

        matplotlib.use("Agg")  # pictures without a display
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    report: list[str] = []
    with warnings.catch_warnings():
        # a warning an example provokes is printed to stderr, not compared; it must not
        # become an error (pytest's -W settings) either
        warnings.simplefilter("ignore")
        for test in tests:
            runner.run(test, out=report.append)
    if "matplotlib.pyplot" in sys.modules:
        sys.modules["matplotlib.pyplot"].close("all")
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples in {name} failed:\n{''.join(report)}"


def _mentions(test: doctest.DocTest, extra: str) -> bool:
    return any(extra in example.source for example in test.examples)


_SCRATCH: list = []


def _scratch_dir():
    if not _SCRATCH:
        import tempfile

        _SCRATCH.append(tempfile.mkdtemp(prefix="delmesh-doctest-"))
    return _SCRATCH[0]


def _public(name: str):
    """The object delmesh.<name> stands for, from the module that defines it: the
    package attribute itself can be shadowed by a submodule of the same name
    (``delmesh.improve`` once something imported the module delmesh.improve)."""
    module = delmesh._LAZY.get(name)
    if module is None or name in delmesh._SUBMODULES:
        return getattr(delmesh, name)
    return getattr(importlib.import_module(module, "delmesh"), name)


def _public_functions() -> list[str]:
    return [name for name in delmesh.__all__ if inspect.isfunction(_public(name))]


@pytest.mark.parametrize("name", _public_functions())
def test_public_function_has_an_example(name):
    value = _public(name)
    tests = doctest.DocTestFinder(recurse=False).find(value, name)
    assert any(t.examples for t in tests), f"delmesh.{name} has no example (>>>) in its docstring"


def test_the_public_functions_are_found():
    # the list above is not empty by mistake (a lazy import that stopped resolving)
    assert {"triangulate", "delaunay", "convex_hull", "voronoi", "improve", "restricted_voronoi"} <= set(_public_functions())
