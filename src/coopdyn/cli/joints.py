"""Per-arm joint values of a scenario (``{arm name: [values]}``) → one vector in ``q`` order."""

from __future__ import annotations

import numpy as np

import coopdyn as cd
from coopdyn.model.errors import ModelError


def arm_values(system: cd.System, values: dict[str, tuple[float, ...]], start: np.ndarray,
               field: str) -> np.ndarray:
    """``start`` (n,) with the arms named in ``values`` replaced; checks names and counts."""
    q = np.array(start, dtype=float)
    for arm, v in values.items():
        if arm not in system.arm_names:
            raise ModelError(f"names no arm: {arm!r} (arms are {list(system.arm_names)})",
                             field=f"{field}.{arm}")
        s = system.joint_slice(arm)
        if len(v) != s.stop - s.start:
            raise ModelError(f"has {len(v)} values but arm {arm!r} has {s.stop - s.start} "
                             f"joints", field=f"{field}.{arm}")
        q[s] = v
    return q
