"""URDF arms: the front end against Pinocchio's own URDF parser, rejections, the Panda example."""

import json
from pathlib import Path

import numpy as np
import pytest
import yaml

import coopdyn as cd
from coopdyn.model.description import UrdfArm
from coopdyn.model.chain import rotation_onto_z
from coopdyn.model.urdf import urdf_chain
from tests.pinocchio_checks import (
    check_closure_error, check_constraint_jacobian, check_generalized_jacobian,
    check_grasp_map, check_kinetic_projection, check_momentum, check_momentum_matrix,
    check_poses, check_prescribed_motion, check_velocities,
)
from tests.systems import assert_rel, case_at, perturb_and_close
from tests.urdf_cases import (
    CASE_NAMES, PANDA_URDF, UR5_URDF, build_case, case_description, make_urdf_case,
    panda_arm,
)

CASES = [(name, seed) for name in CASE_NAMES
         for seed in (range(3) if name.startswith(("random", "mixed3", "near-z")) else range(1))]


@pytest.fixture(params=CASES, ids=[f"{n}-seed{s}" for n, s in CASES])
def case(request, tmp_path_factory):
    name, seed = request.param
    return build_case(name, seed, directory=tmp_path_factory.mktemp("urdf"))


# -- checks against Pinocchio, reusable for any case --------------------------------------

def check_bodies(case):
    """Compiled placements and lumped inertias equal those Pinocchio's parser produced.

    The compiled bodies are z-aligned (``T_link = T_body R_kᵀ``, ``R_k = link_R``): quantities
    are taken back to the URDF link frames before comparing, and each body's z axis must be
    the URDF joint axis.
    """
    ref, bodies = case.ref, case.system.model.bodies
    previous = np.eye(3)
    for k, jid in enumerate(i for ids in ref.arm_joint_ids for i in ids):
        R = bodies[k]["link_R"]
        I = ref.model.inertias[jid]
        c = np.asarray(I.lever)
        Ibar = np.asarray(I.inertia) + I.mass * (c @ c * np.eye(3) - np.outer(c, c))
        assert_rel(bodies[k]["mass"], I.mass, what=f"mass {k}")
        assert_rel(R @ bodies[k]["h"], I.mass * c, scale=I.mass, what=f"first moment {k}")
        assert_rel(R @ bodies[k]["Ibar"] @ R.T, Ibar, what=f"inertia {k}")
        assert_rel(R @ R.T, np.eye(3), scale=1.0, what=f"link_R {k} is a rotation")
        if bodies[k]["parent"] >= 0:
            previous = bodies[bodies[k]["parent"]]["link_R"]
            M = ref.model.jointPlacements[jid]
            assert_rel(previous @ bodies[k]["placement_R"] @ R.T, M.rotation, scale=1.0,
                       what=f"placement R {k}")
            assert_rel(previous @ bodies[k]["placement_p"], M.translation, scale=1.0,
                       what=f"placement p {k}")


def test_bodies(case):
    check_bodies(case)


def test_poses(case):
    check_poses(case)


def test_velocities_and_jacobians(case):
    check_velocities(case)


def test_momentum_and_energy(case):
    check_momentum(case)


def test_momentum_matrix_and_generalized_jacobian_matrix(case):
    check_momentum_matrix(case)


def test_prescribed_motion(case):
    check_prescribed_motion(case, np.random.default_rng(10))


def test_grasp_closure_and_projection(case):
    """Grasp map, constraint Jacobian, the closure error of an open state, kinetic projection."""
    if not case.system.has_payload:
        pytest.skip("no payload")
    check_grasp_map(case, np.random.default_rng(8))
    check_constraint_jacobian(case)
    check_closure_error(case, np.random.default_rng(9))
    check_kinetic_projection(case, np.random.default_rng(11))


@pytest.mark.parametrize("name", ["panda", "mixed", "random"])
def test_generalized_jacobian_at_zero_momentum(name, tmp_path):
    zero = build_case(name, 1, directory=tmp_path, zero_momentum=True)
    check_generalized_jacobian(zero)


# -- the chain itself ---------------------------------------------------------------------

