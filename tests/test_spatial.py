"""Spatial-algebra identities, property-based (hypothesis)."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import expm
from scipy.spatial.transform import Rotation

from coopdyn import spatial as sp

finite = st.floats(-3.0, 3.0, allow_nan=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
vec6 = st.tuples(*[finite] * 6).map(np.array)
seeds = st.integers(0, 2**32 - 1)


def rotation(seed):
    return Rotation.random(random_state=seed).as_matrix()


@given(seeds)
def test_quaternion_round_trip(seed):
    R = rotation(seed)
    q = sp.rotation_to_quat(R)
    assert abs(np.linalg.norm(q) - 1) < 1e-14 and q[3] >= 0
    np.testing.assert_allclose(sp.quat_to_rotation(q), R, atol=1e-14)
    np.testing.assert_allclose(abs(q @ Rotation.from_matrix(R).as_quat()), 1.0, atol=1e-14)


@given(seeds, seeds)
def test_quaternion_product_is_rotation_product(a, b):
    Ra, Rb = rotation(a), rotation(b)
    q = sp.quat_multiply(sp.rotation_to_quat(Ra), sp.rotation_to_quat(Rb))
    np.testing.assert_allclose(sp.quat_to_rotation(q), Ra @ Rb, atol=1e-14)


@given(vec3)
def test_so3_exp_log(w):
    angle = np.linalg.norm(w)
    if angle > np.pi - 1e-9:
        w = w / angle * (angle % np.pi)
    R = sp.so3_exp(w)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    np.testing.assert_allclose(R, expm(sp.skew(w)), atol=1e-13)
    np.testing.assert_allclose(sp.so3_exp(sp.so3_log(R)), R, atol=1e-13)


@given(seeds, st.floats(0.0, 1e-7))
def test_so3_log_near_pi_and_zero(seed, eps):
    axis = Rotation.random(random_state=seed).as_rotvec()
    axis /= np.linalg.norm(axis)
    for angle in (np.pi - eps, eps):
        R = sp.axis_angle_rotation(axis, angle)
        np.testing.assert_allclose(sp.so3_exp(sp.so3_log(R)), R, atol=1e-12)


@given(st.floats(-3.1, 3.1), st.floats(-1.5, 1.5), st.floats(-3.1, 3.1))
def test_rpy_matches_urdf_convention(r, p, y):
    R = sp.rpy_to_rotation(np.array([r, p, y]))
    np.testing.assert_allclose(R, Rotation.from_euler("ZYX", [y, p, r]).as_matrix(), atol=1e-14)
    np.testing.assert_allclose(sp.rpy_to_rotation(sp.rotation_to_rpy(R)), R, atol=1e-12)


@given(seeds, vec3, vec6, vec6)
def test_transforms_agree_with_matrices_and_preserve_power(seed, r, m, f):
    E = rotation(seed)
    X = sp.xmat(E, r)
    np.testing.assert_allclose(sp.motion_transform(E, r, m), X @ m, atol=1e-12)
    np.testing.assert_allclose(sp.motion_transform_inverse(E, r, m), np.linalg.solve(X, m), atol=1e-11)
    np.testing.assert_allclose(sp.force_transform_transpose(E, r, f), X.T @ f, atol=1e-12)
    # power m·f is frame independent: (X m)·(X⁻ᵀ f) = m·f
    np.testing.assert_allclose((X @ m) @ np.linalg.solve(X.T, f), m @ f, atol=1e-10)


@given(vec6, vec6, vec6)
def test_cross_operators(v, m, f):
    np.testing.assert_allclose(sp.cross_motion(v, m), sp.crm(v) @ m, atol=1e-12)
    np.testing.assert_allclose(sp.cross_force(v, f), sp.crf(v) @ f, atol=1e-12)
    np.testing.assert_allclose(sp.crf(v), -sp.crm(v).T, atol=0)
    np.testing.assert_allclose(sp.cross_motion(v, v), np.zeros(6), atol=1e-12)
    # (v × m)·f = −m·(v ×* f)
    np.testing.assert_allclose(sp.cross_motion(v, m) @ f, -(m @ sp.cross_force(v, f)), atol=1e-10)


@given(seeds, st.floats(0.1, 10.0), vec3, vec3, vec6)
def test_inertia_forms(seed, mass, com, r, v):
    A = Rotation.random(random_state=seed).as_matrix()
    Ic = A @ np.diag([1.0, 1.5, 2.0]) @ A.T * 0.1
    I = sp.spatial_inertia(mass, com, Ic)
    assert np.all(np.linalg.eigvalsh(I) > 0)
    h, Ibar = sp.spatial_inertia_parameters(mass, com, Ic)
    np.testing.assert_allclose(sp.rigid_inertia_apply(mass, h, Ibar, v), I @ v, atol=1e-11)
    E = rotation(seed + 1)
    X = sp.xmat(E, r)
    hA, IbarA = sp.rigid_inertia_to_parent(mass, h, Ibar, E, r)
    IA = X.T @ I @ X
    np.testing.assert_allclose(IbarA, IA[:3, :3], atol=1e-10)
    np.testing.assert_allclose(sp.skew(hA), IA[:3, 3:], atol=1e-10)
    # kinetic energy is frame independent
    np.testing.assert_allclose(v @ I @ v, (np.linalg.solve(X, v)) @ IA @ np.linalg.solve(X, v), rtol=1e-9)


@given(vec6)
def test_se3_exp_matches_matrix_exponential(xi):
    twist = np.zeros((4, 4))
    twist[:3, :3] = sp.skew(xi[:3])
    twist[:3, 3] = xi[3:]
    np.testing.assert_allclose(sp.se3_exp(xi), expm(twist), atol=1e-11)


@given(seeds, vec3)
def test_pose_error_is_zero_at_target_and_inverse(seed, p):
    T = sp.homogeneous(rotation(seed), p)
    np.testing.assert_allclose(sp.pose_error(T, T), np.zeros(6), atol=1e-14)
    np.testing.assert_allclose(sp.pose_inverse(T) @ T, np.eye(4), atol=1e-13)


def test_python_face_takes_lists_tuples_and_ints():
    """Array-likes become float64 arrays: one compiled variant, no reflected lists."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        T = sp.homogeneous(np.eye(3), [0, 0.5, 1])          # a mixed int/float list
        np.testing.assert_array_equal(T[:3, 3], [0.0, 0.5, 1.0])
        np.testing.assert_array_equal(sp.skew((1, 2, 3)), sp.skew(np.array([1.0, 2.0, 3.0])))
        R = sp.axis_angle_rotation([0, 0, 1], 1)
        np.testing.assert_allclose(R, sp.so3_exp(np.array([0.0, 0.0, 1.0])), atol=1e-15)
        strided = np.arange(6.0)[::2]
        np.testing.assert_array_equal(sp.skew(strided), sp.skew(strided.copy()))
    for kernel in (sp.skew.kernel, sp.homogeneous.kernel, sp.axis_angle_rotation.kernel):
        assert not any("list" in str(sig) or "int" in str(sig) or "UniTuple" in str(sig)
                       for sig in kernel.signatures), kernel.signatures
    assert sp.homogeneous.py_func(np.eye(3), np.ones(3))[0, 3] == 1.0


