"""Two engines for one set of kernels: numba's machine code, or Python interpreting them.

numba compiles a kernel the first time it is called on a machine, and delmesh's
kernels take it a minute or two; later processes load the machine code from numba's
cache, which still costs about a second, and importing numba a third of one.
Interpreted by Python, the same kernels mesh a few thousand triangles in a fraction of
a second (about 300 times slower than compiled, per triangle). So a kernel called from
Python runs interpreted while the work is small, and compiled once it is large or
compiled code is at hand; numba is imported only then. Both engines run the same
source with the same IEEE-754 double arithmetic (no fastmath; the exact predicates'
expansions are plain float operations), so both give the same mesh, bit for bit
(tests/test_engine.py compares them on the stress families).

The rule (``_call``; a kernel called by another kernel runs in its caller's engine):

1. ``DELMESH_ENGINE=compiled`` or ``=interpreted`` in the environment forces one;
   ``interpreted`` (also chosen by ``NUMBA_DISABLE_JIT=1``) turns off rule 4's
   fallback, so the tests see any difference between the engines.
2. Compiled if this kernel already has compiled code in this process, if an array
   argument has more than SMALL_SIZE elements, or once this process has spent
   INTERPRETED_BUDGET seconds in interpreted kernels (a loop over many small meshes
   is worth compiling for).
3. Otherwise interpreted. A kernel whose arguments do not tell its amount of work
   (refinement: how many triangles it makes is known at its end) is declared with
   ``polls``, the argument it writes its progress to now and then; an interpreted run
   still going INTERPRETED_DEADLINE seconds after its start is stopped there.
4. An interpreted run that was stopped, or that raised (Python raises where numba's
   numpy error model gives inf or NaN, e.g. a float division by zero), is run again
   compiled, from its arguments as they were (restored first: kernels write into
   their arguments). Except an IndexError: compiled code does not check bounds, so
   the compiled run would read or write outside an array; that is an InternalError.

A kernel is a ``Kernel`` (its Python function, and numba's dispatcher of it once numba
is needed). When numba is first needed, every kernel gets its dispatcher at once and
the kernel modules' globals are rebound to the dispatchers, which is what compiled
code calls; the dispatchers' class (``_dispatcher_class``) applies the same rule when
Python calls them.
"""
from __future__ import annotations

import functools
import inspect
import logging
import os
import sys
import threading
import time
import types

import numpy as np

from ..errors import InternalError

# (the three thresholds' reasons: docs/design-notes.md)
SMALL_SIZE = 16000  # array elements: 5000 triangles or 8000 points, about a second interpreted
INTERPRETED_BUDGET = 5.0  # seconds per process
INTERPRETED_DEADLINE = 2.0  # seconds per run of a kernel declared with polls

AUTO, COMPILED, INTERPRETED = "auto", "compiled", "interpreted"

log = logging.getLogger("delmesh")


def _mode_from_environment() -> str:
    if os.environ.get("NUMBA_DISABLE_JIT", "0") not in ("", "0"):
        return INTERPRETED
    mode = os.environ.get("DELMESH_ENGINE", AUTO).strip().lower() or AUTO
    if mode not in (AUTO, COMPILED, INTERPRETED):
        raise ValueError(f"DELMESH_ENGINE={mode!r}: expected 'auto', 'compiled' or 'interpreted'")
    return mode


_mode = _mode_from_environment()
_spent = 0.0  # seconds this process spent in interpreted kernels
_lock = threading.RLock()


def mode() -> str:
    """The engine rule in force: "auto", "compiled" or "interpreted"."""
    return _mode


class using:
    """Context manager: the engine rule ("auto", "compiled" or "interpreted") inside the
    block, in every thread, with a fresh interpreted-time budget (tests, benchmarks)."""

    def __init__(self, rule: str):
        if rule not in (AUTO, COMPILED, INTERPRETED):
            raise ValueError(f"engine rule {rule!r}: expected 'auto', 'compiled' or 'interpreted'")
        self.rule = rule

    def __enter__(self):
        global _mode, _spent
        self.saved = (_mode, _spent)
        _mode, _spent = self.rule, 0.0
        return self

    def __exit__(self, *exc):
        global _mode, _spent
        _mode, _spent = self.saved


