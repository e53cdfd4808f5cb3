"""Bad model input is rejected before any computation, naming the file and the field."""

import copy
import json

import numpy as np
import pytest
import yaml

import coopdyn as cd

GOOD = {
    "name": "two arms",
    "base": {"mass": 100.0, "inertia": {"ixx": 10, "iyy": 11, "izz": 12}},
    "arms": [
        {"name": "left", "links": [
            {"joint": "revolute", "dh": {"d": 0.1}, "mass": 2.0,
             "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.05}},
            {"joint": "prismatic", "dh": {"alpha": 1.0, "a": 0.3}, "mass": 1.0,
             "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.05]]}]},
        {"name": "right", "links": [
            {"joint": "revolute", "dh": {"d": 0.1}, "mass": 2.0,
             "inertia": {"ixx": 0.1, "iyy": 0.1, "izz": 0.05}}]},
    ],
    "payload": {"mass": 5.0, "inertia": {"ixx": 1, "iyy": 1, "izz": 1},
                "grasps": [{"arm": "left"}, {"arm": "right", "xyz": [0, -0.4, 0]}]},
}


def variant(path, value):
    d = copy.deepcopy(GOOD)
    *head, last = path
    target = d
    for key in head:
        target = target[key]
    if value is KeyError:
        del target[last]
    else:
        target[last] = value
    return d


def test_good_model_loads(tmp_path):
    f = tmp_path / "good.yaml"
    f.write_text(yaml.safe_dump(GOOD))
    s = cd.load_system(f)
    assert s.n_arms == 2 and s.n_joints == 3 and s.arm_names == ("left", "right")
    assert s.joint_slice("left") == slice(0, 2) and s.joint_slice("right") == slice(2, 3)
    j = tmp_path / "good.json"
    j.write_text(json.dumps(GOOD))
    assert cd.load_system(j).n_joints == 3
    assert cd.System.from_dict(s.to_dict()).to_dict() == s.to_dict()


CASES = [
    ("link mass zero", ("arms", 0, "links", 1, "mass"), 0.0, "arms[0].links[1].mass", "positive"),
    ("link mass negative", ("arms", 1, "links", 0, "mass"), -2.0, "arms[1].links[0].mass", "positive"),
    ("base mass", ("base", "mass"), 0.0, "base.mass", "positive"),
    ("payload mass", ("payload", "mass"), -5.0, "payload.mass", "positive"),
    ("inertia not PD", ("arms", 0, "links", 0, "inertia"), {"ixx": 1, "iyy": 1, "izz": -1},
     "arms[0].links[0].inertia", "positive definite"),
    ("inertia triangle", ("arms", 0, "links", 0, "inertia"), {"ixx": 0.1, "iyy": 0.1, "izz": 0.5},
     "arms[0].links[0].inertia", "triangle inequality"),
    ("inertia asymmetric", ("arms", 0, "links", 1, "inertia"), [[1, 0.2, 0], [0, 1, 0], [0, 0, 1]],
     "arms[0].links[1].inertia", "not symmetric"),
    ("NaN", ("arms", 0, "links", 0, "dh", "a"), float("nan"), "arms[0].links[0].dh.a", "finite"),
    ("infinite", ("base", "com"), [0, float("inf"), 0], "base.com[1]", "finite"),
    ("unknown key", ("arms", 0, "links", 0, "colour"), "red", "arms[0].links[0].colour", "unknown key"),
    ("unknown top key", ("payload", "shape"), "box", "payload.shape", "unknown key"),
    ("unknown joint", ("arms", 0, "links", 0, "joint"), "helical", "arms[0].links[0].joint", "revolute"),
    ("missing field", ("arms", 0, "links", 0, "mass"), KeyError, "arms[0].links[0].mass", "missing"),
    ("duplicate arm", ("arms", 1, "name"), "left", "arms[1].name", "duplicate"),
    ("grasp names no arm", ("payload", "grasps", 1, "arm"), "middle", "payload.grasps[1].arm", "names no arm"),
    ("two grasps one arm", ("payload", "grasps", 1, "arm"), "left", "payload.grasps[1].arm", "already has a grasp"),
    ("arm without grasp", ("payload", "grasps"), [{"arm": "left"}], "payload.grasps", "no grasp"),
    ("floating base needs inertia", ("base", "inertia"), KeyError, "base.inertia", "needs an inertia"),
    ("velocity limit", ("arms", 0, "links", 0, "limits"), {"velocity": -1.0}, "arms[0].links[0].limits.velocity", "positive"),
    ("limits order", ("arms", 0, "links", 0, "limits"), {"lower": 1.0, "upper": -1.0}, "arms[0].links[0].limits", "below"),
    ("home length", ("home",), {"left": [0.0]}, "home.left", "2 joints"),
    ("home unknown arm", ("home",), {"middle": [0.0]}, "home.middle", "names no arm"),
    ("no links", ("arms", 1, "links"), [], "arms[1].links", "at least one link"),
    ("inertia matrix ragged", ("arms", 0, "links", 1, "inertia"), [[1, 0], [0, 1, 0], [0, 0, 1]],
     "arms[0].links[1].inertia", "3×3 matrix of numbers"),
    ("inertia matrix mapping entry", ("arms", 0, "links", 1, "inertia"),
     [[{"a": 1}, 0, 0], [0, 1, 0], [0, 0, 1]], "arms[0].links[1].inertia", "must be numbers"),
    ("inertia matrix string entry", ("payload", "inertia"), [[1, 0, 0], [0, 1, 0], [0, 0, "x"]],
     "payload.inertia", "must be numbers, got 'x'"),
    ("inertia matrix booleans", ("base", "inertia"), [[True, 0, 0], [0, True, 0], [0, 0, True]],
     "base.inertia", "must be numbers, got True"),
    ("urdf path of an unknown user", ("arms", 1), {"name": "u", "urdf": "~no_such_user_xyz/a.urdf",
                                                   "root_link": "a", "tip_link": "b"},
     "arms[1].urdf", "cannot resolve the path"),
    ("urdf path with NUL", ("arms", 1), {"name": "u", "urdf": "a\0b.urdf", "root_link": "a",
                                         "tip_link": "b"}, "arms[1].urdf", "NUL character"),
]


@pytest.mark.parametrize("label,path,value,field,words", CASES, ids=[c[0] for c in CASES])
def test_rejected_with_file_and_field(tmp_path, label, path, value, field, words):
    f = tmp_path / "model.yaml"
    f.write_text(yaml.safe_dump(variant(path, value)))
    with pytest.raises(cd.ModelError) as info:
        cd.load_system(f)
    err = info.value
    assert err.source == str(f)
    assert err.field == field, str(err)
    assert words in err.problem, str(err)
    line = str(err)
    assert line.startswith(f"{f}: {field}: ") and "\n" not in line


def test_dict_errors_have_field_paths():
    with pytest.raises(cd.ModelError) as info:
        cd.System.from_dict(variant(("arms", 0, "links", 0, "mass"), -1.0))
    assert info.value.field == "arms[0].links[0].mass" and info.value.source is None


def test_several_problems_are_counted(tmp_path):
    d = variant(("base", "mass"), -1.0)
    d["arms"][0]["links"][0]["mass"] = -1.0
    with pytest.raises(cd.ModelError) as info:
        cd.System.from_dict(d)
    assert len(info.value.more) >= 1 and "more problem" in str(info.value)


def test_file_problems(tmp_path):
    with pytest.raises(cd.ModelError, match="cannot read"):
        cd.load_system(tmp_path / "missing.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: {mass: [1, 2\n")
    with pytest.raises(cd.ModelError, match="not valid YAML") as info:
        cd.load_system(bad)
    assert info.value.source == str(bad)
    listy = tmp_path / "list.yaml"
    listy.write_text("- 1\n- 2\n")
    with pytest.raises(cd.ModelError, match="mapping"):
        cd.load_system(listy)


def test_yaml_nan_is_rejected(tmp_path):
    f = tmp_path / "nan.yaml"
    f.write_text(yaml.safe_dump(GOOD).replace("mass: 100.0", "mass: .nan"))
    with pytest.raises(cd.ModelError) as info:
        cd.load_system(f)
    assert info.value.field == "base.mass"


def test_a_dict_stays_strict_whatever_it_holds():
    """Before: one value JSON has no form for (a Decimal) made the whole dict lax, so "no" read
    as false and "2.0" as a number."""
    from decimal import Decimal
    doc = copy.deepcopy(GOOD)
    doc["base"]["mass"] = Decimal("100")                     # a real number: taken as one
    assert cd.System.from_dict(doc).description.base.mass == 100.0
    doc["arms"][0]["links"][0]["mass"] = "2.0"
    with pytest.raises(cd.ModelError) as info:
        cd.System.from_dict(doc)
    assert info.value.field == "arms[0].links[0].mass" and "string" in info.value.problem
    doc = copy.deepcopy(GOOD)
    doc["payload"]["mass"] = b"5"
    with pytest.raises(cd.ModelError, match=r"payload.mass: must be a number, text, list or "
                                            r"mapping \(got a bytes\)"):
        cd.System.from_dict(doc)


def test_yaml_aliases_that_expand_past_a_million_values_are_refused(tmp_path):
    """A few hundred bytes (each alias list holds ten of the one before) ran for minutes and
    then ran out of memory inside the validator."""
    lines = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * 10)}]" for k in range(1, 7)]
    f = tmp_path / "laughs.yaml"
    f.write_text(yaml.safe_dump(GOOD) + "\n".join(lines) + "\n")
    assert f.stat().st_size < 3000
    with pytest.raises(cd.ModelError, match="holds more than 1000000 values once its aliases "
                                            "are expanded"):
        cd.load_system(f)


@pytest.mark.parametrize("names, field, words", [
    (("j", "j"), "arms[0].links[1].name", "duplicate joint name 'j': links[0] has it too"),
    (("joint2", None), "arms[0].links[1].name",
     "duplicate joint name 'joint2' (its default name): links[0] has it too")])
def test_joint_names_are_unique_within_an_arm(names, field, words):
    """Before: accepted, with repeated CSV columns and joint names."""
    doc = copy.deepcopy(GOOD)
    for link, name in zip(doc["arms"][0]["links"], names):
        if name is not None:
            link["name"] = name
    with pytest.raises(cd.ModelError) as info:
        cd.System.from_dict(doc)
    assert info.value.field == field and words in info.value.problem


def test_an_arm_name_holds_no_slash():
    doc = copy.deepcopy(GOOD)
    doc["arms"][0]["name"] = "a/b"
    doc["payload"]["grasps"][0]["arm"] = "a/b"
    with pytest.raises(cd.ModelError, match="arms\\[0\\].name: 'a/b' must not contain '/'"):
        cd.System.from_dict(doc)


def test_values_too_large_to_compute_with_and_a_fixed_base_mass_are_checked():
    """Before: an inertia of 1e308 loaded (with an overflow warning) and forward dynamics then
    failed; a fixed base took a negative mass (ignored, while a bad inertia was refused)."""
    doc = copy.deepcopy(GOOD)
    doc["arms"][0]["links"][0]["inertia"] = {"ixx": 1e308, "iyy": 1e308, "izz": 1e308}
    with pytest.raises(cd.ModelError, match="arms\\[0\\].links\\[0\\].inertia: 1e\\+308 is too "
                                            "large to compute with"):
        cd.System.from_dict(doc)
    doc = copy.deepcopy(GOOD)
    doc["base"] = {"fixed": True, "mass": -100.0}
    with pytest.raises(cd.ModelError, match="base.mass: must be positive"):
        cd.System.from_dict(doc)


def test_direct_construction_is_checked():
    from coopdyn.model import Inertia, Link, DH
    with pytest.raises(cd.ModelError, match="positive definite"):
        Inertia(ixx=1.0, iyy=1.0, izz=-1.0)
    with pytest.raises(cd.ModelError, match="positive"):
        Link(joint="revolute", dh=DH(), mass=0.0, inertia=Inertia(1, 1, 1))


def test_direct_construction_checks_shapes_types_and_names():
    """Descriptions built in Python meet the checks the file schema makes (DESIGN.md)."""
    from coopdyn.model import DH, Arm, Base, Description, Inertia, Link, Payload, Pose
    inertia = Inertia(ixx=0.1, iyy=0.1, izz=0.05)

    def link(**changes):
        return Link(**{"joint": "revolute", "dh": DH(d=0.1), "mass": 1.0, "inertia": inertia,
                       **changes})

    arm = Arm(name="a", links=(link(),))
    rejected = [
        (lambda: link(joint="Revolute"), "joint", "'revolute' or 'prismatic'"),
        (lambda: link(joint="hinge"), "joint", "'revolute' or 'prismatic'"),
        (lambda: link(com=(0.0, 0.0)), "com", "3 entries, got 2"),
        (lambda: link(inertia={"ixx": 1.0}), "inertia", "an Inertia"),
        (lambda: link(dh=(0.0, 0.1, 0.0, 0.0)), "dh", "a DH"),
        (lambda: link(mass=True), "mass", "a number, got True"),
        (lambda: Pose(xyz=(0.0, 0.0)), "xyz", "3 entries"),
        (lambda: Pose(rpy=np.array(1.0)), "rpy", "a list of 3 numbers"),
        (lambda: DH(d="0.1"), "", "must be numbers"),
        (lambda: Arm(name="a", links=(link(),), mount=(0, 0, 0)), "mount", "a Pose"),
        (lambda: Arm(name="a", links=({"joint": "revolute"},)), "links[0]", "a Link"),
        (lambda: Base(mass=1.0, inertia=np.eye(3)), "inertia", "an Inertia"),
        (lambda: Payload(mass=1.0, inertia=inertia, grasps=("a",)), "grasps[0]", "a Grasp"),
        (lambda: Description(base=Base(fixed=True), arms=(arm,), gravity=(0.0, 0.0)), "gravity",
         "3 entries"),
        (lambda: Description(base={"fixed": True}, arms=(arm,)), "base", "a Base"),
        (lambda: Description(base=Base(fixed=True), arms=(arm,), home={"a": ["x"]}), "home.a",
         "must be numbers"),
    ]
    for build, field, words in rejected:
        with pytest.raises(cd.ModelError) as info:
            build()
        assert info.value.field == field and words in info.value.problem, str(info.value)
    assert Pose(xyz=np.zeros(3)).matrix.shape == (4, 4)     # arrays are sequences too
    assert Inertia.from_matrix(np.eye(3)) == Inertia(ixx=1.0, iyy=1.0, izz=1.0)


def test_compiled_model_is_immutable():
    s = cd.System.from_dict(GOOD)
    with pytest.raises(ValueError):
        s.model.bodies["mass"][0] = 3.0
    with pytest.raises(AttributeError):
        s.model = None


def test_state_checks():
    s = cd.System.from_dict(GOOD)
    with pytest.raises(ValueError, match="unit norm"):
        cd.State(base_position=np.zeros(3), base_quaternion=[0, 0, 0, 2], base_twist=np.zeros(6),
                 q=np.zeros(3), qd=np.zeros(3))
    with pytest.raises(ValueError, match="NaN"):
        cd.State.at_rest(s, q=[0.0, np.nan, 0.0])
    rest = cd.State.at_rest(s)
    for field, size in (("base_position", 3), ("base_twist", 6), ("qd", 3)):
        bad = np.zeros(size)
        bad[-1] = np.inf
        with pytest.raises(ValueError, match=f"State.{field} contains NaN or infinite"):
            rest.replace(**{field: bad})
        with pytest.raises(ValueError, match=f"State.{field} must have shape"):
            rest.replace(**{field: np.zeros(size + 1)})
    with pytest.raises(ValueError, match="3 joints"):
        cd.forward_kinematics(s, cd.State(base_position=np.zeros(3), base_quaternion=[0, 0, 0, 1],
                                          base_twist=np.zeros(6), q=np.zeros(4), qd=np.zeros(4)))


def test_model_objects_among_plain_data_leave_its_checks_strict():
    """Before: one description object (a DH) in a dict made every other value lax, so a
    mass of true became 1 kg and "500" 500 kg (found by a helper)."""
    from coopdyn.model.description import DH, Inertia, Pose
    link = {"joint": "revolute", "dh": DH(a=0.3), "mass": True, "inertia": Inertia(1.0, 1.0, 1.0)}
    doc = {"base": {"mass": "500", "inertia": {"ixx": 1, "iyy": 1, "izz": 1}},
           "arms": [{"name": "a", "mount": Pose(xyz=(1.0, 0.0, 0.0)), "links": [link]}]}
    with pytest.raises(cd.ModelError, match=r"^base.mass: must be a number \(got the string '500'\)"
                                         r" \(and 1 more problem: arms\[0\].links\[0\].mass"):
        cd.System.from_dict(doc)
    doc["base"]["mass"], link["mass"] = 500, 2.0
    system = cd.System.from_dict(doc)
    assert repr(system) == "System('system': base 500 kg, 1 arm, 1 joint)"
    assert system.description.arms[0].links[0].dh == DH(a=0.3)
