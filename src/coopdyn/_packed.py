"""Result objects that view the packed output arrays of a kernel (api layer, internal)."""

from __future__ import annotations

import numpy as np


class Packed(tuple):
    """A result viewing read-only kernel outputs: a tuple ``(out, n, m, ...)`` underneath.

    Immutable and cheap to make: ``cls((out, n, m))`` once ``out`` is read-only (a
    ``__new__`` of its own would double the cost). Subclasses name their ``_fields`` and read
    them as properties; equality is identity, as for any result holding arrays.
    """

    __slots__ = ()
    _fields: tuple[str, ...] = ()

    __eq__ = object.__eq__
    __ne__ = object.__ne__
    __hash__ = object.__hash__

    def __repr__(self) -> str:
        def show(value) -> str:
            return repr(value) if value is None else np.array2string(value, precision=4)

        fields = ", ".join(f"{k}={show(getattr(self, k))}" for k in self._fields)
        return f"{type(self).__name__}({fields})"
