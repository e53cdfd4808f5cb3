"""Controllers ``(t, state) -> (tau, base_wrench)`` and payload paths."""

from coopdyn.control.gains import second_order
from coopdyn.control.joint_pd import JointPD
from coopdyn.control.path import PosePath, minimum_jerk
from coopdyn.control.payload_tracking import PayloadTracking, radial_squeeze
from coopdyn.control.resolved_rate import ResolvedRate, damped_pseudo_inverse_apply
from coopdyn.control.station_keeping import BaseStationKeeping

__all__ = ["BaseStationKeeping", "JointPD", "PayloadTracking", "PosePath", "ResolvedRate",
           "damped_pseudo_inverse_apply", "minimum_jerk", "radial_squeeze", "second_order"]
