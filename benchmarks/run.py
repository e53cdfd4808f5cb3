#!/usr/bin/env python
"""coopdyn against Pinocchio and MuJoCo, in one process, on the same system and state.

    .venv/bin/python benchmarks/run.py                # full run, prints the tables
    .venv/bin/python benchmarks/run.py --write-docs   # ... and writes docs/benchmarks.md
    .venv/bin/python benchmarks/run.py --quick        # smoke run: few repeats, small sweep

The system is the shipped dual-arm servicer (``coopdyn.examples.load()``: two 7-DoF arms on
a free-floating 500 kg base, a 50 kg payload held by two 6-D grasps), at its closed home
configuration with random closure-consistent rates and random joint torques; the
simulations coast from that state at zero torque, without a controller.

Timing: ``timeit`` with the garbage collector left *enabled* (nothing is disabled), a
warm-up first, then ``repeat`` rounds of ``number`` calls each (``number`` chosen so a
round lasts at least ``min_time``); the tables give the best round and the median round,
per call. Ratios are coopdyn time / peer time, both best-of. Before timing, each dynamics
pair (forward and inverse dynamics, simulate, the batch, rnea and aba) is checked to
compute the same thing (the "agreement" table); the kinematics rows time the nearest
Pinocchio equivalents, which the test suite checks against coopdyn. No time is asserted.
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import timeit
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import mujoco  # noqa: E402
import numba  # noqa: E402
import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

import coopdyn as cd  # noqa: E402
from benchmarks.mjcf import MUJOCO_DEFAULT_WELD, STIFF_WELD  # noqa: E402
from benchmarks.peers import (  # noqa: E402
    MujocoPeer, PinocchioConstrained, PinocchioTree, batch_inputs, batch_loop, kinematics_peers,
    pin_closure_error,
)
from benchmarks.systems import arm_sweep, closed_state, joint_sweep  # noqa: E402

TITLE = "# coopdyn benchmarks: coopdyn vs Pinocchio and MuJoCo"
FUSED = "payload fixed to arm 0, 1 constraint per other arm"
FREE = "payload as a free body, 1 constraint per arm"
SIM_ROW = "simulate 1 s, 1 ms, RK4 (zero torque, no controller)"
TARGET_HEADER = "| benchmark | coopdyn | peer | peer time | ratio | target | met |"


# -- timing -------------------------------------------------------------------------------
@dataclass
class Timing:
    best: float      # s per call
    median: float    # s per call
    number: int
    repeat: int


@dataclass
class Settings:
    repeat: int
    min_time: float
    warmup: int
    batch_n: int
    joints: tuple
    arms: tuple
    startup: str  # "full", "warm-only"


FULL = Settings(repeat=7, min_time=0.2, warmup=3, batch_n=1000, joints=(7, 14, 28, 70),
                arms=tuple(range(1, 9)), startup="full")
QUICK = Settings(repeat=2, min_time=0.005, warmup=1, batch_n=16, joints=(7, 14), arms=(1, 2),
                 startup="warm-only")


def _calibrate(fn, s: Settings):
    """Warm up ``fn``, then pick ``number`` so that one round lasts at least ``min_time``."""
    for _ in range(s.warmup):
        fn()
    timer = timeit.Timer(fn, setup="import gc; gc.enable()")  # keep the GC on: disable nothing
    number = 1
    while True:
        t = timer.timeit(number)
        if t >= s.min_time or number >= 1_000_000:
            return timer, number, t
        number = max(number * 2, int(number * s.min_time / max(t, 1e-9) * 1.1))


def measure_group(fns: dict, s: Settings, per: dict | None = None) -> dict:
    """Time several callables with their rounds *interleaved* (round-robin), so a burst of
    load on a shared machine hits them alike. Returns, per key, a :class:`Timing` or the
    reason there is none (a string: the error). ``per[key]`` divides
    the result (calls inside one call, e.g. a batch size)."""
    per = per or {}
    prepared, results = {}, {}
    for key, fn in fns.items():
        try:
            timer, number, t = _calibrate(fn, s)
            prepared[key] = (timer, number, [t])
        except Exception as err:  # report, do not fail the whole run
            results[key] = f"error: {type(err).__name__}: {err}"
    for _ in range(max(s.repeat - 1, 1)):
        for key, (timer, number, rounds) in prepared.items():
            rounds.append(timer.timeit(number))
    for key, (timer, number, rounds) in prepared.items():
        per_call = [r / number / per.get(key, 1) for r in rounds]
        results[key] = Timing(best=min(per_call), median=statistics.median(per_call),
                              number=number, repeat=len(rounds))
    return {key: results[key] for key in fns}


def measure(fn, s: Settings, per: int = 1):
    """A :class:`Timing` of one callable (or the reason there is none)."""
    return measure_group({"x": fn}, s, {"x": per})["x"]


def fmt_time(t) -> str:
    if isinstance(t, str):
        return t
    b, m = t.best, t.median
    if b >= 1e-2:
        return f"{b * 1e3:,.2f} ms (median {m * 1e3:,.2f})"
    return f"{b * 1e6:,.2f} µs (median {m * 1e6:,.2f})"


def ratio(a, b) -> float | None:
    if isinstance(a, Timing) and isinstance(b, Timing):
        return a.best / b.best
    return None


def fmt_ratio(r) -> str:
    return "n/a" if r is None else f"{r:.2f}"


def met(r, target) -> str:
    if r is None:
        return "n/a"
    return "yes" if r <= target else "NO"


def table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def rel(a, b) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / max(np.abs(b).max(), 1e-12))


# -- machine ---------------------------------------------------------------------------
def machine() -> dict:
    cpu = "unknown"
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    try:
        commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"],
                                capture_output=True, text=True, timeout=10).stdout.strip()
        watched = ("src", "benchmarks", "tests/reference")      # the code and its peers
        dirty = [p for p in watched if subprocess.run(
            ["git", "-C", str(ROOT), "status", "--porcelain", "--", p],
            capture_output=True, text=True, timeout=10).stdout.strip()]
        commit = (commit or "unknown") + (f" ({', '.join(dirty)} modified)" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        commit = "unknown"
    return {
        "CPU": cpu,
        "cores": (f"{os.cpu_count()} logical, {usable} usable; "
                  f"Numba threads {numba.get_num_threads()}"),
        "OS": platform.platform(),
        "Python": platform.python_version(),
        "versions": (f"coopdyn {cd.__version__} (git {commit}), numpy {np.__version__}, "
                     f"numba {numba.__version__}, pin {pin.__version__}, "
                     f"mujoco {mujoco.__version__}"),
    }


# -- the benchmark state -----------------------------------------------------------------
def example_state(system, seed: int = 0):
    """Closed home configuration with random closure-consistent rates, random torques."""
    rng = np.random.default_rng(seed)
    state = cd.close_chain(system, cd.State.at_rest(system))
    state = cd.project_velocity(system, state.replace(qd=rng.normal(size=system.n_joints) * 0.3,
                                                      base_twist=rng.normal(size=6) * 0.02))
    tau = rng.normal(size=system.n_joints) * 5.0
    return state, tau


def many_states(system, n: int, seed: int = 1):
    """``n`` closed, consistent states near home (arm 0 perturbed, the others closed)."""
    rng = np.random.default_rng(seed)
    home = cd.State.at_rest(system)
    s0 = system.joint_slice(0)
    states = []
    while len(states) < n:
        q = home.q.copy()
        q[s0] += rng.normal(0.0, 0.05, s0.stop - s0.start)
        quat = rng.normal(size=4)
        st = cd.State.at_rest(system, q, base_position=rng.uniform(-1, 1, 3),
                              base_quaternion=quat / np.linalg.norm(quat))
        try:
            st = cd.close_chain(system, st)
        except cd.ClosureError:
            continue
        states.append(cd.project_velocity(system, st.replace(
            qd=rng.normal(size=system.n_joints) * 0.3, base_twist=rng.normal(size=6) * 0.02)))
    taus = rng.normal(size=(n, system.n_joints)) * 5.0
    return states, taus


# -- sections ----------------------------------------------------------------------------
def section_targets(system, state, tau, s: Settings, notes: list, agreement: list):
    rows = []
    peer = PinocchioConstrained.build(system, state, tau, fuse_payload=True)
    free = PinocchioConstrained.build(system, state, tau)     # the payload as a free body
    a_pin = peer.forward().copy()
    base_acc_pin, qdd_pin = peer.split(a_pin)
    tree = PinocchioTree.build(system, state, qdd_pin, base_acc_pin, tau)
    mj = MujocoPeer.build(system, state, tau)

    # forward dynamics
    fd = None
    try:
        fd = cd.forward_dynamics(system, state, tau)
        agreement.append(["forward_dynamics qdd vs constraintDynamics",
                          f"{rel(fd.qdd, qdd_pin):.1e} rel."])
        agreement.append(["forward_dynamics base_acc vs constraintDynamics",
                          f"{rel(fd.base_acc, base_acc_pin):.1e} rel."])
        agreement.append(["forward_dynamics qdd vs constraintDynamics, payload as a free body",
                          f"{rel(fd.qdd, free.split(free.forward().copy())[1]):.1e} rel."])
    except Exception as err:
        agreement.append(["forward_dynamics", f"error: {type(err).__name__}: {err}"])
    g = measure_group({"fd": lambda: cd.forward_dynamics(system, state, tau),
                       "cd": peer.bound(), "cd_free": free.bound()}, s)
    t_fd, t_cd, t_cd_free = g["fd"], g["cd"], g["cd_free"]
    r = ratio(t_fd, t_cd)
    rows.append(["forward_dynamics", fmt_time(t_fd), f"Pinocchio constraintDynamics ({FUSED})",
                 fmt_time(t_cd), fmt_ratio(r), "≤ 0.8", met(r, 0.8)])

    # inverse dynamics: a closure-consistent qdd from coopdyn's own forward dynamics
    if fd is not None:
        qdd = np.asarray(fd.qdd)
        try:
            idr = cd.inverse_dynamics(system, state, qdd)
            back = cd.forward_dynamics(system, state, idr.tau)
            agreement.append(["forward_dynamics(inverse_dynamics(qdd).tau).qdd vs qdd",
                              f"{rel(back.qdd, qdd):.1e} rel."])
        except Exception as err:
            agreement.append(["inverse_dynamics", f"error: {type(err).__name__}: {err}"])
        g = measure_group({"id": lambda: cd.inverse_dynamics(system, state, qdd),
                           "rnea": tree.bound("rnea")}, s)
        t_id, t_rnea = g["id"], g["rnea"]
    else:
        t_id = "n/a (needs forward_dynamics for a consistent qdd)"
        t_rnea = measure(tree.bound("rnea"), s)
    r = ratio(t_id, t_rnea)
    rows.append(["inverse_dynamics", fmt_time(t_id), "Pinocchio rnea (tree, no closure)",
                 fmt_time(t_rnea), fmt_ratio(r), "≤ 2.0", met(r, 2.0)])

    # simulate 1 s at 1 ms, RK4, no controller (zero torque)
    zero = np.zeros(system.n_joints)
    pin_sim = PinocchioConstrained.build(system, state, zero, fuse_payload=True)
    mj_sim = MujocoPeer.build(system, state, zero)
    mj_fused = MujocoPeer.build(system, state, zero, fuse_payload=True)
    steps = 1000
    traj = None
    try:
        traj = cd.simulate(system, state, duration=1.0, dt=1e-3, method="rk4")
    except Exception as err:
        agreement.append(["simulate", f"error: {type(err).__name__}: {err}"])
    g = measure_group({
        "sim": lambda: cd.simulate(system, state, duration=1.0, dt=1e-3, method="rk4"),
        "sim_free": lambda: cd.simulate(system, state, duration=1.0, dt=1e-3, method="rk4",
                                        projection=False),
        "mj": lambda: mj_sim.simulate(1.0),
        "mj_fused": lambda: mj_fused.simulate(1.0),
        "mj_rec": lambda: mj_sim.simulate_recorded(1.0),
        "rk4": lambda: pin_sim.rk4(1.0, 1e-3)}, s)
    t_sim, t_mj, t_mj_rec, t_rk4 = g["sim"], g["mj"], g["mj_rec"], g["rk4"]
    t_mj_fused = g["mj_fused"]
    q_pin, _ = pin_sim.rk4(1.0, 1e-3)
    Q_mj, _ = mj_sim.simulate_recorded(1.0)
    mj_closure = mj_sim.closure_error_run(1.0)
    mj_fused_closure = mj_fused.closure_error_run(1.0)
    mj_soft = MujocoPeer.build(system, state, zero, weld=MUJOCO_DEFAULT_WELD).closure_error_run(1.0)
    pin_closure = pin_closure_error(pin_sim.ref, q_pin)
    nq_b = 7 if pin_sim.ref.floating else 0
    q_pin_joints = q_pin[nq_b:nq_b + system.n_joints]
    q_mj_joints = Q_mj[-1][mj_sim.msys.joint_qpos]
    agreement.append(["MuJoCo (stiff welds) final joint positions vs Pinocchio RK4, 1 s",
                      f"{np.abs(q_mj_joints - q_pin_joints).max():.1e} rad"])
    if traj is not None:
        try:
            agreement.append(["simulate final joint positions vs Pinocchio RK4, 1 s",
                              f"{np.abs(np.asarray(traj.q)[-1] - q_pin_joints).max():.1e} rad"])
            ce = np.abs(np.asarray(traj.closure_error)).max()
            notes.append(f"closure error over the 1 s run: coopdyn simulate ≤ {ce:.1e} (rad, m)")
        except Exception as err:
            agreement.append(["simulate result", f"error: {type(err).__name__}: {err}"])
    notes.append(f"closure error over the 1 s run: MuJoCo (soft welds, "
                 f"solref {STIFF_WELD['solref']}, solimp {STIFF_WELD['solimp']}; each EE "
                 f"against the payload, a free body there) "
                 f"≤ {mj_closure[0]:.1e} m, {mj_closure[1]:.1e} rad; "
                 f"Pinocchio RK4 (exact constraints, no stabilisation; arm 1 against the "
                 f"payload on arm 0, as coopdyn measures it) at 1 s: "
                 f"{pin_closure[0]:.1e} m, {pin_closure[1]:.1e} rad; MuJoCo with the payload "
                 f"fixed to arm 0 (one weld, the same stiffness) ≤ {mj_fused_closure[0]:.1e} m, "
                 f"{mj_fused_closure[1]:.1e} rad")
    notes.append("coopdyn's simulate does more than the peers in the timed run: it projects "
                 "the state onto the closure after every step and records per step the state, "
                 "its derivative, the payload acceleration, the EE and base wrenches, then "
                 "builds the Trajectory (momentum, energy, closure error per row); without "
                 f"the projection it takes {fmt_time(g['sim_free'])}")
    notes.append(f"for comparison, MuJoCo's default welds (solref "
                 f"{MUJOCO_DEFAULT_WELD['solref']}, solimp {MUJOCO_DEFAULT_WELD['solimp']}) "
                 f"would let the grasps slip by ≤ {mj_soft[0]:.1e} m, {mj_soft[1]:.1e} rad "
                 "over the same run")
    pushed = [MujocoPeer.build(system, state, tau, weld=w).closure_error_run(1.0)
              for w in (STIFF_WELD, MUJOCO_DEFAULT_WELD)]
    notes.append(f"the timed runs coast at zero torque, the gentlest case for soft welds: "
                 f"under the random joint torques of the single calls, held for the 1 s, "
                 f"MuJoCo's grasps slip by ≤ {pushed[0][0]:.1e} m, {pushed[0][1]:.1e} rad "
                 f"(the welds timed) and ≤ {pushed[1][0]:.1e} m, {pushed[1][1]:.1e} rad "
                 "(its default welds)")
    r = ratio(t_sim, t_mj)
    rows.append([SIM_ROW, fmt_time(t_sim),
                 f"MuJoCo mj_step(nstep={steps}), RK4, 2 welds", fmt_time(t_mj), fmt_ratio(r),
                 "≤ 1.0", met(r, 1.0)])
    r = ratio(t_sim, t_mj_fused)
    rows.append([SIM_ROW, fmt_time(t_sim),
                 f"MuJoCo mj_step(nstep={steps}), RK4, payload fixed to arm 0, 1 weld",
                 fmt_time(t_mj_fused), fmt_ratio(r), "≤ 1.0", met(r, 1.0)])
    r = ratio(t_sim, t_rk4)
    rows.append([SIM_ROW, fmt_time(t_sim),
                 "Python RK4 loop over Pinocchio constraintDynamics", fmt_time(t_rk4),
                 fmt_ratio(r), "≤ 0.3", met(r, 0.3)])

    # many states
    states, taus = many_states(system, s.batch_n)     # the payload fixed to arm 0 in Pinocchio
    Q, V, T = batch_inputs(peer.ref, states, taus)
    arrays = dict(
        base_position=np.array([x.base_position for x in states]),
        base_quaternion=np.array([x.base_quaternion for x in states]),
        base_twist=np.array([x.base_twist for x in states]),
        q=np.array([x.q for x in states]), qd=np.array([x.qd for x in states]), tau=taus)
    args = (system, arrays["base_position"], arrays["base_quaternion"], arrays["base_twist"],
            arrays["q"], arrays["qd"], arrays["tau"])
    A_pin = batch_loop(peer, Q, V, T)
    try:
        out = cd.forward_dynamics_batch(*args)
        nb = peer.ref.nb
        agreement.append([f"forward_dynamics_batch qdd vs Pinocchio loop ({s.batch_n} states)",
                          f"{rel(out.qdd, A_pin[:, nb:nb + system.n_joints]):.1e} rel."])
    except Exception as err:
        agreement.append(["forward_dynamics_batch", f"error: {type(err).__name__}: {err}"])
    g = measure_group({"batch": lambda: cd.forward_dynamics_batch(*args),
                       "loop": lambda: batch_loop(peer, Q, V, T)}, s,
                      {"batch": s.batch_n, "loop": s.batch_n})
    t_batch, t_loop = g["batch"], g["loop"]
    r = ratio(t_batch, t_loop)
    threads = numba.get_num_threads()
    rows.append([f"forward_dynamics_batch, per state (N = {s.batch_n}, {threads} Numba "
                 "threads: both cores, as the target asks)", fmt_time(t_batch),
                 "Python loop over Pinocchio constraintDynamics (one thread)", fmt_time(t_loop),
                 fmt_ratio(r), "≤ 0.5", met(r, 0.5)])
    numba.set_num_threads(1)
    try:
        t_one = measure_group({"batch": lambda: cd.forward_dynamics_batch(*args)}, s,
                              {"batch": s.batch_n})["batch"]
    finally:
        numba.set_num_threads(threads)
    r = ratio(t_one, t_loop)
    rows.append([f"forward_dynamics_batch on one Numba thread, per state (N = {s.batch_n})",
                 fmt_time(t_one), "Python loop over Pinocchio constraintDynamics (one thread)",
                 fmt_time(t_loop), fmt_ratio(r), "none (information)", "—"])

    # peers only
    peer_rows = [
        [f"Pinocchio constraintDynamics ({FUSED})", fmt_time(t_cd)],
        [f"Pinocchio constraintDynamics ({FREE})", fmt_time(t_cd_free)],
        ["Pinocchio rnea (tree without payload)", fmt_time(t_rnea)],
        ["Pinocchio aba (tree without payload)", fmt_time(measure(tree.aba, s))],
        ["MuJoCo mj_forward (2 welds)", fmt_time(measure(mj.forward, s))],
        [f"MuJoCo mj_step × {steps} (nstep), RK4, 2 welds", fmt_time(t_mj)],
        [f"MuJoCo mj_step × {steps} (nstep), RK4, payload fixed to arm 0, 1 weld",
         fmt_time(t_mj_fused)],
        [f"MuJoCo Python loop of {steps} mj_step, recording qpos/qvel", fmt_time(t_mj_rec)],
        [f"Python RK4 over Pinocchio constraintDynamics, {steps} steps (recording)",
         fmt_time(t_rk4)],
        [f"Python loop of constraintDynamics, per state (N = {s.batch_n})", fmt_time(t_loop)],
    ]
    mj.reset()
    mj.forward()
    a_mj = mj.msys.data.qacc[mj.msys.joint_dof]
    agreement.append(["MuJoCo mj_forward joint accelerations vs constraintDynamics "
                      "(soft welds, at the state)",
                      f"{rel(a_mj, qdd_pin):.1e} rel."])
    return rows, peer_rows, peer


def section_kinematics(system, state, peer, s: Settings):
    rows = []
    peers = kinematics_peers(peer)
    calls = {
        "forward_kinematics": lambda: cd.forward_kinematics(system, state),
        "ee_twists": lambda: cd.ee_twists(system, state),
        "ee_jacobians": lambda: cd.ee_jacobians(system, state),
        "momentum": lambda: cd.momentum(system, state),
        "generalized_jacobian": lambda: cd.generalized_jacobian(system, state),
    }
    for name, fn in calls.items():
        pin_name, pin_fn = peers[name]
        g = measure_group({"c": fn, "p": pin_fn}, s)
        t_c, t_p = g["c"], g["p"]
        rows.append([name, fmt_time(t_c), pin_name, fmt_time(t_p), fmt_ratio(ratio(t_c, t_p))])
    return rows


def section_tree(system, state, tau, peer: PinocchioConstrained, s: Settings, agreement: list):
    """coopdyn's open-tree functions (payload removed) vs Pinocchio's on the same tree."""
    base_acc, qdd = peer.split(peer.forward().copy())
    tree = PinocchioTree.build(system, state, qdd, base_acc, tau)
    nb = tree.ref.nb

    def check(name, fn):
        try:
            fn()
        except Exception as err:
            agreement.append([name, f"error: {type(err).__name__}: {err}"])

    def rnea_check():
        tau_c = cd.rnea(system, state, qdd, base_acc)[1]
        agreement.append(["rnea tau (tree) vs Pinocchio rnea",
                          f"{rel(tau_c, tree.rnea()[nb:]):.1e} rel."])

    def aba_check():
        qdd_c = cd.aba(system, state, tau)[1]
        agreement.append(["aba qdd (tree) vs Pinocchio aba",
                          f"{rel(qdd_c, tree.aba()[nb:]):.1e} rel."])

    check("rnea", rnea_check)
    check("aba", aba_check)
    rows = []
    for name, call, pin_name, pin_fn in [
        ("rnea", lambda: cd.rnea(system, state, qdd, base_acc), "rnea", tree.bound("rnea")),
        ("aba", lambda: cd.aba(system, state, tau), "aba", tree.bound("aba")),
        ("mass_matrix", lambda: cd.mass_matrix(system, state), "crba (upper triangle)",
         tree.bound("crba")),
    ]:
        g = measure_group({"c": call, "p": pin_fn}, s)
        t_c, t_p = g["c"], g["p"]
        rows.append([name, fmt_time(t_c), pin_name, fmt_time(t_p), fmt_ratio(ratio(t_c, t_p))])
    return rows


def section_scaling(s: Settings):
    """coopdyn forward_dynamics and Pinocchio constraintDynamics over the sweep systems,
    all timed in one interleaved group."""
    sweeps = {"joints": joint_sweep(s.joints), "arms": arm_sweep(s.arms)}
    fns, agree = {}, {}
    for kind, systems in sweeps.items():
        for size, system in systems:
            state = closed_state(system)
            tau = np.random.default_rng(2).normal(size=system.n_joints)
            peer = PinocchioConstrained.build(system, state, tau, fuse_payload=True)
            agree[(kind, size)] = rel(cd.forward_dynamics(system, state, tau).qdd,
                                      peer.split(peer.forward().copy())[1])
            fns[(kind, size, "c")] = (lambda sy=system, st=state, t=tau:
                                      cd.forward_dynamics(sy, st, t))
            fns[(kind, size, "p")] = peer.bound()
    times = measure_group(fns, s)
    tables, summaries = {}, {}
    for kind, systems in sweeps.items():
        rows = []
        first = systems[0][0]
        c0, p0 = times[(kind, first, "c")], times[(kind, first, "p")]
        for size, system in systems:
            t_c, t_p = times[(kind, size, "c")], times[(kind, size, "p")]
            rows.append([size, system.n_joints, fmt_time(t_c), fmt_ratio(ratio(t_c, c0)),
                         fmt_time(t_p), fmt_ratio(ratio(t_p, p0)), fmt_ratio(ratio(t_c, t_p)),
                         f"{agree[(kind, size)]:.0e}"])
        last = systems[-1][0]
        gc_, gp = ratio(times[(kind, last, "c")], c0), ratio(times[(kind, last, "p")], p0)
        tables[kind] = rows
        if kind == "joints":
            summaries[kind] = (f"coopdyn forward_dynamics growth {first} → {last} "
                               f"joints per arm: "
                               f"{fmt_ratio(gc_)}× (target ≤ 12×: {met(gc_, 12.0)}); "
                               f"Pinocchio constraintDynamics: {fmt_ratio(gp)}×")
        else:
            summaries[kind] = (f"growth {first} → {last} arms: coopdyn {fmt_ratio(gc_)}×, "
                               f"Pinocchio {fmt_ratio(gp)}×")
    return tables["joints"], summaries["joints"], tables["arms"], summaries["arms"]


_STARTUP_CHILD = textwrap.dedent("""
    import json, time
    t0 = time.perf_counter()
    import numpy as np
    import coopdyn as cd
    t1 = time.perf_counter()
    system = cd.examples.load()
    state = cd.close_chain(system, cd.State.at_rest(system))
    t2 = time.perf_counter()
    cd.forward_dynamics(system, state, np.zeros(system.n_joints))
    out = {"import": t1 - t0, "load_close": t2 - t1, "first_call": time.perf_counter() - t2}
    print("STARTUP " + json.dumps(out))
