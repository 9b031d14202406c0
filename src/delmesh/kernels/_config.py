"""The one place where numba compilation flags are set for every kernel.

Kernels are compiled with ``cache=True`` so that a second process loads machine code
from ``__pycache__`` instead of recompiling (first-run compile is the slow part), and
never with ``fastmath``: the exact predicates rely on IEEE-754 round-to-nearest
semantics and on the compiler not re-associating floating-point sums. The decorators
make ``_engine.Kernel``s: numba is imported, and the dispatchers made, only when a
kernel is first run compiled (_engine's rule), so what needs numba imports it inside
(``_prepare``, ``_listen_for_compilations``, ``_stack_empty_intrinsic``).
"""
import logging

import numpy as np

from . import _engine

JIT_OPTIONS = dict(cache=True, nogil=True, fastmath=False, error_model="numpy")

# Said once per process when numba starts compiling a delmesh kernel, which happens only
# where its cache has none for this machine: a first run is otherwise silent for a minute
# or more. A log record of the "delmesh" logger (the CLI prints it on stderr), not a
# warning: nothing is wrong.
COMPILE_NOTICE = ("compiling delmesh's kernels for this machine, once (up to a minute or two; later "
                  "processes load them from numba's cache, and `delmesh --compile` compiles them all)")
log = logging.getLogger("delmesh")
_compile_notice = {"said": False, "listening": False}  # (a dict: set from inside functions)


def _prepare(dispatcher) -> None:
    """What every dispatcher gets when numba makes it (the Kernel's ``prepare``).

    Calls from compiled code type their constant arguments as plain numbers: numba
    compiles a function called from another with a constant argument (``f(a, 4)``) for
    that value (``Literal[int](4)``), one more compilation for every distinct constant
    at every call site. The constants still reach LLVM, which folds them.
    """
    from numba.core import types

    typed = dispatcher.get_call_template

    def get_call_template(args, kws):
        return typed(tuple(types.unliteral(a) for a in args), {k: types.unliteral(v) for k, v in kws.items()})

    dispatcher.get_call_template = get_call_template
    if not _compile_notice["listening"]:
        _compile_notice["listening"] = True
        _listen_for_compilations()


def _listen_for_compilations() -> None:
    """Log COMPILE_NOTICE at the first compilation of a delmesh kernel in this process
    (numba sends "numba:compile" only on a cache miss)."""
    from numba.core import event

    class CompileNotice(event.Listener):
        def on_start(self, event) -> None:
            if not _compile_notice["said"] and event.data["dispatcher"].py_func.__module__.startswith("delmesh."):
                _compile_notice["said"] = True
                log.info(COMPILE_NOTICE)

        def on_end(self, event) -> None:
            pass

    event.register("numba:compile", CompileNotice())


def kernel(fn=None, *, polls: str | None = None):
    """Decorate a kernel: compiled with the project's flags, or interpreted (_engine).

    ``@kernel(polls="progress")``: the kernel writes its progress to that argument now
    and then, so that an interpreted run can be stopped there (_engine, rule 3).
    """
    if fn is None:
        return lambda f: _engine.register(f, JIT_OPTIONS, _prepare, polls)
    return _engine.register(fn, JIT_OPTIONS, _prepare)


def helper(fn):
    """Like ``kernel``, for small helpers that take arrays but never allocate.

    Compiled without numba's reference-counting runtime (``_nrt=False``), so calling
    them from another module costs what their body costs, not the atomic increments of
    reference counting (docs/design-notes.md). They must not create arrays.
    """
    return _engine.register(fn, dict(JIT_OPTIONS, _nrt=False), _prepare)


def inlined_helper(fn):
    """A ``helper`` inlined into its callers at numba's IR level.

    LLVM does not inline helpers that take many arrays (each 1-d array argument is
    passed as seven machine words), and the calls themselves then cost on hot paths
    (docs/design-notes.md). Each inlined call site is compiled again, so this is for
    helpers with one or a few call sites on hot paths.
    """
    return _engine.register(fn, dict(JIT_OPTIONS, _nrt=False, inline="always"), _prepare)


def stack_empty(n):
    """A float64 work array of length ``n`` (a constant): in compiled code on the
    caller's stack (_stack_empty_intrinsic), interpreted an ordinary array."""
    return np.empty(n)


def _stack_empty_intrinsic():
    """stack_empty in compiled code: a work array on the caller's stack.

    It has no reference-counted owner, so kernels that need scratch space (the exact
    predicates' expansions) can be compiled as ``helper``s; the buffer lives as long as
    the calling function's frame, so it must not be returned.
    """
    from llvmlite import ir
    from numba.core import cgutils, types
    from numba.extending import intrinsic

    @intrinsic
    def stack_empty(typingctx, n):
        if not isinstance(n, types.IntegerLiteral):
            return None
        length = n.literal_value
        array_type = types.Array(types.float64, 1, "C")

        def codegen(context, builder, signature, args):
            double = context.get_data_type(types.float64)
            buffer = cgutils.alloca_once(builder, double, size=length)
            array = context.make_array(array_type)(context, builder)
            intp = context.get_value_type(types.intp)
            itemsize = context.get_abi_sizeof(double)
            context.populate_array(
                array,
                data=buffer,
                shape=[ir.Constant(intp, length)],
                strides=[ir.Constant(intp, itemsize)],
                itemsize=ir.Constant(intp, itemsize),
                meminfo=None,
            )
            return array._getvalue()

        return array_type(n), codegen

    return stack_empty


_engine.stand_in(stack_empty, _stack_empty_intrinsic)