def test_panda_chain_locks_the_fingers_and_merges_the_hand():
    """The finger joints are off the chain: locked at zero, their links carried by the hand
    (before: they were dropped, mass and all; the Pinocchio twin reduces the model the same
    way, independently)."""
    chain = urdf_chain(panda_arm("p", tip_link="panda_hand"))
    assert [j.name for j in chain.joints] == [f"p/panda_joint{i}" for i in range(1, 8)]
    last = chain.joints[-1]
    assert last.mass == pytest.approx(0.735522 + 0.73 + 2 * 0.015)  # link7, hand, fingers
    expected_tool = np.eye(4)
    c, s = np.cos(-np.pi / 4), np.sin(-np.pi / 4)
    expected_tool[:2, :2] = [[c, -s], [s, c]]
    expected_tool[2, 3] = 0.107
    assert_rel(chain.tool, expected_tool, scale=1.0, rtol=1e-15, what="tool")
    assert chain.joints[3].limits == (-3.0718, -0.0698, 2.175, 87.0)


def test_a_moving_branch_off_the_chain_is_locked_at_zero(tmp_path):
    """Its links join the body it hangs from, at the branch joint's zero (before: dropped)."""
    body = (_links("a", "b", "c", "tip", massless=("tip",)) + _joint("j1", "revolute", "a", "b")
            + _joint("jt", "fixed", "b", "tip")
            + _joint("branch", "prismatic", "b", "c").replace(
                "<axis", '<origin xyz="0.2 0 0"/><axis'))
    chain = urdf_chain(cd.model.UrdfArm(name="u", urdf=_write(tmp_path, body), root_link="a",
                                        tip_link="tip"))
    (only,) = chain.joints
    assert only.mass == pytest.approx(2.0) and np.allclose(only.com, [0.1, 0.0, 0.0])
    offset = _write(tmp_path, _links("a") + '<link name="b"><inertial><origin xyz="0.1 0 0.1"/>'
                    '<mass value="1"/></inertial></link>' + _joint("j1", "revolute", "a", "b"),
                    "offset.urdf")            # a point mass off the axis has inertia about it
    assert urdf_chain(cd.model.UrdfArm(name="u", urdf=offset, root_link="a", tip_link="b"))


def test_tool_composes_after_tip_link():
    arm = panda_arm("p", tip_link="panda_hand", tool=cd.model.Pose(xyz=(0, 0, 0.1034)))
    tcp = urdf_chain(panda_arm("p", tip_link="panda_hand_tcp"))
    assert_rel(urdf_chain(arm).tool, tcp.tool, scale=1.0, rtol=1e-15, what="tool")


def _write(tmp_path, body: str, name: str = "robot.urdf") -> str:
    path = tmp_path / name
    path.write_text(f'<?xml version="1.0"?>\n<robot name="t">\n{body}\n</robot>\n')
    return str(path)


INERTIA = '<inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/>'
INERTIAL = f'<inertial><mass value="1.0"/>{INERTIA}</inertial>'
LIMIT = '<limit lower="-1" upper="1" effort="10" velocity="1"/>'


def _links(*names, massless=()):
    return "\n".join(f'<link name="{n}">{"" if n in massless else INERTIAL}</link>' for n in names)


def _joint(name, kind, parent, child, extra=""):
    return (f'<joint name="{name}" type="{kind}"><parent link="{parent}"/><child link="{child}"/>'
            f'<axis xyz="0 0 1"/>{LIMIT}{extra}</joint>')


def test_continuous_joints_and_defaults(tmp_path):
    body = (_links("a", "b", "c") +
            '<joint name="j1" type="continuous"><parent link="a"/><child link="b"/>'
            '<limit effort="0" velocity="0"/></joint>' +
            '<joint name="j2" type="revolute"><parent link="b"/><child link="c"/>'
            '<limit effort="5" velocity="3"/><axis xyz="0 0 2"/></joint>')
    chain = urdf_chain(UrdfArm(name="x", urdf=_write(tmp_path, body), root_link="a", tip_link="c"))
    j1, j2 = chain.joints
    assert j1.joint_type == cd.model.REVOLUTE and j1.limits == (-np.inf, np.inf, np.inf, np.inf)
    np.testing.assert_array_equal(j1.axis, [1.0, 0.0, 0.0])  # URDF's default axis
    np.testing.assert_array_equal(j1.placement, np.eye(4))   # no <origin>
    assert j2.limits == (-np.inf, np.inf, 3.0, 5.0)           # lower = upper = 0: no position limit
    np.testing.assert_array_equal(j2.axis, [0.0, 0.0, 1.0])