""")


def _startup_once(cache_dir: str | None) -> dict:
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", _STARTUP_CHILD], capture_output=True, text=True,
                          env=env, timeout=1800)
    wall = time.perf_counter() - t
    line = next((l for l in proc.stdout.splitlines() if l.startswith("STARTUP ")), None)
    if proc.returncode != 0 or line is None:
        return {"error": (proc.stderr.strip().splitlines() or ["no output"])[-1], "wall": wall}
    out = json.loads(line[len("STARTUP "):])
    out["wall"] = wall
    return out


def _startup_median(cache_dir: str | None, runs: int) -> dict:
    """:func:`_startup_once` ``runs`` times: the run whose total (import, load and first
    call) is the median of the totals (the first error, if any run fails). Not the sum of
    each part's median, which skewed noise makes smaller than any run's total."""
    results = [_startup_once(cache_dir) for _ in range(runs)]
    failed = next((r for r in results if "error" in r), None)
    if failed is not None:
        return failed
    results.sort(key=_startup_total)
    return dict(results[(runs - 1) // 2], runs=runs)


def _startup_total(r: dict) -> float:
    return r["import"] + r["load_close"] + r["first_call"]


def _compile_once(cache_dir: str) -> str:
    """``coopdyn compile`` into ``cache_dir`` (what ``make`` runs at install): its wall time."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache_dir)
    t = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "coopdyn", "compile"], capture_output=True,
                          text=True, env=env, timeout=1800)
    if proc.returncode != 0:
        return f"failed: {(proc.stderr.strip().splitlines() or ['no output'])[-1]}"
    return f"{time.perf_counter() - t:.0f} s on {os.cpu_count()} cores"


