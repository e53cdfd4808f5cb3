"""Second-order gains from a bandwidth: ``k_p = ω²``, ``k_d = 2 ζ ω``."""

from __future__ import annotations

from coopdyn.state import check_positive


def second_order(omega: float, zeta: float = 1.0) -> tuple[float, float]:
    """``(k_p, k_d)`` (1/s², 1/s) of ``ë + k_d ė + k_p e = 0`` with natural frequency ``omega``."""
    omega = check_positive("a bandwidth", omega, " (rad/s)")
    zeta = check_positive("a damping ratio", zeta)
    return omega * omega, 2.0 * zeta * omega
