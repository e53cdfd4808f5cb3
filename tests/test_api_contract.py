"""The house rules that code review alone would let slip: DESIGN.md's layers, the public
contract's signatures, result objects that unpack like named tuples, stateless controllers."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import numpy as np
import pytest

import coopdyn as cd
from coopdyn.control import BaseStationKeeping
from tests.systems import assert_rel

SRC = Path(cd.__file__).parent

# DESIGN.md "Architecture": bottom to top; a module imports only its own layer or lower.
# The private ``_*`` utilities import nothing of coopdyn's and sit under every layer.
LAYERS = (
    ("_jit", "_packed", "_atomic", "_packaged"),
    ("spatial",),
    ("model",),
    ("algorithms",),
    ("paper",),
    ("state", "kinematics", "dynamics", "batch", "examples"),  # the api
    ("simulation", "control"),
    ("io", "viz", "cli", "scenarios", "__init__", "__main__"),
)
LEVEL = {name: k for k, names in enumerate(LAYERS) for name in names}


def _part(module: str) -> str:
    """``coopdyn.simulation.engine`` → ``simulation``; the package itself, or a name taken
    from it (``from coopdyn import simulate``), → ``__init__``."""
    parts = module.split(".")
    if len(parts) > 1 and ((SRC / parts[1]).is_dir() or (SRC / f"{parts[1]}.py").is_file()):
        return parts[1]
    return "__init__"


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module] if node.module != "coopdyn" else [
                f"coopdyn.{a.name}" for a in node.names]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        for name in names:
            if name.split(".")[0] == "coopdyn":
                yield node.lineno, name


def test_no_module_imports_a_layer_above_its_own():
    upward = []
    for path in sorted(SRC.rglob("*.py")):
        here = path.relative_to(SRC).parts[0].removesuffix(".py")
        for line, name in _imports(path):
            if LEVEL[_part(name)] > LEVEL[here]:
                upward.append(f"{path.relative_to(SRC)}:{line} imports {name}")
    assert not upward, "\n".join(upward)


def test_every_top_level_part_has_a_layer():
    parts = {p.name.removesuffix(".py") for p in SRC.iterdir()
             if (p.suffix == ".py" or (p / "__init__.py").exists())}
    assert parts <= set(LEVEL), sorted(parts - set(LEVEL))


def test_simulate_has_the_contract_defaults():
    # DESIGN.md: cd.simulate(system, state, duration=10.0, dt=1e-3, controller=None)
    p = inspect.signature(cd.simulate).parameters
    assert (p["duration"].default, p["dt"].default, p["controller"].default) == (10.0, 1e-3, None)


@pytest.fixture(scope="module")
def servicer():
    system = cd.examples.load("dual_arm_servicer")
    return system, cd.close_chain(system, cd.State.at_rest(system))


def test_results_unpack_like_named_tuples(servicer):
    system, state = servicer
    tau = np.linspace(-1.0, 1.0, system.n_joints)
    fd = cd.forward_dynamics(system, state, tau)
    qdd, base_acc, payload_acc, ee_wrenches = fd
    assert len(fd) == 4 and qdd is not fd.qdd              # fresh views of the same buffer
    for got, want in zip((qdd, base_acc, payload_acc, ee_wrenches),
                         (fd.qdd, fd.base_acc, fd.payload_acc, fd.ee_wrenches)):
        np.testing.assert_array_equal(got, want)
    assert "regular=True" in repr(fd)
    inv = cd.inverse_dynamics(system, state, fd.qdd)
    assert [k for k, _ in zip(inv._fields, inv)] == list(inv._fields) and len(inv) == 6
    np.testing.assert_array_equal(list(inv)[0], inv.tau)
    kin = cd.forward_kinematics(system, state)
    base_pose, link_poses, ee_poses, payload_pose, closure_error = kin
    np.testing.assert_array_equal(ee_poses, kin.ee_poses)


def test_results_index_like_named_tuples_and_copy_read_only(servicer):
    """``fd[0]`` is ``qdd``, as for a named tuple (before: the packed buffer underneath, and
    ``fd[3]`` raised); a copy or an unpickled result is read-only too (before: writeable)."""
    import copy
    import pickle
    system, state = servicer
    fd = cd.forward_dynamics(system, state, np.linspace(-1.0, 1.0, system.n_joints))
    np.testing.assert_array_equal(fd[0], fd.qdd)
    np.testing.assert_array_equal(fd[-1], fd.ee_wrenches)
    np.testing.assert_array_equal(fd[1:3][1], fd.payload_acc)
    with pytest.raises(IndexError):
        fd[4]
    kin = cd.forward_kinematics(system, state)
    inv = cd.inverse_dynamics(system, state, fd.qdd)
    for result in (fd, kin, inv):
        for twin in (copy.copy(result), copy.deepcopy(result), pickle.loads(pickle.dumps(result))):
            assert type(twin) is type(result) and repr(twin) == repr(result)
            for field in twin:
                if isinstance(field, np.ndarray):
                    assert not field.flags.writeable


def test_a_batch_is_a_sequence_of_results(servicer):
    """``len``, indexing, slicing and iteration are over the states (before: iteration gave
    the packed buffer and two counts while ``len`` gave N; copies and pickles raised)."""
    import copy
    import pickle
    system, state = servicer
    n, N = system.n_joints, 3
    tau = np.linspace(-1.0, 1.0, N * n).reshape(N, n)
    X = [np.tile(a, (N, 1)) for a in (state.base_position, state.base_quaternion,
                                      state.base_twist, state.q, state.qd)]
    batch = cd.forward_dynamics_batch(system, *X, tau)
    rows = list(batch)
    assert len(batch) == N == len(rows) and all(isinstance(r, cd.ForwardDynamics) for r in rows)
    for k in range(N):
        for got, want in zip(batch[k], (batch.qdd[k], batch.base_acc[k], batch.payload_acc[k],
                                        batch.ee_wrenches[k])):
            np.testing.assert_array_equal(got, want)
        assert batch[k].regular == batch.regular[k]
    np.testing.assert_array_equal(batch[-1].qdd, rows[-1].qdd)
    for index in ([0, 2], np.array([True, False, True]), True, 1.0):
        with pytest.raises(TypeError, match="a batch is indexed by a state number or a slice"):
            batch[index]
    part = batch[1:]
    assert isinstance(part, cd.ForwardDynamicsBatch) and len(part) == N - 1
    np.testing.assert_array_equal(part.qdd, batch.qdd[1:])
    for twin in (copy.copy(batch), copy.deepcopy(batch), pickle.loads(pickle.dumps(batch))):
        assert len(twin) == N and not twin.qdd.flags.writeable
        np.testing.assert_array_equal(twin.ee_wrenches, batch.ee_wrenches)


def test_a_batch_of_read_only_inputs_uses_the_compiled_kernel(servicer):
    """Read-only arguments are copied, not passed on: the parallel kernel would compile a
    second variant, half a minute, that ``coopdyn compile`` does not build (found by a helper)."""
    from coopdyn.batch import _batch_kernels
    system, state = servicer
    n, N = system.n_joints, 2
    X = [np.tile(a, (N, 1)) for a in (state.base_position, state.base_quaternion,
                                      state.base_twist, state.q, state.qd)]
    tau, fb = np.ones((N, n)), np.ones((N, 6))
    first = cd.forward_dynamics_batch(system, *X, tau, fb)
    for a in X + [tau, fb]:
        a.setflags(write=False)
    again = cd.forward_dynamics_batch(system, *X, tau, fb)
    np.testing.assert_array_equal(again.qdd, first.qdd)
    assert len(_batch_kernels().forward_batch.signatures) == 1


def test_station_keeping_keeps_no_state_between_calls(servicer):
    # Its attitude inertia is fixed when it is built, not taken from whichever state it meets
    # first: the same call gives the same wrench whatever was called before.
    system, state = servicer
    target = dict(target_position=np.zeros(3), target_quaternion=[0.0, 0.0, 0.0, 1.0])
    other = state.replace(q=state.q + 0.4, base_twist=np.full(6, 0.05))
    spun = state.replace(base_twist=np.array([0.1, -0.2, 0.05, 0.0, 0.0, 0.0]))
    used = BaseStationKeeping(system, **target)
    used(0.0, other)
    fresh = BaseStationKeeping(system, **target)
    np.testing.assert_array_equal(used(0.0, spun)[1], fresh(0.0, spun)[1])
    from coopdyn.control.station_keeping import locked_inertia
    home = locked_inertia(system, cd.State.at_rest(system))
    np.testing.assert_allclose(fresh.inertia, home, rtol=1e-15)
    at = BaseStationKeeping(system, initial_state=other)
    np.testing.assert_allclose(at.inertia, locked_inertia(system, other), rtol=1e-15)


def test_functions_that_need_a_payload_say_so(servicer):
    from dataclasses import replace
    system, _ = servicer
    bare = cd.System(replace(system.description, payload=None))
    state = cd.State.at_rest(bare)
    zeros = np.zeros(bare.n_joints)
    calls = {
        "payload_twist": lambda: cd.payload_twist(bare, state),
        "constraint_jacobian": lambda: cd.constraint_jacobian(bare, state),
        "grasp_map": lambda: cd.grasp_map(bare, state),
        "consistent_accelerations": lambda: cd.consistent_accelerations(bare, state, np.zeros(6)),
        "inverse_dynamics: internal_wrenches": lambda: cd.inverse_dynamics(
            bare, state, zeros, internal_wrenches=np.zeros((bare.n_arms, 6))),
    }
    for what, call in calls.items():
        with pytest.raises(ValueError, match=f"^{what} needs a payload, and '.*' has none$"):
            call()


def test_resolved_rate_calls_a_twist_callable_once_per_call(servicer):
    from coopdyn.control import ResolvedRate
    system, state = servicer
    times = []

    def twist(t):
        times.append(t)
        return np.array([0.0, 0.0, 0.01, 0.02, 0.0, 0.0])

    control = ResolvedRate(system, twist)
    tau, wrench = control(0.5, state)
    assert times == [0.5] and tau.shape == (system.n_joints,) and wrench is None
    np.testing.assert_array_equal(control.joint_rates(0.5, state),
                                  control._rates_for(twist(0.5), state)[0])


def test_resolved_rate_is_the_same_a_kilometre_from_the_world_origin(servicer):
    """The drift and J* are solved about the base (before: about the world origin, where at
    1 km the Cholesky factor of the system inertia failed unnoticed; the payload twist the
    rates give was off by 3 mm/s in 0.1 m/s)."""
    from coopdyn.control import ResolvedRate
    system, state = servicer
    qd = np.linspace(-0.2, 0.2, system.n_joints)
    state = cd.project_velocity(system, state.replace(qd=qd))
    state = state.replace(base_twist=cd.base_twist_from_momentum(
        system, state, [1.0, -2.0, 0.5, 3.0, 0.0, -1.0]))      # a non-zero momentum: drift
    v = np.array([0.0, 0.0, 0.1, 0.05, 0.0, 0.0])
    near = ResolvedRate(system, lambda t: v)._rates_for(v, state)
    moved = state.replace(base_position=state.base_position + [1e3, -400.0, 250.0])
    P = cd.momentum(system, state)                              # the same motion, moved
    P[:3] += np.cross([1e3, -400.0, 250.0], P[3:])
    moved = moved.replace(base_twist=cd.base_twist_from_momentum(system, moved, P))
    assert_rel(moved.base_twist, state.base_twist, what="base twist of the moved momentum")
    far = ResolvedRate(system, lambda t: v)._rates_for(v, moved)
    assert_rel(far[0], near[0], what="joint rates")
    assert_rel(far[1], near[1], what="payload twist of the rates")


def test_a_batch_of_one_state_may_be_given_as_plain_vectors(servicer):
    system, state = servicer
    tau = np.linspace(-1.0, 1.0, system.n_joints)
    one = cd.forward_dynamics_batch(system, state.base_position, state.base_quaternion,
                                    state.base_twist, state.q, state.qd, tau)
    rows = cd.forward_dynamics_batch(system, *(np.atleast_2d(a) for a in (
        state.base_position, state.base_quaternion, state.base_twist, state.q, state.qd, tau)))
    assert len(one) == 1
    np.testing.assert_array_equal(one.qdd, rows.qdd)
    np.testing.assert_allclose(one.qdd[0], cd.forward_dynamics(system, state, tau).qdd,
                               rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"base_position must have shape \(2, 3\)"):
        cd.forward_dynamics_batch(system, state.base_position, state.base_quaternion,
                                  state.base_twist, np.stack([state.q] * 2),
                                  np.stack([state.qd] * 2), np.stack([tau] * 2))


def test_a_fixed_base_ignores_base_inputs_even_when_they_are_not_finite():
    system = cd.examples.load("fixed_dual_arm")
    state = cd.close_chain(system, cd.State.at_rest(system))
    tau = np.linspace(-1.0, 1.0, system.n_joints)
    plain = cd.forward_dynamics(system, state, tau)
    tree = cd.aba(system, state, tau)[1]
    inverse = cd.inverse_dynamics(system, state, plain.qdd).tau
    X, n = state.vector, system.n_joints
    for wrench in (np.full(6, 5.0), np.full(6, np.nan)):      # one mechanism: the kernels'
        np.testing.assert_array_equal(cd.forward_dynamics(system, state, tau, wrench).qdd, plain.qdd)
        batch = cd.forward_dynamics_batch(system, X[0:3], X[3:7], X[7:13], X[13:13 + n],
                                          X[13 + n:], tau, wrench)
        np.testing.assert_array_equal(batch.qdd[0], plain.qdd)
        np.testing.assert_array_equal(cd.aba(system, state, tau, wrench)[1], tree)
        np.testing.assert_array_equal(
            cd.inverse_dynamics(system, state, plain.qdd, base_acc=wrench).tau, inverse)
        np.testing.assert_array_equal(
            cd.inverse_dynamics(system, state, plain.qdd, base_wrench=wrench).tau, inverse)


def test_kernels_are_cached_even_where_numba_has_no_place_of_its_own(tmp_path):
    """A read-only install run by a user without a home: Numba can write neither beside the
    sources nor in its user-wide cache, and refused to compile (``import coopdyn`` failed;
    found by a helper). coopdyn then gives it a folder in the temporary directory."""
    import tempfile

    from coopdyn._jit import fallback_cache_dir, writable
    assert fallback_cache_dir(lambda folder: True) is None
    chosen = fallback_cache_dir(lambda folder: False)
    assert chosen.startswith(tempfile.gettempdir()) and "coopdyn-numba" in chosen
    assert writable(tmp_path / "new")
    (tmp_path / "file").write_text("")
    assert not writable(tmp_path / "file" / "below")      # a file where the folder would be


def test_the_fallback_cache_folder_is_private(tmp_path, monkeypatch):
    """Numba unpickles its cache index: a shared-name folder that another user made first (or
    anyone may write to) is not used; a fresh private one is (found by a helper)."""
    import os
    import tempfile

    from coopdyn import _jit
    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    planted = tmp_path / "coopdyn-numba-x"
    planted.mkdir(mode=0o777)
    os.chmod(planted, 0o777)
    chosen = _jit._private_folder("coopdyn-numba-x")
    assert chosen != str(planted) and os.stat(chosen).st_mode & 0o777 == 0o700
    own = _jit._private_folder("coopdyn-numba-y")
    assert own == str(tmp_path / "coopdyn-numba-y") and os.stat(own).st_mode & 0o077 == 0
    assert _jit._private_folder("coopdyn-numba-y") == own          # kept across runs