@given(seeds, seeds, vec3, vec3)
def test_pose_error_is_the_world_correction_onto_the_target(a, b, p, p_target):
    T, T_target = sp.homogeneous(rotation(a), p), sp.homogeneous(rotation(b), p_target)
    e = sp.pose_error(T, T_target)
    np.testing.assert_allclose(sp.so3_exp(e[:3]) @ T[:3, :3], T_target[:3, :3], atol=1e-12)
    np.testing.assert_allclose(e[3:], p_target - p, atol=1e-14)
    assert np.linalg.norm(e[:3]) <= np.pi + 1e-12


@given(vec3)
def test_spatial_inertia_parameters_shift_the_com_inertia(com):
    Ic = np.diag([0.1, 0.2, 0.3])
    h, Ibar = sp.spatial_inertia_parameters(2.0, com, Ic)
    C = sp.skew(com)
    np.testing.assert_allclose(h, 2.0 * com, atol=0)
    np.testing.assert_allclose(Ibar, Ic + 2.0 * C @ C.T, atol=1e-13)       # RBDA eq. 2.63


@given(seeds, st.floats(0.1, 10.0))
def test_congruence_and_unnormalised_quaternion(seed, scale):
    """``R A Rᵀ`` written out (exactly symmetric) and the rotation of ``q/|q|`` formed from ``q``."""
    from coopdyn.spatial.linalg3 import congruence3_into
    from coopdyn.spatial.rotation import normalized_quat_to_rotation

    R = rotation(seed)
    B = np.random.default_rng(seed).normal(size=(3, 3))
    A = B + B.T
    out = np.empty((3, 3))
    congruence3_into(R, A, out)
    np.testing.assert_allclose(out, R @ A @ R.T, atol=1e-13)
    assert np.array_equal(out, out.T)
    q = scale * sp.rotation_to_quat(R)
    np.testing.assert_allclose(normalized_quat_to_rotation(q), R, atol=1e-14)


