"""Chipmunk's C functions called from numba: the two that a physics substep needs.

:func:`racing.physics.substeps` runs every substep of a control step in one compiled
call: the :mod:`pymunk.batch` read of every body (``cpSpaceEachBody`` with pymunk's
batched getter), the tyre kernel, the batched write (the setter) and ``cpSpaceStep``.
Those are the same native calls, with the same arguments and in the same order, that
:class:`racing.batch.BodyBatch` and ``pymunk.Space.step`` make from Python, so the
physics is bit for bit the same; what goes is the Python work between them (about 8 us
a substep for a 5-car race, profiled: docs/results/racing-perf-profile.md).

The functions are reached through their addresses in pymunk's cffi module
(:data:`SPACE_STEP`, :data:`SPACE_EACH_BODY`), passed to the compiled code as integers
and called through the two intrinsics below; the addresses are arguments, not
constants, so the compiled code can be cached across processes.

Collision callbacks (pymunk's ``begin`` and ``separate`` handlers, Python functions)
run inside ``cpSpaceStep`` as they do under ``Space.step``: the compiled caller holds
the GIL, and cffi's callbacks take it again re-entrantly.
"""

from __future__ import annotations

from typing import Any

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic
from pymunk._chipmunk_cffi import ffi, lib


def address(cdata: Any) -> int:
    """The address of a cffi pointer (a struct or a function), as an int."""
    return int(ffi.cast("uintptr_t", cdata))


SPACE_STEP = address(ffi.addressof(lib, "cpSpaceStep"))
"""``void cpSpaceStep(cpSpace *space, cpFloat dt)``."""
SPACE_EACH_BODY = address(ffi.addressof(lib, "cpSpaceEachBody"))
"""``void cpSpaceEachBody(cpSpace *space, cpSpaceBodyIteratorFunc func, void *data)``."""
BATCH_GET = address(ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched"))
"""pymunk.batch's getter, the ``func`` of :data:`SPACE_EACH_BODY` that :func:`pymunk.batch.get_space_bodies` passes."""
BATCH_SET = address(ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched"))
"""pymunk.batch's setter (:func:`pymunk.batch.set_space_bodies`)."""


@intrinsic
def space_step(typingctx: Any, fn: Any, space: Any, dt: Any) -> Any:
    """``fn(space, dt)`` for ``fn`` = :data:`SPACE_STEP` (both addresses as ints)."""
    sig = types.void(types.uintp, types.uintp, types.float64)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        fn_type = ir.FunctionType(ir.VoidType(), [cgutils.voidptr_t, ir.DoubleType()])
        f = builder.inttoptr(args[0], fn_type.as_pointer())
        builder.call(f, [builder.inttoptr(args[1], cgutils.voidptr_t), args[2]])
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def space_each_body(typingctx: Any, fn: Any, space: Any, func: Any, data: Any) -> Any:
    """``fn(space, func, data)`` for ``fn`` = :data:`SPACE_EACH_BODY` (every argument an address as an int)."""
    sig = types.void(types.uintp, types.uintp, types.uintp, types.uintp)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        ptr = cgutils.voidptr_t
        fn_type = ir.FunctionType(ir.VoidType(), [ptr, ptr, ptr])
        f = builder.inttoptr(args[0], fn_type.as_pointer())
        builder.call(f, [builder.inttoptr(a, ptr) for a in args[1:]])
        return context.get_dummy_value()

    return sig, codegen