def test_axes_near_z_keep_their_digits():
    """The joint-frame rotation ``R e_z = axis`` stays a rotation to rounding for axes that
    nearly equal ±z (``1 + cos`` loses every digit near −z)."""
    rng = np.random.default_rng(3)
    for scale in (0.0, 1e-12, 1e-9, 3e-8, 1e-7, 1e-5, 1e-3, 1.0):
        for sign in (1.0, -1.0):
            tilt = rng.normal(size=2) * scale
            axis = np.array([tilt[0], tilt[1], sign])
            R = rotation_onto_z(axis)
            np.testing.assert_allclose(R.T @ R, np.eye(3), rtol=0, atol=4e-16 * 3)
            np.testing.assert_allclose(R[:, 2], axis / np.linalg.norm(axis), rtol=0, atol=4e-16 * 3)


def test_meshes_are_never_loaded(tmp_path):
    mesh = ('<visual><geometry><mesh filename="package://nowhere/meshes/a.dae"/></geometry>'
            '</visual>'
            '<collision><geometry><mesh filename="missing/b.stl"/></geometry></collision>')
    body = (f'<link name="a">{mesh}</link><link name="b">{mesh}{INERTIAL}</link>'
            + _joint("j", "revolute", "a", "b"))
    chain = urdf_chain(UrdfArm(name="x", urdf=_write(tmp_path, body), root_link="a", tip_link="b"))
    assert len(chain.joints) == 1


def test_a_slip_in_the_geometry_does_not_stop_the_dynamics(tmp_path):
    """Visual and collision elements are never used: a <capsule> (unknown to the parser), a
    three-number rgba or a box with two sizes there used to stop the model loading."""
    slips = ('<visual><geometry><capsule radius="0.1" length="0.3"/></geometry>'
             '<material name="m"><color rgba="1 0 0"/></material></visual>'
             '<collision><geometry><box size="1 2"/></geometry></collision>')
    body = (f'<material name="top"/><link name="a">{slips}</link>'
            f'<link name="b">{slips}{INERTIAL}</link>' + _joint("j", "revolute", "a", "b"))
    chain = urdf_chain(UrdfArm(name="x", urdf=_write(tmp_path, body), root_link="a", tip_link="b"))
    assert len(chain.joints) == 1 and chain.joints[0].mass == 1.0


def test_parser_warnings_are_silent(capfd):
    urdf_chain(panda_arm("p"))  # panda.urdf has attributes urdf_parser_py does not know
    out, err = capfd.readouterr()
    assert out == "" and err == ""


def test_mimic_joints_off_the_chain_are_ignored():
    text = Path(PANDA_URDF).read_text()
    assert "<mimic" in text  # panda_finger_joint2 mimics panda_finger_joint1
    assert len(urdf_chain(panda_arm("p")).joints) == 7


# -- rejections ---------------------------------------------------------------------------