@given(seeds, vec3, st.floats(0.1, 100.0))
def test_payload_inertia_about_base_origin(seed, d, mass):
    """The payload's 6×6 inertia about ``O`` added in place equals the rigid-inertia matrix of
    ``(m, m d, I + m (|d|² 1 − d dᵀ))`` (parallel-axis theorem)."""
    import coopdyn as cd
    from coopdyn.algorithms.inverse import payload_inertia_about_add
    from coopdyn.spatial.inertia import rigid_inertia_matrix_into

    system = cd.examples.load().model.system.copy()
    system["payload_mass"] = mass
    B = np.random.default_rng(seed).normal(size=(3, 3))
    I_o = B @ B.T
    A = np.zeros((6, 6))
    payload_inertia_about_add(system, I_o, d[0], d[1], d[2], A)
    expected = np.empty((6, 6))
    rigid_inertia_matrix_into(mass, mass * d, I_o + mass * (d @ d * np.eye(3) - np.outer(d, d)),
                              expected)
    np.testing.assert_allclose(A, expected, rtol=1e-13, atol=1e-12)


def test_rpy_keeps_its_digits_up_to_the_gimbal_lock():
    """``atan2`` for the pitch and roll kept down to the lock itself (``arcsin`` lost digits as
    1/cos(pitch), and roll was forced to 0 within 1.4e-6 rad of the lock)."""
    rng = np.random.default_rng(4)
    for distance in (1e-4, 1e-6, 1.4e-6, 1e-8, 1e-10, 0.0):
        for sign in (1.0, -1.0):
            r, y = rng.uniform(-3.0, 3.0, 2)
            R = sp.rpy_to_rotation(np.array([r, sign * (np.pi / 2 - distance), y]))
            back = sp.rpy_to_rotation(sp.rotation_to_rpy(R))
            assert np.linalg.norm(sp.so3_log(back.T @ R)) <= 1e-15, distance


def test_rpy_of_a_rounded_matrix_near_the_gimbal_lock():
    """A matrix that carries rounding (a product of rotations) within 1e-13 rad of the lock:
    roll and yaw each lose digits there, but together give the matrix back (before: roll
    from R₂₁, R₂₂ alone, off by up to 2e-2; found by a helper)."""
    rng = np.random.default_rng(6)
    for distance in (1e-13, 3e-14, 1.5e-14, 1e-12, 1e-9):
        for _ in range(50):
            r, y = rng.uniform(-3.0, 3.0, 2)
            sign = rng.choice([-1.0, 1.0])
            R0 = sp.rpy_to_rotation(np.array([r, sign * (np.pi / 2 - distance), y]))
            A = sp.so3_exp(rng.normal(size=3))
            R = A @ (A.T @ R0)                      # R0 with rounding
            back = sp.rpy_to_rotation(sp.rotation_to_rpy(R))
            assert np.abs(back - R).max() <= 4e-15, distance


def test_se3_exp_translation_near_small_angles():
    """``(1 − cos θ)/θ²`` as ``½ (sin(θ/2)/(θ/2))²``: no cancellation above the series range."""
    import pinocchio as pin
    rng = np.random.default_rng(5)
    for theta in (1e-9, 9.9e-7, 1.01e-6, 2e-6, 1e-5, 1e-3, 9.9e-3, 1.01e-2, 0.5):
        w = rng.normal(size=3)
        w *= theta / np.linalg.norm(w)
        v = rng.normal(size=3)
        T = sp.se3_exp(np.concatenate([w, v]))
        ref = pin.exp6(pin.Motion(v, w)).homogeneous
        assert np.abs(T[:3, 3] - ref[:3, 3]).max() <= 1e-14 * np.linalg.norm(v), theta


def test_the_python_faces_check_every_arguments_shape():
    """The kernels do not check shapes, and a short array was read past its end (found by a
    helper: homogeneous(R, [1, 2]) put 1.6e-322 in the pose)."""
    bad = [(sp.homogeneous, (np.eye(3), [1.0, 2.0]), r"homogeneous: p must have shape \(3,\)"),
           (sp.so3_log, (np.eye(2),), r"so3_log: R must have shape \(3, 3\), got \(2, 2\)"),
           (sp.quat_to_rotation, ([0.0, 0.0, 1.0],), r"quat must have shape \(4,\)"),
           (sp.motion_transform, (np.eye(3), [0, 0, 0], [1, 2, 3]), r"m must have shape \(6,\)"),
           (sp.spatial_inertia, ([2.0], [0, 0, 0], np.eye(3)), r"mass must have shape \(\)")]
    for function, args, message in bad:
        with pytest.raises(ValueError, match=message):
            function(*args)
    with pytest.raises(TypeError, match="missing a required argument: 'p'"):
        sp.homogeneous(np.eye(3))
    np.testing.assert_array_equal(sp.homogeneous(R=np.eye(3), p=[0, 0, 1]),   # by name, as
                                  sp.homogeneous(np.eye(3), [0, 0, 1]))     # help() shows
    with pytest.raises(ValueError, match=r"spatial_inertia: com must have shape \(3,\)"):
        sp.spatial_inertia(2.0, com=[0, 1], inertia_com=np.eye(3))
    for name in sp.__all__:                 # every face knows its kernel's arity
        face = getattr(sp, name)
        assert len(sp._SHAPES[name]) == face.kernel.py_func.__code__.co_argcount, name
