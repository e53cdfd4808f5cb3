"""Kinematics, Jacobians, momentum and the generalized Jacobian against Pinocchio (Eq. 1–7);
the grasp map, closure and its Jacobian, prescribed motion ξ, and velocity projection."""

import numpy as np
import pytest

import coopdyn as cd
from tests.pinocchio_checks import (
    check_closure_error, check_constraint_jacobian, check_generalized_jacobian,
    check_grasp_map, check_kinetic_projection, check_momentum, check_momentum_matrix,
    check_poses, check_prescribed_motion, check_velocities, pin_forward, pin_momentum,
)
from tests.systems import CONFIGS, assert_rel, make_case, random_description

CASES = [(seed, cfg) for seed in range(3) for cfg in CONFIGS]
IDS = [f"seed{s}-{'x'.join(map(str, c[0]))}-{c[1]}-p{c[2]}" for s, c in CASES]


@pytest.fixture(params=CASES, ids=IDS)
def case(request):
    seed, (joints, base, prismatic) = request.param
    rng = np.random.default_rng(1000 + seed)
    return make_case(rng, random_description(rng, joints, base=base, prismatic=prismatic))


def test_poses(case):
    check_poses(case)


def test_velocities_and_jacobians(case):
    check_velocities(case)


def test_payload_twist(case):
    if case.payload_pose is None:
        pytest.skip("no payload")
    ref = pin_forward(case)
    v = ref.data.v[ref.payload_joint]
    R = case.payload_pose[:3, :3]
    expected = np.concatenate([R @ v.angular, R @ v.linear])
    assert_rel(cd.payload_twist(case.system, case.state), expected, what="payload twist")


def test_momentum_and_energy(case):
    check_momentum(case)


def test_generalized_jacobian_at_zero_momentum(case):
    """Rates sampled in the joint null space of closure and of Pinocchio's centroidal map."""
    rng = np.random.default_rng(7)
    desc = case.system.description
    zero = make_case(rng, desc, zero_momentum=True)
    if not desc.base.fixed:
        assert_rel(pin_momentum(zero), np.zeros(6), scale=1.0, rtol=1e-10)
        assert_rel(cd.base_twist_from_momentum(zero.system, zero.state), zero.state.base_twist,
                   what="base twist from zero momentum")
    check_generalized_jacobian(zero)


def test_base_twist_from_nonzero_momentum(case):
    if case.system.fixed_base:
        with pytest.raises(ValueError):
            cd.base_twist_from_momentum(case.system, case.state)
        return
    P0 = pin_momentum(case)
    Vb = cd.base_twist_from_momentum(case.system, case.state, P0)
    assert_rel(Vb, case.state.base_twist, what="base twist from P₀")


@pytest.mark.parametrize("distance", [1e3, 1e4, 1e5])
@pytest.mark.parametrize("config", [0, 1, 3], ids=["1arm", "2arms", "3arms"])
def test_far_from_the_world_origin(config, distance):
    """Momentum is taken about the world origin, but a base kilometres from it must not
    degrade ``J*`` or the base twist a momentum implies: they are solved about the base."""
    joints, base, prismatic = CONFIGS[config]
    rng = np.random.default_rng(30 + config)
    desc = random_description(rng, joints, base=base, prismatic=prismatic)
    origin = distance * np.array([0.6, -0.48, 0.64])
    zero = make_case(rng, desc, zero_momentum=True, origin=origin)
    check_generalized_jacobian(zero)
    assert_rel(cd.base_twist_from_momentum(zero.system, zero.state), zero.state.base_twist,
               scale=1.0, what="base twist from zero momentum")
    case = make_case(rng, desc, origin=origin)
    Vb = cd.base_twist_from_momentum(case.system, case.state, pin_momentum(case))
    assert_rel(Vb, case.state.base_twist, what="base twist from P₀")


def test_momentum_matrix_and_generalized_jacobian_matrix(case):
    check_momentum_matrix(case)


def test_grasp_map(case):
    check_grasp_map(case, np.random.default_rng(8))


def test_constraint_jacobian(case):
    check_constraint_jacobian(case)


def test_closure_error_of_an_open_state(case):
    check_closure_error(case, np.random.default_rng(9))


def test_prescribed_motion(case):
    check_prescribed_motion(case, np.random.default_rng(10))


def test_kinetic_velocity_projection_is_the_kinetic_optimum(case):
    check_kinetic_projection(case, np.random.default_rng(11))
