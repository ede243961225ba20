"""Every body of a pymunk space read and written in one native call, into numpy views.

:mod:`pymunk.batch` (pymunk >= 6.7, marked experimental) walks a space's bodies in C
and packs the selected fields into a float buffer and an int buffer. Its Python
wrappers allocate a ``pmBatchedData`` struct and a cffi buffer on every call, which
for a race's 5 cars costs more than the per-body calls it replaces (profiled: the
race got slower). :class:`BodyBatch` keeps one struct and one native array per
direction for the life of a world and exposes them as numpy views, so a substep's
read or write is one ``cpSpaceEachBody`` call and no Python work per body.

It drives the same native iterators as :func:`pymunk.batch.get_space_bodies` and
:func:`pymunk.batch.set_space_bodies` (the record layout is
:func:`pymunk.batch.get_body_layout`'s), through pymunk's cffi module: the
pyproject pins pymunk's minor version for that reason, and ``tests/racing/test_batch.py``
checks the rows against the bodies' own properties.

Rows come in the space's internal order, which changes when a body is removed;
:meth:`BodyBatch.ids` gives each row's ``Body.id`` to map them.

Compiled code can drive the same iterators without Python: :attr:`BodyBatch.reader` and
:attr:`BodyBatch.writer` expose each direction's struct address, float buffer and float
count (:mod:`racing._native`, :func:`racing.physics.substeps`).
"""

from __future__ import annotations

import numpy as np
import pymunk
from pymunk import batch
from pymunk._chipmunk_cffi import ffi, lib

_GET = ffi.addressof(lib, "pmSpaceBodyGetIteratorFuncBatched")
_SET = ffi.addressof(lib, "pmSpaceBodySetIteratorFuncBatched")


class _Native:
    """One ``pmBatchedData`` with its float and int arrays, allocated once, and numpy views of them."""

    def __init__(self, fields: batch.BodyFields, capacity: int) -> None:
        layout = batch.get_body_layout(fields)
        self.float_stride, self.int_stride = layout.float_stride, layout.int_stride
        # pmFloatArrayPush reallocates when fewer than 3 slots are free: keep a margin so it never does
        # (the numpy views below would then point at freed memory).
        n_float, n_int = max(self.float_stride, 1) * capacity + 8, max(self.int_stride, 1) * capacity + 8
        self.floats = ffi.gc(lib.pmFloatArrayNew(n_float), lib.pmFloatArrayFree)
        self.ints = ffi.gc(lib.pmIntArrayNew(n_int), lib.pmIntArrayFree)
        self.data = ffi.new("pmBatchedData *")
        self.data.fields = fields.value
        self.data.floatArray = self.floats
        self.data.intArray = self.ints
        self.float_view = np.frombuffer(ffi.buffer(self.floats.arr, 8 * n_float), dtype=np.float64)
        self.int_view = np.frombuffer(ffi.buffer(self.ints.arr, ffi.sizeof("uintptr_t") * n_int), dtype=np.uintp)
        self._arrays = (self.floats.arr, self.ints.arr)
        self.address = int(ffi.cast("uintptr_t", self.data))
        """The ``pmBatchedData *`` as an int, for compiled callers (:func:`racing.physics.substeps`)."""
        self.float_count = np.frombuffer(ffi.buffer(self.floats, ffi.sizeof("pmFloatArray")), dtype=np.int32)[:1]
        """A view of the float array's ``num`` (floats pushed so far; the setter's read cursor)."""

    def check(self) -> None:
        if (self.floats.arr, self.ints.arr) != self._arrays:  # pragma: no cover (the margin prevents it)
            raise RuntimeError("pymunk.batch reallocated its buffer: more bodies than the capacity")


class BodyBatch:
    """Batched reads and writes of one space's bodies (at most ``capacity`` of them).

    Args:
        space: the space.
        read: the fields :meth:`read` returns (``BODY_ID`` goes to :meth:`ids`).
        write: the fields :meth:`write` sets, from :attr:`out`.
        capacity: the most bodies the space holds, its static body included.
    """

    def __init__(self, space: pymunk.Space, read: batch.BodyFields, write: batch.BodyFields, capacity: int) -> None:
        self._space = space._space
        self._read = _Native(read, capacity)
        self._write = _Native(write, capacity)
        self._has_ids = bool(read & batch.BodyFields.BODY_ID)
        self.read_stride, self.write_stride = self._read.float_stride, self._write.float_stride
        self.capacity = capacity
        self.out = self._write.float_view[: self.write_stride * capacity]
        """The rows :meth:`write` sets, flat (``write_stride`` floats per body, in row order): fill in place."""
        self.reader, self.writer = self._read, self._write
        """Each direction's native data (``address``, ``float_view``, ``float_count``), for compiled callers.

        A compiled read must set ``float_count[0] = 0`` before ``cpSpaceEachBody`` (as :meth:`read` does) and
        must not read ``BODY_ID`` (whose int count it could not reset); a write likewise."""

    def read(self) -> np.ndarray:
        """The float rows of every body, flat (``read_stride`` per body), in the space's order.

        A view, valid until the next call.
        """
        native = self._read
        native.floats.num = 0
        native.ints.num = 0
        lib.cpSpaceEachBody(self._space, _GET, native.data)
        native.check()
        return native.float_view[: native.floats.num]

    def ids(self) -> np.ndarray:
        """``Body.id`` of each row of the last :meth:`read` (which must include ``BODY_ID``)."""
        if not self._has_ids:
            raise ValueError("this BodyBatch reads no BODY_ID; include BodyFields.BODY_ID in read")
        return self._read.int_view[: self._read.ints.num]

    def write(self) -> None:
        """Set the ``write`` fields of every body from :attr:`out`, row by row in the space's order."""
        native = self._write
        native.floats.num = 0  # the setter reads from the start
        lib.cpSpaceEachBody(self._space, _SET, native.data)