REJECTIONS = {
    # name: (body, root, tip, field, words that the message must contain)
    "mimic": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
              + _joint("j2", "revolute", "b", "c", '<mimic joint="j1"/>'),
              "a", "c", "urdf", ["'j2'", "mimic"]),
    "floating": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
                 + _joint("j2", "floating", "b", "c"), "a", "c", "urdf", ["'j2'", "floating"]),
    "planar": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
               + _joint("j2", "planar", "b", "c"), "a", "c", "urdf", ["'j2'", "planar"]),
    "tip above root": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
                       + _joint("j2", "revolute", "b", "c"), "c", "a", "tip_link",
                       ["'a'", "not below", "'c'"]),
    "tip on another branch": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
                              + _joint("j2", "revolute", "a", "c"), "b", "c", "tip_link",
                              ["not below"]),
    "unknown root": (_links("a", "b") + _joint("j1", "revolute", "a", "b"), "base", "b",
                     "root_link", ["'base'", "no link"]),
    "unknown tip": (_links("a", "b") + _joint("j1", "revolute", "a", "b"), "a", "hand",
                    "tip_link", ["'hand'", "no link"]),
    "no movable joint": (_links("a", "b") + _joint("j1", "fixed", "a", "b"), "a", "b",
                         "tip_link", ["no movable joint"]),
    "root is tip": (_links("a", "b") + _joint("j1", "revolute", "a", "b"), "b", "b",
                    "tip_link", ["no movable joint"]),
    "massless moving link": (_links("a", "b", "c", massless=("b",))
                             + _joint("j1", "revolute", "a", "b")
                             + _joint("j2", "revolute", "b", "c"), "a", "c", "urdf",
                             ["'j1'", "'b'", "no mass"]),
    "negative mass": (_links("a", "b") + _joint("j1", "revolute", "a", "b")
                      + f'<link name="c"><inertial><mass value="-1"/>{INERTIA}</inertial></link>'
                      + _joint("f", "fixed", "b", "c"), "a", "b", "urdf", ["'c'", "negative"]),
    "zero axis": (_links("a", "b") + _joint("j1", "revolute", "a", "b").replace(
        'xyz="0 0 1"', 'xyz="0 0 0"'), "a", "b", "urdf", ["'j1'", "axis"]),
    "unparseable": ('<link name="a"', "a", "b", "urdf", ["cannot parse"]),
    "bad number": ('<link name="a"><inertial><mass value="heavy"/></inertial></link>', "a", "b",
                   "urdf", ["cannot parse"]),
    "inertia breaks the triangle inequality": (
        _links("a") + '<link name="b"><inertial><mass value="1"/><inertia ixx="1" iyy="0.1" '
        'izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>'
        + _joint("j1", "revolute", "a", "b"),
        "a", "b", "urdf", ["'b'", "triangle inequality"]),
    "NaN limit": (_links("a", "b") + _joint("j1", "revolute", "a", "b").replace(
        'lower="-1"', 'lower="nan"'), "a", "b", "urdf", ["'j1'", "non-finite <limit>"]),
    "two parents": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "c")
                    + _joint("j2", "revolute", "b", "c"), "a", "c", "urdf", ["'c'", "two parent"]),
    # before: accepted, and forward dynamics gave q̈ = 3.5e16 (a helper's review)
    "point mass on the last axis": (
        _links("a") + '<link name="b"><inertial><origin xyz="0 0 0.1"/><mass value="1"/>'
        '</inertial></link>' + _joint("j1", "revolute", "a", "b"), "a", "b", "urdf",
        ["'j1'", "'b'", "no inertia about"]),
    # before: read as no limit (lower = upper, URDF's default, still is)
    "inverted limits": (_links("a", "b") + _joint("j1", "revolute", "a", "b").replace(
        'lower="-1" upper="1"', 'lower="1.5" upper="-1.5"'), "a", "b", "urdf",
        ["'j1'", "lower 1.5 > upper -1.5"]),
    # before (a helper's review): locked at zero, so H[1,1] was 0.01 instead of 0.82
    "an off-chain joint mimics a chain joint": (
        _links("a", "b", "c", "bar") + _joint("j1", "revolute", "a", "b")
        + _joint("j2", "revolute", "b", "c")
        + _joint("jm", "revolute", "b", "bar", '<mimic joint="j2"/>'), "a", "c", "urdf",
        ["'jm'", "mimics 'j2'", "not supported"]),
    # before: accepted, the root's mass lumped into the last body
    "a cycle through the root": (_links("a", "b", "c") + _joint("j1", "revolute", "a", "b")
                                 + _joint("j2", "revolute", "b", "c")
                                 + _joint("j3", "revolute", "c", "a"), "a", "c", "urdf",
                                 ["no single tree", "0 links have no parent"]),
}


