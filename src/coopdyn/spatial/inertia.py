"""Rigid-body spatial inertia.

About a frame origin, with mass ``m``, first moment ``h = m c`` and rotational inertia
``Ī`` about the origin (DESIGN.md, RBDA eq. 2.63):

    I = [[Ī, h̃], [h̃ᵀ, m 1]],   Ī = I_c + m c̃ c̃ᵀ.

Kernels keep an inertia as the triple ``(m, h, Ī)``, which stays closed under sums and
coordinate changes, so composite inertias never need a 6×6 product.
"""

from __future__ import annotations

import numpy as np

from coopdyn._jit import jit, jit_inline
from coopdyn.spatial.rotation import skew_squared


@jit
def spatial_inertia_parameters(mass, com, inertia_com):
    """``(h, Ī)`` about the frame origin from mass (kg), COM (3,) m, and inertia about the COM (3, 3)."""
    return mass * com, inertia_com - mass * skew_squared(com)      # c̃ c̃ᵀ = −c̃²


@jit
def spatial_inertia(mass, com, inertia_com):
    """6×6 spatial inertia about the frame origin, ``[[Ī, m c̃], [m c̃ᵀ, m 1]]``.

    mass in kg; com (3,) in m, frame coordinates; inertia_com (3, 3) kg·m² about the COM.
    """
    h, Ibar = spatial_inertia_parameters(mass, com, inertia_com)
    I = np.empty((6, 6))
    rigid_inertia_matrix_into(mass, h, Ibar, I)
    return I


@jit_inline
def rigid_inertia_apply_into(m, h, Ibar, v, out):
    """``out = I v`` = ``[Ī ω + h × v_o; m v_o − h × ω]`` for the inertia ``(m, h, Ī)``."""
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    for k in range(3):
        out[k] = Ibar[k, 0] * w0 + Ibar[k, 1] * w1 + Ibar[k, 2] * w2
    out[0] += h[1] * u2 - h[2] * u1
    out[1] += h[2] * u0 - h[0] * u2
    out[2] += h[0] * u1 - h[1] * u0
    out[3] = m * u0 - (h[1] * w2 - h[2] * w1)
    out[4] = m * u1 - (h[2] * w0 - h[0] * w2)
    out[5] = m * u2 - (h[0] * w1 - h[1] * w0)


@jit_inline
def rigid_bias_add_into(m, h, Ibar, v, out):
    """``out += v ×* (I v)`` (RBDA eq. 5.9's velocity term) for the inertia ``(m, h, Ī)``:
    with ``I v = [L; p]``, ``v ×* [L; p] = [ω × L + v_o × p; ω × p]``."""
    w0, w1, w2, u0, u1, u2 = v[0], v[1], v[2], v[3], v[4], v[5]
    L0 = Ibar[0, 0] * w0 + Ibar[0, 1] * w1 + Ibar[0, 2] * w2 + h[1] * u2 - h[2] * u1
    L1 = Ibar[1, 0] * w0 + Ibar[1, 1] * w1 + Ibar[1, 2] * w2 + h[2] * u0 - h[0] * u2
    L2 = Ibar[2, 0] * w0 + Ibar[2, 1] * w1 + Ibar[2, 2] * w2 + h[0] * u1 - h[1] * u0
    p0 = m * u0 - (h[1] * w2 - h[2] * w1)
    p1 = m * u1 - (h[2] * w0 - h[0] * w2)
    p2 = m * u2 - (h[0] * w1 - h[1] * w0)
    out[0] += w1 * L2 - w2 * L1 + u1 * p2 - u2 * p1
    out[1] += w2 * L0 - w0 * L2 + u2 * p0 - u0 * p2
    out[2] += w0 * L1 - w1 * L0 + u0 * p1 - u1 * p0
    out[3] += w1 * p2 - w2 * p1
    out[4] += w2 * p0 - w0 * p2
    out[5] += w0 * p1 - w1 * p0


@jit
def rigid_inertia_apply(m, h, Ibar, v):
    """``I v`` (6,): momentum ``[L; p]`` about the frame origin, N·m·s and N·s, of the
    inertia ``(m, h, Ī)`` moving with ``v`` (6,) ``[ω; v_o]``, rad/s and m/s.

    m kg; h (3,) first moment ``m c``, kg·m; Ibar (3, 3) rotational inertia about the
    frame origin, kg·m²; all in one frame's coordinates.
    """
    out = np.empty(6)
    rigid_inertia_apply_into(m, h, Ibar, v, out)
    return out


