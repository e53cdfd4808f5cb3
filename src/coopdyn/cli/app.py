"""The ``coopdyn`` command line: a kinematics and momentum summary of a system.

The full command line (``run``, ``check``, ``info``) is built on this module.
"""

from __future__ import annotations

import sys

import numpy as np

import coopdyn as cd


def summary(system: cd.System, state: cd.State) -> str:
    """A plain-text kinematics and momentum summary of ``system`` at ``state``."""
    kin = cd.forward_kinematics(system, state)
    rows = [f"{system!r}",
            f"  total mass {system.total_mass:.1f} kg; joints per arm "
            + ", ".join(f"{a}: {system.joint_slice(a).stop - system.joint_slice(a).start}"
                        for a in system.arm_names)]
    for j, name in enumerate(system.arm_names):
        p = kin.ee_poses[j, :3, 3]
        rows.append(f"  EE {name:>8}: position [{p[0]:+.4f}, {p[1]:+.4f}, {p[2]:+.4f}] m,"
                    f" closure error {np.abs(kin.closure_error[j]).max():.2e}")
    if kin.payload_pose is not None:
        p = kin.payload_pose[:3, 3]
        rows.append(f"  payload COM: [{p[0]:+.4f}, {p[1]:+.4f}, {p[2]:+.4f}] m")
    P = cd.momentum(system, state)
    rows.append(f"  momentum [L; p]: {np.array2string(P, precision=4, suppress_small=True)}")
    rows.append(f"  kinetic energy {cd.kinetic_energy(system, state):.6g} J")
    if not system.fixed_base:
        Jstar = cd.generalized_jacobian(system, state)
        sv = np.linalg.svd(Jstar, compute_uv=False)
        rows.append(f"  generalized Jacobian {Jstar.shape}: singular values "
                    f"{sv.max():.4g} … {sv.min():.4g}")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    """Print the summary of the default example (or of a model file given as argument)."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        system = cd.load_system(argv[0]) if argv else cd.examples.load()
    except cd.ModelError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    state = cd.State.at_rest(system)
    if system.has_payload:
        state = cd.close_chain(system, state)
    # a free-floating demo motion: the left arm's first joint turns, the base reacts
    qd = np.zeros(system.n_joints)
    qd[0] = 0.1
    state = cd.project_velocity(system, state.replace(qd=qd))
    if not system.fixed_base:
        state = state.replace(base_twist=cd.base_twist_from_momentum(system, state))
    print(summary(system, state))
    return 0
