"""Result objects that view the packed output arrays of a kernel (api layer, internal)."""

from __future__ import annotations

import numpy as np

slot = tuple.__getitem__
"""``slot(result, i)``: entry ``i`` of the tuple underneath a :class:`Packed` (what its
properties read; ``result[i]`` is its ``i``-th field)."""


def _rebuild(cls, slots: tuple):
    """Unpickle or copy a :class:`Packed`: its arrays are fresh copies, made read-only again."""
    for value in slots:
        if isinstance(value, np.ndarray):
            value.setflags(write=False)
    return tuple.__new__(cls, slots)


class Packed(tuple):
    """A result viewing read-only kernel outputs: a tuple ``(out, n, m, ...)`` underneath.

    Immutable and cheap to make: ``cls((out, n, m))`` once ``out`` is read-only (a
    ``__new__`` of its own would double the cost). Subclasses name their ``_fields`` and read
    them as properties (through :data:`slot`); iteration, indexing and ``len`` are over the
    fields, as in a named tuple, not over the tuple underneath. A copy or an unpickled one is
    read-only too. Equality is identity, as for any result holding arrays.
    """

    __slots__ = ()
    _fields: tuple[str, ...] = ()
    _shown: tuple[str, ...] = ()
    """Further attributes ``repr`` shows (flags such as ``regular``), not unpacked."""

    __eq__ = object.__eq__
    __ne__ = object.__ne__
    __hash__ = object.__hash__

    def __iter__(self):
        """The ``_fields`` in order, so a result unpacks like a named tuple
        (``qdd, base_acc, payload_acc, ee_wrenches = fd``)."""
        return (getattr(self, k) for k in self._fields)

    def __len__(self) -> int:
        return len(self._fields)

    def __getitem__(self, index):
        """Field ``index`` (an int, or a slice: a tuple of fields), as in a named tuple."""
        if isinstance(index, slice):
            return tuple(getattr(self, k) for k in self._fields[index])
        return getattr(self, self._fields[index])

    def __reduce__(self):
        return _rebuild, (type(self), tuple(tuple.__iter__(self)))

    def __repr__(self) -> str:
        def show(value) -> str:
            if value is None or isinstance(value, (bool, np.bool_)):
                return repr(value)
            return np.array2string(value, precision=4)

        fields = ", ".join(f"{k}={show(getattr(self, k))}" for k in self._fields + self._shown)
        return f"{type(self).__name__}({fields})"