def section_startup(s: Settings):
    """Start-up in child processes: ``import coopdyn`` + a first ``forward_dynamics``
    (interpreter start-up is outside it; the process wall time includes it)."""
    rows = []

    def row(label, r, target):
        runs = f" (median of {r['runs']})" if r.get("runs", 1) > 1 else ""
        if "error" in r:
            rows.append([label, f"error: {r['error']}", "", "", "", f"{r['wall']:.2f} s",
                         target, "n/a"])
            return
        t = _startup_total(r)
        total, first = f"{t:.2f} s{runs}", f"{r['first_call']:.2f} s"
        verdict = "—"                                   # a row for information
        if target.startswith("≤"):
            verdict = "yes" if t <= float(target.split()[1]) else "NO"
        rows.append([label, f"{r['import']:.2f} s", f"{r['load_close']:.2f} s", first, total,
                     f"{r['wall']:.2f} s", target, verdict])

    if s.startup == "full":
        with tempfile.TemporaryDirectory(prefix="coopdyn-numba-") as cache:
            row("first call in a fresh environment: empty Numba cache, pure JIT (a new "
                "NUMBA_CACHE_DIR)", _startup_once(cache), "≤ 5 s")
            row("warm Numba cache (the same dir, later runs)", _startup_median(cache, 5), "≤ 1 s")
        with tempfile.TemporaryDirectory(prefix="coopdyn-numba-") as cache:
            build = _compile_once(cache)
            row(f"after the install step of `make`, which runs `coopdyn compile` ({build}; "
                "so not a first call from an empty cache)", _startup_median(cache, 5),
                "none (information)")
    else:
        row("warm (current NUMBA_CACHE_DIR; --quick skips the cold run)",
            _startup_median(os.environ.get("NUMBA_CACHE_DIR"), 3), "≤ 1 s")
    return rows