class Kernel:
    """A kernel: its Python function, how numba compiles it, and its dispatcher once
    numba is needed. Calling it applies the rule; numba's dispatcher attributes
    (``signatures``, ``overloads``, ...) are the dispatcher's."""

    def __init__(self, py_func, options: dict, prepare, polls: str | None = None):
        self.py_func = py_func
        self.options = options  # numba.njit's keywords
        self.prepare = prepare  # called with the new dispatcher (see _config)
        self.polls = None if polls is None else list(inspect.signature(py_func).parameters).index(polls)
        self.dispatcher = None
        self.twin = None
        functools.update_wrapper(self, py_func)

    def __call__(self, *args):
        # the common case first: compiled code at hand, called at once
        dispatcher = self.dispatcher
        if dispatcher is not None and (_mode == COMPILED or (dispatcher.overloads and _mode == AUTO)):
            return _numba_call(dispatcher, *args)
        return _call(self, args)

    def __getattr__(self, name):
        if name.startswith("__") or name in ("dispatcher", "twin", "py_func"):
            raise AttributeError(name)
        return getattr(compiled(self), name)

    def __repr__(self) -> str:
        return f"<delmesh kernel {self.py_func.__module__}.{self.py_func.__qualname__}>"


_kernels: list[Kernel] = []
_kernel_modules: set[str] = set()
_dispatcher_type = None  # the dispatchers' class, once numba is imported
_stand_ins: dict = {}  # id(Python stand-in) -> (stand-in, factory of its compiled version)
_compiled_versions: dict = {}  # id(Python stand-in) -> its compiled version, once numba is imported
_compiled_stand_ins: dict = {}  # id(compiled version) -> its Python stand-in


def register(py_func, options: dict, prepare, polls: str | None = None):
    """A Kernel for py_func (the decorators in _config); after numba was needed, the
    dispatcher itself (module globals must be dispatchers then, for compiled code)."""
    kernel = Kernel(py_func, options, prepare, polls)
    with _lock:
        _kernels.append(kernel)
        _kernel_modules.add(py_func.__module__)
        if _dispatcher_type is not None:
            return _new_dispatcher(kernel)
    return kernel


def stand_in(python_version, compiled_factory) -> None:
    """python_version is what kernels use for an object that exists only in compiled
    code (an intrinsic, made by compiled_factory() once numba is imported)."""
    _stand_ins[id(python_version)] = (python_version, compiled_factory)


def compiled(kernel):
    """The numba dispatcher of a Kernel (numba is imported, and every kernel given one, on
    the first call); a dispatcher is its own."""
    if not isinstance(kernel, Kernel):
        return kernel
    if kernel.dispatcher is None:
        _use_numba()
    return kernel.dispatcher


def _call(kernel: Kernel, args):
    """Run kernel(*args) by the rule of the module docstring."""
    if _mode == INTERPRETED:
        return _interpreted_or_compiled(kernel, args)
    dispatcher = kernel.dispatcher
    if (_mode == COMPILED or (dispatcher is not None and dispatcher.overloads) or _spent >= INTERPRETED_BUDGET
            or _large(args)):
        return _compiled_call(kernel, args)
    return _interpreted_or_compiled(kernel, args)


def _compiled_call(kernel: Kernel, args):
    dispatcher = compiled(kernel)
    return _numba_call(dispatcher, *args)


def _large(args) -> bool:
    for a in args:
        if isinstance(a, np.ndarray) and a.size > SMALL_SIZE:
            return True
    return False


class _OutOfTime(Exception):
    """An interpreted run of a polling kernel passed its deadline."""


class _Deadline(np.ndarray):
    """A view of a kernel's progress array that stops an interpreted run when the kernel
    writes its progress (element 0) after ``stop_at`` (a time.perf_counter time)."""

    stop_at = float("inf")

    def __setitem__(self, key, value):
        if key == 0 and time.perf_counter() > self.stop_at:
            raise _OutOfTime
        super().__setitem__(key, value)


def _interpreted_or_compiled(kernel: Kernel, args):
    global _spent
    strict = _mode == INTERPRETED
    arrays = [a for a in args if isinstance(a, np.ndarray)]
    saved = None if strict else [a.copy() for a in arrays]
    call = list(args)
    if kernel.polls is not None:
        deadline = call[kernel.polls].view(_Deadline)
        deadline.stop_at = float("inf") if strict else time.perf_counter() + INTERPRETED_DEADLINE
        call[kernel.polls] = deadline
    started = time.perf_counter()
    try:
        with np.errstate(all="ignore"):  # numba's numpy error model: inf and NaN, silently
            return interpreted(kernel)(*call)
    except IndexError as exc:
        if strict:
            raise
        raise InternalError(f"delmesh's kernel {kernel.py_func.__qualname__} indexed outside an array ({exc}); "
                            "no result is returned. This is a bug in delmesh: please report the input") from exc
    except Exception as exc:
        if strict:
            raise
        log.debug("%s interpreted stopped (%s); running it compiled", kernel.py_func.__qualname__,
                  "its deadline" if isinstance(exc, _OutOfTime) else repr(exc))
    finally:
        _spent += time.perf_counter() - started
    progress = args[kernel.polls] if kernel.polls is not None else None
    for array, copy in zip(arrays, saved):
        if array is not progress:  # (a request to stop, set meanwhile, stays)
            array[...] = copy
    return _compiled_call(kernel, args)


