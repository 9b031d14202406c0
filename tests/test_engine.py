"""The two engines of delmesh.kernels._engine give the same meshes, bit for bit.

Each case runs twice in this process: with every kernel compiled, and with every kernel
interpreted by Python without the fallback to compiled code (the rule of
DELMESH_ENGINE=interpreted, so that an exception in interpreted code fails the test
instead of being hidden by a compiled rerun). Every array of the two results must be
equal (same dtype, same values, NaN where NaN), and so must the warnings. The cases are
the stress families at every transform and a spread of switches, the samples, point
sets, the Voronoi and finite volume paths. Then the rule itself.
"""
from __future__ import annotations

import contextlib
import itertools
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path
from unittest import mock

import numpy as np
import pytest

import delmesh
from delmesh import fvm
from delmesh.kernels import _engine
from delmesh.kernels import refine as refine_kernels
from stress_cases import FAMILIES, CaseUnavailable, make_case, plan, run_delmesh

SAMPLES = Path(__file__).resolve().parent / "data"  # (Triangle's samples, tests/data/SOURCE.md)


def _same(a, b, where="result") -> None:
    """Assert a == b exactly: arrays by dtype and bits (NaN equal to NaN), containers
    element by element."""
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        assert isinstance(a, np.ndarray) and isinstance(b, np.ndarray), where
        assert a.dtype == b.dtype and a.shape == b.shape, (where, a.dtype, b.dtype, a.shape, b.shape)
        assert np.array_equal(a, b, equal_nan=a.dtype.kind in "fc"), where
    elif isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            _same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (tuple, list)):
        assert type(a) is type(b) and len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            _same(x, y, f"{where}[{i}]")
    elif hasattr(a, "__dict__") and not callable(a):
        assert type(a) is type(b), where
        _same(vars(a), vars(b), where)
    elif isinstance(a, float) and a != a:
        assert b != b, where
    else:
        assert a == b, (where, a, b)


def _both(run):
    """run() with all kernels compiled and with all interpreted: (results, warnings) each."""
    outcomes = []
    for rule in (_engine.COMPILED, _engine.INTERPRETED):
        # (interpreted: any compiled call would fail the test)
        never = mock.patch.object(_engine, "_compiled_call", side_effect=AssertionError("compiled call"))
        with _engine.using(rule), (never if rule == _engine.INTERPRETED else contextlib.nullcontext()), \
                warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                result = ("returned", run())
            except (delmesh.errors.DelmeshError, RuntimeError, ValueError) as exc:
                result = ("raised", type(exc).__name__, str(exc))
        outcomes.append((result, [f"{w.category.__name__}: {w.message}" for w in caught]))
    return outcomes


def _assert_same_both_ways(run) -> None:
    (compiled, compiled_warnings), (interpreted, interpreted_warnings) = _both(run)
    assert compiled_warnings == interpreted_warnings
    _same(compiled, interpreted)


def _stress_keys():
    keys = []
    for family in FAMILIES:  # (greenland's small seeds: its first 300 and 1000 vertices)
        keys += itertools.islice(plan([family], first_seed=0 if family == "greenland" else 40), 4 if family != "greenland" else 2)
    return keys


@pytest.mark.parametrize("key", _stress_keys(), ids=lambda k: "-".join(map(str, k)))
def test_stress_cases_mesh_the_same_in_both_engines(key):
    try:
        case = make_case(*key)
    except CaseUnavailable as exc:
        pytest.skip(str(exc))
    _assert_same_both_ways(lambda: run_delmesh(case)[0])


@pytest.mark.parametrize("name, switches", [
    ("A.poly", "pq30"), ("A.poly", "pq33D"), ("face.poly", "pq33"), ("face.poly", "pcq25a5"),
    ("spiral.node", "q30"), ("double_hex.poly", "pq30a0.05AenvQ"), ("box.poly", "pcq33a0.045"),
    ("dots.node", "q25"), ("square_circle_hole.poly", "pq30a0.01o2"),
])
def test_samples_mesh_the_same_in_both_engines(name, switches):
    path = SAMPLES / name
    _assert_same_both_ways(lambda: _grid_arrays(delmesh.triangulate(str(path), switches)))


def _grid_arrays(grid) -> dict:
    return {k: v for k, v in vars(grid).items() if isinstance(v, np.ndarray) or v is None}


def test_point_sets_voronoi_hulls_and_remeshing_agree():
    rng = np.random.default_rng(3)
    lattice = np.array([(i, j) for i in range(12) for j in range(12)], float)
    for points in (rng.random((700, 2)), lattice, np.vstack([lattice, lattice[:30]]) * 1e-9 + 1e6):
        _assert_same_both_ways(lambda: (delmesh.delaunay(points), delmesh.convex_hull(points)))
        _assert_same_both_ways(lambda: delmesh.voronoi(points))
    square = {"vertices": np.array([[0, 0], [1, 0], [1, 1], [0, 1.]]), "segments": [[0, 1], [1, 2], [2, 3], [3, 0]]}
    _assert_same_both_ways(lambda: _grid_arrays(delmesh.triangulate(delmesh.triangulate(square, "pq30a0.01"),
                                                                    "rpq33a0.002")))


@pytest.mark.parametrize("name, switches", [("A.poly", "pq30a0.01"), ("face.poly", "pev"), ("dots.node", "vn"),
                                             ("box.poly", "pcq33a0.045o2")])
def test_the_compat_layer_returns_the_same_in_both_engines(name, switches):
    """PyPI triangle's layout (int32 arrays, bfaces with the domain on their right)."""
    from delmesh.compat import triangle as compat

    data = compat.load(str(SAMPLES), Path(name).stem)
    _assert_same_both_ways(lambda: compat.triangulate(data, switches))


