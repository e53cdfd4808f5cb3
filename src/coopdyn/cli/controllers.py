"""Scenario ``controller`` and ``base.station_keeping`` blocks → :mod:`coopdyn.control` objects.

The payload path's waypoints become a :class:`~coopdyn.control.PosePath`, absolute or
relative to the initial payload (or end-effector) pose. Station keeping is combined with
payload tracking through ``PayloadTracking(base_controller=...)`` (the tracking then
accounts for the thrust), and with joint PD or no controller by adding its base wrench.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

import coopdyn as cd
from coopdyn.cli import schema
from coopdyn.cli.joints import arm_values
from coopdyn.control import (
    BaseStationKeeping, JointPD, PayloadTracking, PosePath, ResolvedRate, radial_squeeze,
    second_order,
)
from coopdyn.model.errors import ModelError
from coopdyn.spatial import homogeneous, rotation_to_quat, rpy_to_rotation


class WithStationKeeping:
    """Joint torques of ``arms`` (or zero) plus the base wrench of ``keeper``."""

    def __init__(self, arms: Callable | None, keeper: BaseStationKeeping):
        self.arms, self.keeper = arms, keeper

    def reference(self, t):
        return self.arms.reference(t) if hasattr(self.arms, "reference") else None

    def __call__(self, t, state):
        tau, fb = self.keeper(t, state)
        if self.arms is not None:
            tau, own = self.arms(t, state)
            fb = fb if own is None else fb + np.asarray(own, float)
        return tau, fb


def waypoint_path(path: schema.Path, start: np.ndarray) -> PosePath:
    """The :class:`PosePath` of ``path`` given the initial pose ``start`` (4, 4), world.

    ``relative``: ``p = p₀ + xyz``, ``R = R(rpy) R₀`` (world axes); ``payload``:
    ``p = p₀ + R₀ xyz``, ``R = R₀ R(rpy)`` (initial body axes); ``world``: absolute.
    The path starts from ``start`` at t = 0 unless its first waypoint is at t = 0.
    """
    R0, p0 = start[:3, :3], start[:3, 3]
    times, poses = [], []
    if path.waypoints[0].t > 0.0:
        times.append(0.0)
        poses.append(start)
    for w in path.waypoints:
        R, p = rpy_to_rotation(np.array(w.rpy, float)), np.array(w.xyz, float)
        if path.frame == "relative":
            R, p = R @ R0, p0 + p
        elif path.frame == "payload":
            R, p = R0 @ R, p0 + R0 @ p
        times.append(w.t)
        poses.append(homogeneous(R, p))
    return PosePath(times=times, poses=poses)


def _squeeze(block: schema.PayloadTrackingBlock, system: cd.System) -> np.ndarray | None:
    if system.n_arms == 1 and np.any(block.squeeze):
        raise ModelError(f"one arm cannot squeeze the payload ({system.name!r} has one grasp, "
                         "so no internal force); remove squeeze", field="controller.squeeze")
    if isinstance(block.squeeze, tuple):
        if len(block.squeeze) != system.n_arms:
            raise ModelError(f"needs one [n; f] per arm ({system.n_arms}), got "
                             f"{len(block.squeeze)}", field="controller.squeeze")
        return np.array(block.squeeze, float)
    return radial_squeeze(system, block.squeeze) if block.squeeze > 0 else None


def _payload_pose(system: cd.System, state: cd.State) -> np.ndarray:
    return cd.forward_kinematics(system, state).payload_pose


def _require_payload(system: cd.System, kind: str) -> None:
    if not system.has_payload:
        raise ModelError(f"{kind} needs a payload; {system.name!r} has none",
                         field="controller.type")


def _payload_tracking(block, system, state, keeper):
    _require_payload(system, "payload_tracking")
    path = waypoint_path(block.path, _payload_pose(system, state))
    return PayloadTracking(system, path, bandwidth=block.bandwidth,
                           attitude_bandwidth=block.attitude_bandwidth,
                           squeeze=_squeeze(block, system), base_controller=keeper,
                           null_bandwidth=block.null_bandwidth)


def _resolved_rate(block, system, state, mode):
    if mode != "free-floating":
        raise ModelError(f"resolved_rate works through the generalized Jacobian of a "
                         f"free-floating base; the base mode is {mode}", field="controller.type")
    if block.target == "payload":
        _require_payload(system, "resolved_rate with target payload")
        start = _payload_pose(system, state)
    elif system.has_payload:
        raise ModelError("with a payload the arms move together: use target payload",
                         field="controller.target")
    elif block.target not in system.arm_names:
        raise ModelError(f"names no arm: {block.target!r} (arms are {list(system.arm_names)})",
                         field="controller.target")
    else:
        start = cd.forward_kinematics(system, state).ee_poses[system.arm_index(block.target)]
    return ResolvedRate(system, waypoint_path(block.path, start), target=block.target,
                        gain=block.gain, velocity_gain=block.velocity_gain,
                        damping=block.damping, threshold=block.threshold)


def _joint_pd(block, system, state):
    if block.targets == "initial":
        q_ref = state.q
    elif block.targets == "home":
        q_ref = system.model.home
    else:
        q_ref = arm_values(system, block.targets, state.q, "controller.targets")
    kp, kd, _ = _joint_gains(block, system, state)
    return JointPD(system, q_ref, kp, kd, bias_compensation=block.bias_compensation)


def _joint_gains(block: schema.JointPDBlock, system, state):
    """``(k_p, k_d, H_ii)`` (n,) per joint: the block's gains, else from its bandwidth and each
    joint's inertia ``H_ii`` at ``state`` (kg·m² or kg)."""
    kp, kd = second_order(block.bandwidth, block.damping)
    H = np.diag(cd.mass_matrix(system, state))[-system.n_joints:]
    return (kp * H if block.kp is None else np.full(system.n_joints, block.kp),
            kd * H if block.kd is None else np.full(system.n_joints, block.kd), H)


