"""Load distribution: sharing a payload wrench among the grasps (Eq. 16), and internal wrenches.

``Wᵀ f_e = f_o`` has ``6m`` unknowns and 6 equations. coopdyn takes the solution of least
norm in the unit-consistent metric

    ‖f_e‖²_Q = Σ_j ( |n_j|² / ℓ² + |f_j|² ),    ℓ² = max(mean_j |r_j|², (1 cm)²),

with each EE wrench about its own EE origin and ``r_j`` the grasp offset from the payload
COM. Moments are weighed against forces by the grasp's own length scale ``ℓ`` (N² units
throughout), at least :data:`~coopdyn.model.compile.GRASP_LENGTH_FLOOR`; ``ℓ²`` is a model
constant (``system.grasp_length_sq``), since rotating the payload does not change the
distances. The internal (squeeze) wrench is the ``Q``-orthogonal complement: the part of
``f_e`` in the null space of ``Wᵀ``.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit
from coopdyn.algorithms.dense import back_substitute, cholesky_factor_into, forward_substitute


@jit
def resultant(offsets, f_e):
    """``Wᵀ f_e`` (6,): the EE wrenches (m, 6) summed at the payload COM, world (Eq. 16)."""
    f_o = np.zeros(6)
    for j in range(offsets.shape[0]):
        r = offsets[j]
        f = f_e[j]
        f_o[0] += f[0] + r[1] * f[5] - r[2] * f[4]
        f_o[1] += f[1] + r[2] * f[3] - r[0] * f[5]
        f_o[2] += f[2] + r[0] * f[4] - r[1] * f[3]
        f_o[3] += f[3]
        f_o[4] += f[4]
        f_o[5] += f[5]
    return f_o


@jit
def minimum_norm_distribution(offsets, l2, f_o):
    """The ``Q``-least ``f_e`` (m, 6) with ``Wᵀ f_e = f_o``: ``Q⁻¹W (WᵀQ⁻¹W)⁻¹ f_o`` (``l2 = ℓ²``)."""
    f_e = np.empty((offsets.shape[0], 6))
    minimum_norm_distribution_into(offsets, l2, f_o, f_e)
    return f_e


@jit
def minimum_norm_distribution_into(offsets, l2, f_o, f_e):
    """:func:`minimum_norm_distribution` into ``f_e`` (m, 6).

    Solved in the scaled unknowns ``μ = diag(ℓ 1, 1) λ`` with offsets ``ρ_j = r_j / ℓ``, where
    ``Σ_j W_jᵀ Q⁻¹ W_j`` is of order one whatever ``ℓ`` (it scales as ``ℓ²`` in ``λ``: grasps
    1e-7 m from the COM made its factor meaningless).
    """
    m = offsets.shape[0]
    ell = np.sqrt(l2)
    G = np.zeros((6, 6))                  # D⁻¹ (Σ_j W_jᵀ Q⁻¹ W_j) D⁻¹, D = diag(ℓ 1, 1)
    for j in range(m):
        r0, r1, r2 = offsets[j, 0] / ell, offsets[j, 1] / ell, offsets[j, 2] / ell
        rho = (r0, r1, r2)
        rr = r0 * r0 + r1 * r1 + r2 * r2
        for a in range(3):
            G[a, a] += 1.0 + rr
            G[3 + a, 3 + a] += 1.0
            for b in range(3):
                G[a, b] -= rho[a] * rho[b]
        # coupling: [[1 − ρ̃ ρ̃, ρ̃], [−ρ̃, 1]]
        G[0, 4] -= r2
        G[0, 5] += r1
        G[1, 3] += r2
        G[1, 5] -= r0
        G[2, 3] -= r1
        G[2, 4] += r0
    for a in range(3):
        for b in range(3):
            G[3 + b, a] = G[a, 3 + b]
    mu = np.empty(6)
    for a in range(3):
        mu[a] = f_o[a] / ell
        mu[3 + a] = f_o[3 + a]
    cholesky_factor_into(G, G)            # positive definite, eigenvalues of order m
    forward_substitute(G, mu)
    back_substitute(G, mu)
    for j in range(m):                    # f_j = Q⁻¹ W_j λ = [ℓ μ_n; μ_f − ρ_j × μ_n]
        r0, r1, r2 = offsets[j, 0] / ell, offsets[j, 1] / ell, offsets[j, 2] / ell
        f_e[j, 0], f_e[j, 1], f_e[j, 2] = ell * mu[0], ell * mu[1], ell * mu[2]
        f_e[j, 3] = mu[3] - (r1 * mu[2] - r2 * mu[1])
        f_e[j, 4] = mu[4] - (r2 * mu[0] - r0 * mu[2])
        f_e[j, 5] = mu[5] - (r0 * mu[1] - r1 * mu[0])


@jit
def distribute(offsets, l2, f_o, f_int):
    """``f_e = f_min(f_o) + P_N f_int`` (m, 6): the least-norm share plus the requested squeeze.

    ``P_N f_int = f_int − f_min(Wᵀ f_int)``, so ``f_e = f_min(f_o − Wᵀ f_int) + f_int``.
    ``f_int`` (m, 6) or (0, 6) for none.
    """
    f_e = np.empty((offsets.shape[0], 6))
    distribute_into(offsets, l2, f_o, f_int, f_e)
    return f_e


@jit
def distribute_into(offsets, l2, f_o, f_int, f_e):
    """:func:`distribute` into ``f_e`` (m, 6)."""
    if f_int.shape[0] == 0:
        minimum_norm_distribution_into(offsets, l2, f_o, f_e)
        return
    rest = resultant(offsets, f_int)
    for k in range(6):
        rest[k] = f_o[k] - rest[k]
    minimum_norm_distribution_into(offsets, l2, rest, f_e)
    for j in range(f_e.shape[0]):
        for k in range(6):
            f_e[j, k] += f_int[j, k]


@jit
def internal_part(offsets, l2, f_e):
    """The internal (squeeze) part of ``f_e`` (m, 6): ``f_e − f_min(Wᵀ f_e)``."""
    out = minimum_norm_distribution(offsets, l2, resultant(offsets, f_e))
    for j in range(out.shape[0]):
        for k in range(6):
            out[j, k] = f_e[j, k] - out[j, k]
    return out
