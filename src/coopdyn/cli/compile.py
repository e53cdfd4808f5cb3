"""Build the on-disk kernel cache now, ahead of first use (``coopdyn compile``).

Every kernel is a Numba function cached on disk (:mod:`coopdyn._jit`). Compiling them
all from an empty cache takes a minute or two on a small machine, which is why ``make``
runs this once at install, like the build step of a compiled library: afterwards the first
call of every public function, and ``coopdyn run`` of every shipped scenario, only loads
the cache. The work is the real thing, not a list of signatures: each job calls the
public API, or runs the shipped scenarios for a few steps, and the kernels those calls
reach are compiled with exactly the argument types they meet in use.

The jobs are independent, so they run in parallel processes, one per core.
"""

from __future__ import annotations

import multiprocessing
import os
import time
from concurrent.futures import ProcessPoolExecutor
from typing import Callable

import numpy as np

_SYSTEM = "dual_arm_servicer"


def api_kinematics() -> None:
    """Kinematics, Jacobians, momentum and closure (coopdyn.kinematics)."""
    import coopdyn as cd

    system = cd.examples.load(_SYSTEM)
    state = cd.close_chain(system, cd.State.at_rest(system))
    qd = np.full(system.n_joints, 0.01)
    state = cd.project_velocity(system, state.replace(qd=qd))
    state = state.replace(base_twist=cd.base_twist_from_momentum(system, state))
    cd.forward_kinematics(system, state)
    cd.link_velocities(system, state)
    cd.ee_twists(system, state)
    cd.ee_jacobians(system, state)
    cd.generalized_jacobian(system, state)
    cd.constraint_jacobian(system, state)
    cd.payload_twist(system, state)
    cd.momentum(system, state)
    cd.momentum_matrix(system, state)
    cd.kinetic_energy(system, state)


def api_dynamics() -> None:
    """Forward, inverse and tree dynamics, load distribution, the batch kernel."""
    import coopdyn as cd

    system = cd.examples.load(_SYSTEM)
    state = cd.close_chain(system, cd.State.at_rest(system))
    n, m = system.n_joints, system.n_arms
    tau = np.zeros(n)
    fd = cd.forward_dynamics(system, state, tau)
    cd.forward_dynamics(system, state, tau, np.zeros(6), baumgarte=(1.0, 1.0))
    cd.inverse_dynamics(system, state, fd.qdd, internal_wrenches=np.zeros((m, 6)))
    cd.inverse_dynamics(system, state, fd.qdd, base_acc=np.zeros(6))
    cd.consistent_accelerations(system, state, np.zeros(6))
    cd.consistent_accelerations(system, state, np.zeros(6), base_acc=np.zeros(6))
    cd.load_distribution(system, state, np.zeros(6))
    cd.internal_wrenches(system, state, np.zeros((m, 6)))
    cd.grasp_map(system, state)
    cd.mass_matrix(system, state)
    cd.nonlinear_effects(system, state)
    cd.rnea(system, state, tau)
    cd.aba(system, state, tau)
    X = np.tile(state.vector, (2, 1))
    cd.forward_dynamics_batch(system, X[:, 0:3], X[:, 3:7], X[:, 7:13], X[:, 13:13 + n],
                              X[:, 13 + n:], np.zeros((2, n)))


def scenarios() -> None:
    """Every shipped scenario, a few control periods each, with its summary."""
    from coopdyn import scenarios as shipped
    from coopdyn.cli.run import simulate_scenario
    from coopdyn.cli.scenario import load_scenario
    from coopdyn.cli.summary import summarize

    for name in shipped.names():
        s = load_scenario(name)
        s = load_scenario(name, duration=20 * s.settings["dt"])
        summarize(s, simulate_scenario(s))


def simulation_modes() -> None:
    """The integrator paths no shipped scenario takes: rk45 and dop853, projection off (with
    and without Baumgarte), a thrust profile."""
    import coopdyn as cd

    system = cd.examples.load(_SYSTEM)
    state = cd.close_chain(system, cd.State.at_rest(system))
    short = dict(duration=0.01, dt=1e-3)
    for method in ("rk45", "dop853"):
        cd.simulate(system, state, method=method, **short)
    cd.simulate(system, state, projection=False, **short)
    cd.simulate(system, state, projection=False, baumgarte=True, **short)
    thrust = cd.WrenchProfile(times=[0.0, 0.005], values=np.full((2, 6), 0.1), interpolation="hold")
    cd.simulate(system, state, base_wrench=thrust, **short)


JOBS: tuple[Callable[[], None], ...] = (scenarios, api_dynamics, api_kinematics, simulation_modes)


def _timed(job: Callable[[], None]) -> tuple[str, float]:
    start = time.perf_counter()
    job()
    return job.__name__, time.perf_counter() - start


def compile_kernels(processes: int | None = None) -> list[tuple[str, float]]:
    """Run :data:`JOBS` (in ``processes`` worker processes; default one per core).

    Returns ``(job name, seconds)`` per job, in the order of :data:`JOBS`.
    """
    processes = processes or min(len(JOBS), os.cpu_count() or 1)
    if processes <= 1:
        return [_timed(job) for job in JOBS]
    with ProcessPoolExecutor(processes, mp_context=multiprocessing.get_context("spawn")) as pool:
        return list(pool.map(_timed, JOBS))