def test_finite_volumes_restricted_voronoi_and_improvement_agree():
    geometry = delmesh.Geometry()
    geometry.add_rectangle(0, 0, 1, 1)
    grid = delmesh.triangulate(geometry, "pq30a0.01D")

    def solve():
        return fvm.solve(grid, delta=1.0, f=1.0, bc={1: fvm.Dirichlet(0.0)}, default_bc=fvm.Neumann(0.0))

    _assert_same_both_ways(solve)
    _assert_same_both_ways(lambda: delmesh.restricted_voronoi(grid))
    _assert_same_both_ways(lambda: _grid_arrays(delmesh.improve(grid, iterations=3)))


# --- the rule ----------------------------------------------------------------------------

def test_the_rule_interprets_small_calls_and_compiles_large_ones(monkeypatch):
    """Under "auto", a first small call runs interpreted and a large one compiled."""
    kernel = _engine.Kernel(lambda a: None, {}, lambda d: None)  # (no compiled code yet)
    calls = []
    monkeypatch.setattr(_engine, "_interpreted_or_compiled", lambda k, a: calls.append("interpreted"))
    monkeypatch.setattr(_engine, "_compiled_call", lambda k, a: calls.append("compiled"))
    small, large = np.zeros((10, 2)), np.zeros((_engine.SMALL_SIZE, 2))
    with _engine.using(_engine.AUTO):
        _engine._call(kernel, (small,))
        _engine._call(kernel, (large,))
        monkeypatch.setattr(_engine, "_spent", _engine.INTERPRETED_BUDGET)  # the budget spent
        _engine._call(kernel, (small,))
    with _engine.using(_engine.COMPILED):
        _engine._call(kernel, (small,))
    assert calls == ["interpreted", "compiled", "compiled", "compiled"]


def test_an_interpreted_run_that_raises_is_rerun_compiled_from_its_restored_arguments(monkeypatch):
    """Rule 4: the kernel wrote into its argument and then raised; the compiled rerun
    sees the argument as the caller passed it."""
    seen = []

    def scribbles_then_fails(a):
        a[:] = -1
        raise ZeroDivisionError

    kernel = _engine.Kernel(scribbles_then_fails, {}, lambda d: None)
    kernel.twin = scribbles_then_fails
    monkeypatch.setattr(_engine, "_compiled_call", lambda k, args: seen.append(args[0].copy()) or "compiled")
    a = np.arange(4.0)
    with _engine.using(_engine.AUTO):
        assert _engine._call(kernel, (a,)) == "compiled"
    np.testing.assert_array_equal(seen[0], np.arange(4.0))
    with _engine.using(_engine.INTERPRETED), pytest.raises(ZeroDivisionError):
        _engine._call(kernel, (a,))


def test_an_interpreted_run_that_indexes_outside_an_array_is_an_internal_error():
    """Compiled code does not check bounds: rerunning compiled would read outside the
    array, so an IndexError is reported, not rerun."""
    kernel = _engine.Kernel(lambda a: a[len(a)], {}, lambda d: None)
    with _engine.using(_engine.AUTO), pytest.raises(delmesh.errors.InternalError, match="indexed outside"):
        _engine._call(kernel, (np.zeros(3),))


def test_a_polling_kernel_interpreted_past_its_deadline_is_stopped_and_rerun(monkeypatch):
    """Rule 3: refinement interpreted writes its progress, past the deadline it is
    stopped there and run compiled; a stop request (progress[1]) survives the restore."""
    assert refine_kernels.refine_carved.kernel.polls == 18  # (the Kernel of the dispatcher, or itself)
    writes = []

    def refines_forever(progress):
        progress[1] = 1  # (as if another thread asked to stop meanwhile)
        while True:
            writes.append(1)
            progress[0] = len(writes)

    kernel = _engine.Kernel(refines_forever, {}, lambda d: None, polls="progress")
    kernel.twin = refines_forever
    monkeypatch.setattr(_engine, "INTERPRETED_DEADLINE", 0.05)
    monkeypatch.setattr(_engine, "_compiled_call", lambda k, args: args[0].tolist())
    flags = np.zeros(2, dtype=np.int64)
    with _engine.using(_engine.AUTO):
        assert _engine._call(kernel, (flags,))[1] == 1
    assert len(writes) > 1


def test_the_readme_command_needs_no_numba(tmp_path):
    """The README's first command, on a fresh process: interpreted, numba not imported,
    the same files as compiled."""
    example = Path(__file__).resolve().parents[1] / "examples" / "sunflower_ring.poly"
    outputs = {}
    for rule in ("auto", "compiled"):
        work = tmp_path / rule
        work.mkdir()
        shutil.copy(example, work)
        code = ("import sys; from delmesh import cli; "
                "code = cli.main(['-pq30a0.01evnQ', 'sunflower_ring.poly']); "
                "print('numba' in sys.modules); sys.exit(code)")
        env = dict(os.environ, DELMESH_ENGINE=rule)
        done = subprocess.run([sys.executable, "-c", code], cwd=work, env=env, capture_output=True, text=True,
                              timeout=600)
        assert done.returncode == 0, done.stderr
        assert done.stdout.split() == [str(rule == "compiled")]
        outputs[rule] = {p.name: p.read_bytes() for p in sorted(work.glob("sunflower_ring.1.*"))}
    assert len(outputs["auto"]) == 7 and outputs["auto"] == outputs["compiled"]
