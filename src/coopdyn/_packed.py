"""Result objects that view the packed output arrays of a kernel (api layer, internal)."""

from __future__ import annotations

import numpy as np


class Packed(tuple):
    """A result viewing read-only kernel outputs: a tuple ``(out, n, m, ...)`` underneath.

    Immutable and cheap to make: ``cls((out, n, m))`` once ``out`` is read-only (a
    ``__new__`` of its own would double the cost). Subclasses name their ``_fields`` and read
    them as properties; iteration and ``len`` are over the fields, not the tuple underneath.
    Equality is identity, as for any result holding arrays.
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

    def __repr__(self) -> str:
        def show(value) -> str:
            if value is None or isinstance(value, (bool, np.bool_)):
                return repr(value)
            return np.array2string(value, precision=4)

        fields = ", ".join(f"{k}={show(getattr(self, k))}" for k in self._fields + self._shown)
        return f"{type(self).__name__}({fields})"