def loop_rates(block, base: schema.BaseBlock, system: cd.System,
               state: cd.State) -> list[tuple[str, float]]:
    """The controller's loop rates ``(field, ω)`` (rad/s or 1/s): what its sampling period
    must be short against (a joint PD's per joint, ``max(√(k_p/H_ii), k_d/(2 H_ii))``)."""
    rates = []
    if isinstance(block, schema.PayloadTrackingBlock):
        rates += [("controller.bandwidth", block.bandwidth),
                  ("controller.null_bandwidth", block.null_bandwidth)]
        if block.attitude_bandwidth is not None:
            rates.append(("controller.attitude_bandwidth", block.attitude_bandwidth))
    elif isinstance(block, schema.ResolvedRateBlock):
        rates += [("controller.gain", block.gain),
                  ("controller.velocity_gain", block.velocity_gain)]
    elif isinstance(block, schema.JointPDBlock):
        kp, kd, H = _joint_gains(block, system, state)
        omega = np.maximum(np.sqrt(kp / H), kd / (2.0 * H))
        worst = int(np.argmax(omega))
        rates.append((f"controller (joint {system.joint_names[worst]})", float(omega[worst])))
    keeper = base.station_keeping
    if keeper is not None:
        rates.append(("base.station_keeping.bandwidth", keeper.bandwidth))
        if keeper.attitude_bandwidth is not None:
            rates.append(("base.station_keeping.attitude_bandwidth", keeper.attitude_bandwidth))
    return rates


def station_keeper(block: schema.StationKeeping, system: cd.System,
                   state: cd.State) -> BaseStationKeeping:
    """Station keeping at the block's target pose (default: the initial base pose)."""
    position = state.base_position if block.position is None else np.array(block.position)
    quat = state.base_quaternion if block.rpy is None else \
        rotation_to_quat(rpy_to_rotation(np.array(block.rpy, float)))
    return BaseStationKeeping(system, position, quat, bandwidth=block.bandwidth,
                              attitude_bandwidth=block.attitude_bandwidth,
                              max_force=block.max_force, max_torque=block.max_torque)


def build_controller(block, base: schema.BaseBlock, system: cd.System, state: cd.State,
                     mode: str) -> Callable | None:
    """The controller of a scenario (None for ``type: none`` without station keeping)."""
    keeper = None if base.station_keeping is None else \
        station_keeper(base.station_keeping, system, state)
    if isinstance(block, schema.PayloadTrackingBlock):
        return _payload_tracking(block, system, state, keeper)
    if isinstance(block, schema.ResolvedRateBlock):
        return _resolved_rate(block, system, state, mode)
    arms = _joint_pd(block, system, state) if isinstance(block, schema.JointPDBlock) else None
    if keeper is None:
        return arms
    return WithStationKeeping(arms, keeper)


__all__ = ["WithStationKeeping", "build_controller", "loop_rates", "station_keeper",
           "waypoint_path"]