# -- main ------------------------------------------------------------------------------
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="smoke run: few repeats, small sweep")
    ap.add_argument("--write-docs", action="store_true",
                    help="write docs/benchmarks.md from this run (not with --quick)")
    args = ap.parse_args(argv)
    if args.quick and args.write_docs:
        ap.error("--write-docs needs a full run; drop --quick")
    s = QUICK if args.quick else FULL
    started = datetime.datetime.now().astimezone()
    t_run = time.perf_counter()

    out: list[str] = []

    def emit(text: str = "") -> None:
        print(text, flush=True)
        out.append(text)

    emit(TITLE)
    emit()
    quick_note = " (--quick: smoke run, numbers not meaningful)" if args.quick else ""
    emit(f"Run {started:%Y-%m-%d %H:%M %Z}{quick_note}.")
    emit()
    emit(table(["machine", ""], [[k, v] for k, v in machine().items()]))
    emit()

    system = cd.examples.load()
    state, tau = example_state(system)
    emit(f"System: {system!r} (`coopdyn.examples.load()`), closed home configuration, random "
         "closure-consistent rates (`cd.project_velocity`), random joint torques. "
         f"Timing: best of {s.repeat} rounds (median in parentheses), per call, GC enabled.")
    emit()

    notes: list[str] = []
    agreement: list[list[str]] = []
    rows, peer_rows, peer = section_targets(system, state, tau, s, notes, agreement)
    emit("## Targets: coopdyn vs peers (ratio = coopdyn time / peer time, best of rounds)")
    emit()
    emit(TARGET_HEADER)
    emit("|---|---|---|---|---|---|---|")
    for r in rows:
        emit("| " + " | ".join(r) + " |")
    emit()
    for n in notes:
        emit(f"- {n}")
    emit()

    emit("## Peers")
    emit()
    emit(table(["peer", "time"], peer_rows))
    emit()
    emit("Pinocchio: model from `tests/reference/pinocchio_model.py` (free-flyer base and "
         "arms). The peer timed against has the payload fixed to arm 0's last link and one 6-D "
         "RigidConstraintModel per other arm: the smallest model of this system, and the one "
         "coopdyn itself uses (nv = 6 + n); the payload as a second free body with a constraint "
         "per arm (nv = 12 + n) is in the peers table for comparison. `constraintDynamics` "
         "with the default `ProximalSettings` (mu = 0, one iteration: one exact KKT solve), "
         "after `initConstraintDynamics`, every argument bound once (`functools.partial`); "
         "`rnea`, `aba` and `crba` bound the same way; the RK4 peer is classical "
         "4th-order RK4 in embedded coordinates (quaternions renormalised after each step, as "
         "coopdyn integrates), four `constraintDynamics` calls per step. MuJoCo: `benchmarks/mjcf.py`, the "
         "payload a free body with one site weld per grasp (two welds, as the target is set; "
         "a second row has the payload fixed in arm 0's last link with one weld, MuJoCo's "
         "smaller model) "
         f"with solref {STIFF_WELD['solref']} (time constant 2 × timestep, the smallest "
         "MuJoCo accepts without disabling its safety floor; a stiffer weld measured worse) "
         f"and solimp {STIFF_WELD['solimp']} (0.9999 is MuJoCo's largest impedance): the "
         "stiffest welds at a 1 ms step; contacts disabled; default Newton solver. See the "
         "closure errors under the targets table for what MuJoCo's default, softer welds "
         "would give.")
    emit()

    emit("## Kinematics: coopdyn vs the nearest Pinocchio calls (no targets)")
    emit()
    emit(table(["coopdyn", "coopdyn time", "Pinocchio", "Pinocchio time", "ratio"],
               section_kinematics(system, state, peer, s)))
    emit()
    emit("Pinocchio runs on the model with the payload fixed to arm 0, as coopdyn's; its "
         "momentum is centroidal (about the COM) where coopdyn's is about the world origin, so "
         "the rows are for scale, not a target.")
    emit()

    emit("## Open-tree dynamics (payload and closure removed; no targets)")
    emit()
    tree_rows = section_tree(system, state, tau, peer, s, agreement)
    emit(table(["coopdyn", "coopdyn time", "Pinocchio", "Pinocchio time", "ratio"], tree_rows))
    emit()

    emit("## Agreement (checked before timing)")
    emit()
    emit(table(["quantity", "largest difference (rel. = relative to the largest entry)"],
               agreement))
    emit()

    joint_rows, summary, arm_rows, summary_arms = section_scaling(s)
    header = ["joints n", "coopdyn forward_dynamics", "growth",
              "Pinocchio constraintDynamics", "growth", "ratio", "qdd agreement (rel.)"]
    emit("## Scaling: cost per call vs joints per arm (2 arms)")
    emit()
    emit(table(["joints per arm"] + header, joint_rows))
    emit()
    emit(f"- {summary}")
    emit()
    emit("## Scaling: cost per call vs number of arms (7 joints each)")
    emit()
    emit(table(["arms"] + header, arm_rows))
    emit()
    emit(f"- {summary_arms}")
    emit()
    emit("Sweep systems: `benchmarks/systems.py` (seeded random well-conditioned DH arms, "
         "500 kg base, 50 kg payload held by every arm, closed by construction).")
    emit()

    emit("## Start-up (separate processes)")
    emit()
    emit(table(["case", "import coopdyn", "load + close_chain", "first forward_dynamics",
                "import + first call", "process wall", "target", "met"], section_startup(s)))
    emit()
    emit(f"Total benchmark time: {time.perf_counter() - t_run:.0f} s.")

    if args.write_docs:
        write_docs(out)
    return 0


def write_docs(lines: list[str]) -> None:
    """Write docs/benchmarks.md atomically (temp file beside it, then os.replace)."""
    text = "\n".join(lines).rstrip() + "\n\n" + textwrap.dedent("""\
        ## How to rerun

        ```sh
        make bench                                            # prints these tables
        .venv/bin/python benchmarks/run.py --write-docs       # regenerates this file
        ```

        This file is written by `benchmarks/run.py --write-docs`; every number above comes from
        that run on the machine described at the top. Do not edit it by hand.
        """)
    path = ROOT / "docs" / "benchmarks.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=".benchmarks.", suffix=".md.tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o644)  # mkstemp creates 0600; the docs are world-readable
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    print(f"\nwrote {path}")


if __name__ == "__main__":
    sys.exit(main())