# --- numba, when needed -----------------------------------------------------------------

def _use_numba() -> None:
    """Give every kernel its dispatcher and rebind the kernel modules' globals to them."""
    global _dispatcher_type, _numba_call
    with _lock:
        if _dispatcher_type is not None:
            return
        if _mode == INTERPRETED:
            raise RuntimeError("numba is not used where kernels are interpreted (DELMESH_ENGINE=interpreted "
                               "or NUMBA_DISABLE_JIT=1)")
        from numba.core.registry import CPUDispatcher

        _numba_call = CPUDispatcher.__call__  # (numba's own call, bypassing the subclass's)
        def call(self, *args):  # Kernel.__call__'s fast path again, not a delegation to it (design-notes.md)
            if _mode == COMPILED or (self.overloads and _mode == AUTO):
                return _numba_call(self, *args)
            return _call(self.kernel, args)

        _dispatcher_type = type("KernelDispatcher", (CPUDispatcher,), {
            "__call__": call,
            "__doc__": "numba's dispatcher of a delmesh kernel; called from Python it applies _engine's rule"})
        for kernel in _kernels:
            if kernel.dispatcher is None:
                _new_dispatcher(kernel)
        for key, (python_version, factory) in _stand_ins.items():
            made = _compiled_versions[key] = factory()
            _compiled_stand_ins[id(made)] = python_version
        for name in _kernel_modules:
            module = sys.modules.get(name)
            if module is not None:
                _rebind_for_numba(module)


def _new_dispatcher(kernel: Kernel):
    import numba

    dispatcher = numba.njit(**kernel.options)(kernel.py_func)
    kernel.prepare(dispatcher)
    dispatcher.__class__ = _dispatcher_type
    dispatcher.kernel = kernel
    kernel.dispatcher = dispatcher
    return dispatcher


def _rebind_for_numba(module: types.ModuleType) -> None:
    for key, value in list(vars(module).items()):
        if isinstance(value, Kernel):
            setattr(module, key, compiled(value))
        elif id(value) in _compiled_versions:
            setattr(module, key, _compiled_versions[id(value)])


def _numba_call(dispatcher, *args):  # replaced by numba's own call in _use_numba
    raise AssertionError("numba is not in use yet")


# --- the interpreted twins ----------------------------------------------------------------
# A kernel's twin is its Python function with its module's globals replaced by a copy in
# which every kernel is a twin too, so that interpreted code calls interpreted code
# directly (no dispatch per call: the predicates are called millions of times).

_twin_modules: dict[str, types.ModuleType] = {}


def interpreted(kernel) -> types.FunctionType:
    """The interpreted twin of a kernel (a Kernel or its dispatcher): a plain function."""
    if not isinstance(kernel, Kernel):
        kernel = kernel.kernel
    twin = kernel.twin
    if twin is None:
        with _lock:
            twin = kernel.twin = _twin_function(kernel.py_func, _twin_module(kernel.py_func.__module__))
    return twin


def _twin_function(fn, module: types.ModuleType) -> types.FunctionType:
    twin = types.FunctionType(fn.__code__, module.__dict__, fn.__name__, fn.__defaults__, fn.__closure__)
    twin.__kwdefaults__ = fn.__kwdefaults__
    twin.__doc__ = fn.__doc__
    return twin


def _twin_module(name: str) -> types.ModuleType:
    module = _twin_modules.get(name)
    if module is None:
        module = _twin_modules[name] = types.ModuleType(name)
        originals = dict(vars(sys.modules[name]))
        module.__dict__.update(originals)
        for key, value in originals.items():
            module.__dict__[key] = _twin_value(value)
    return module


def _twin_value(value):
    if id(value) in _compiled_stand_ins:
        return _compiled_stand_ins[id(value)]
    kernel = value if isinstance(value, Kernel) else None
    if _dispatcher_type is not None and isinstance(value, _dispatcher_type):
        kernel = value.kernel
    if kernel is not None:
        if kernel.twin is None:
            kernel.twin = _twin_function(kernel.py_func, _twin_module(kernel.py_func.__module__))
        return kernel.twin
    if isinstance(value, types.ModuleType) and value.__name__ in _kernel_modules:
        return _twin_module(value.__name__)
    return value