@jit_inline
def rigid_inertia_add(h, Ibar, h_acc, Ibar_acc):
    """Add ``(h, Ī)`` to ``(h_acc, Ī_acc)``, all in one set of coordinates (the caller adds the mass)."""
    for i in range(3):
        h_acc[i] += h[i]
        for j in range(3):
            Ibar_acc[i, j] += Ibar[i, j]


@jit_inline
def rigid_inertia_to_parent_add(m, h, Ibar, E, r, h_acc, Ibar_acc):
    """Add ``Xᵀ I X`` (B → A coordinates) of ``(m, h, Ī)`` to ``(h_acc, Ī_acc)``.

    RBDA eq. 2.66: with ``y = Eᵀ h``, ``h_A = y + m r`` and
    ``Ī_A = Eᵀ Ī E − m r̃ r̃ − r̃ ỹ − ỹ r̃``. The mass is unchanged; the caller adds it.
    """
    y0 = E[0, 0] * h[0] + E[1, 0] * h[1] + E[2, 0] * h[2]
    y1 = E[0, 1] * h[0] + E[1, 1] * h[1] + E[2, 1] * h[2]
    y2 = E[0, 2] * h[0] + E[1, 2] * h[1] + E[2, 2] * h[2]
    r0, r1, r2 = r[0], r[1], r[2]
    h_acc[0] += y0 + m * r0
    h_acc[1] += y1 + m * r1
    h_acc[2] += y2 + m * r2
    # Eᵀ Ī E
    for i in range(3):
        for j in range(3):
            s = 0.0
            for k in range(3):
                t = Ibar[k, 0] * E[0, j] + Ibar[k, 1] * E[1, j] + Ibar[k, 2] * E[2, j]
                s += E[k, i] * t
            Ibar_acc[i, j] += s
    # −m r̃ r̃ = m (|r|² 1 − r rᵀ);  −(r̃ ỹ + ỹ r̃) = 2 (r·y) 1 − r yᵀ − y rᵀ
    rr = r0 * r0 + r1 * r1 + r2 * r2
    ry = r0 * y0 + r1 * y1 + r2 * y2
    rv = (r0, r1, r2)
    yv = (y0, y1, y2)
    for i in range(3):
        for j in range(3):
            d = (m * rr + 2.0 * ry) if i == j else 0.0
            Ibar_acc[i, j] += d - m * rv[i] * rv[j] - rv[i] * yv[j] - yv[i] * rv[j]


@jit
def rigid_inertia_to_parent(m, h, Ibar, E, r):
    """``Xᵀ I X``: the inertia ``(m, h, Ī)`` in B coordinates expressed in A → ``(h_A, Ī_A)``.

    m kg; h (3,) first moment ``m c``, kg·m; Ibar (3, 3) rotational inertia, kg·m²; h and
    Ī in B coordinates about B's origin.
    E (3, 3) rotates A coordinates into B, r (3,) B's origin in A coordinates, m.
    Returns h_A (3,) kg·m and Ī_A (3, 3) kg·m², A coordinates about A's origin (mass unchanged).
    """
    h_acc = np.zeros(3)
    Ibar_acc = np.zeros((3, 3))
    rigid_inertia_to_parent_add(m, h, Ibar, E, r, h_acc, Ibar_acc)
    return h_acc, Ibar_acc


@jit_inline
def rigid_inertia_matrix_into(m, h, Ibar, out):
    """The 6×6 matrix ``[[Ī, h̃], [h̃ᵀ, m 1]]`` of the inertia ``(m, h, Ī)`` into ``out`` (element-wise:
    slice assignment is slow in compiled code)."""
    h0, h1, h2 = h[0], h[1], h[2]
    for i in range(3):
        for j in range(3):
            out[i, j] = Ibar[i, j]
            out[3 + i, 3 + j] = m if i == j else 0.0
    out[0, 3], out[0, 4], out[0, 5] = 0.0, -h2, h1
    out[1, 3], out[1, 4], out[1, 5] = h2, 0.0, -h0
    out[2, 3], out[2, 4], out[2, 5] = -h1, h0, 0.0
    out[3, 0], out[4, 0], out[5, 0] = 0.0, -h2, h1
    out[3, 1], out[4, 1], out[5, 1] = h2, 0.0, -h0
    out[3, 2], out[4, 2], out[5, 2] = -h1, h0, 0.0