def _system_with_urdf_arm(tmp_path, urdf, root, tip):
    """A model file whose arms[1] is the URDF arm (arms[0] a one-link DH arm)."""
    doc = {
        "base": {"fixed": True},
        "arms": [
            {"name": "dh", "links": [{"joint": "revolute", "dh": {"d": 0.1}, "mass": 1.0,
                                      "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.1}}]},
            {"name": "u", "urdf": urdf, "root_link": root, "tip_link": tip},
        ],
    }
    model = tmp_path / "model.yaml"
    model.write_text(yaml.safe_dump(doc))
    return model


@pytest.mark.parametrize("kind", list(REJECTIONS))
def test_rejections(kind, tmp_path):
    body, root, tip, field, words = REJECTIONS[kind]
    urdf = _write(tmp_path, body)
    model = _system_with_urdf_arm(tmp_path, urdf, root, tip)
    with pytest.raises(cd.ModelError) as info:
        cd.load_system(model)
    err = info.value
    assert err.field == f"arms[1].{field}"
    assert err.source == str(model)
    assert urdf in err.problem, "the message names the URDF file"
    for word in words:
        assert word in err.problem
    assert str(err).startswith(f"{model}: arms[1].{field}: ")


def test_missing_file(tmp_path):
    missing = str(tmp_path / "nowhere.urdf")
    model = _system_with_urdf_arm(tmp_path, missing, "a", "b")
    with pytest.raises(cd.ModelError, match="cannot read the URDF file .*nowhere.urdf") as info:
        cd.load_system(model)
    assert info.value.field == "arms[1].urdf"


def test_a_file_whose_root_is_no_robot_is_named(tmp_path):
    """Before: an MJCF file gave "Required attribute not set in XML: name"."""
    mjcf = tmp_path / "arm.xml"
    mjcf.write_text('<mujoco model="m"><worldbody/></mujoco>')
    model = _system_with_urdf_arm(tmp_path, str(mjcf), "a", "b")
    with pytest.raises(cd.ModelError, match=r"arms\[1\].urdf: .*arm.xml: the root element is "
                                            r"<mujoco>, not <robot>: this is no URDF file"):
        cd.load_system(model)


def test_massless_links_fixed_to_a_body_are_merged(tmp_path):
    body = (_links("a", "b", "tool", "frame", massless=("tool", "frame"))
            + _joint("j1", "revolute", "a", "b") + _joint("f1", "fixed", "b", "tool")
            + _joint("f2", "fixed", "tool", "frame"))
    chain = urdf_chain(UrdfArm(name="x", urdf=_write(tmp_path, body), root_link="a",
                               tip_link="frame"))
    assert len(chain.joints) == 1 and chain.joints[0].mass == 1.0


# -- model files and mixed systems --------------------------------------------------------

def test_relative_urdf_path_resolves_against_the_model_file(tmp_path, monkeypatch):
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "ur5.urdf").write_text(Path(UR5_URDF).read_text())
    (tmp_path / "models").mkdir()
    model = _system_with_urdf_arm(tmp_path / "models", "../robots/ur5.urdf", "base_link", "tool0")
    monkeypatch.chdir(tmp_path)  # not where the model file is
    system = cd.load_system(model)
    assert system.n_joints == 1 + 6
    assert system.joint_names[1:] == tuple(f"u/{n}" for n in (
        "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint",
        "wrist_2_joint", "wrist_3_joint"))


def test_mixed_system_from_a_model_file_matches_pinocchio(tmp_path):
    rng = np.random.default_rng(11)
    desc = case_description("mixed", rng, tmp_path)
    model = tmp_path / "mixed.json"
    model.write_text(json.dumps(cd.System(desc).to_dict(), default=float))
    system = cd.load_system(model)
    assert [type(a).__name__ for a in system.description.arms] == ["Arm", "UrdfArm"]
    case = make_urdf_case(rng, system.description)
    check_poses(case)
    check_velocities(case)
    check_momentum(case)


@pytest.mark.parametrize("name,seed", [("mixed", 0), ("mixed", 1), ("panda", 0), ("random", 0)])
def test_close_chain_with_urdf_arms(name, seed, tmp_path):
    case = build_case(name, seed, directory=tmp_path)
    perturb_and_close(case, np.random.default_rng(seed), 0.03)


# -- the shipped example ------------------------------------------------------------------

def test_dual_panda_example_closes_at_home():
    system = cd.examples.load("dual_panda_servicer")
    assert system.n_arms == 2 and system.n_joints == 14
    assert all("finger" not in n for n in system.joint_names)
    home = cd.State.at_rest(system)
    bodies = system.model.bodies
    assert np.all((home.q > bodies["lower"]) & (home.q < bodies["upper"]))
    assert np.abs(cd.forward_kinematics(system, home).closure_error).max() <= 1e-6
    closed = cd.close_chain(system, home)
    assert np.abs(cd.forward_kinematics(system, closed).closure_error).max() <= 1e-12
    assert np.abs(closed.q - home.q).max() < 1e-6


def test_dual_panda_example_matches_pinocchio():
    system = cd.examples.load("dual_panda_servicer")
    quaternion = np.array([0.1, 0.2, -0.3, 0.9]) / np.linalg.norm([0.1, 0.2, -0.3, 0.9])
    closed = cd.close_chain(system, cd.State.at_rest(system, base_position=(0.3, -0.2, 0.1),
                                                     base_quaternion=quaternion))
    case = case_at(np.random.default_rng(3), system.description, closed)
    check_bodies(case)
    check_poses(case)
    check_velocities(case)
    check_momentum(case)
