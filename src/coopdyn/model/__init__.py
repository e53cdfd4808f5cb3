"""System model: description (frozen dataclasses and file schema), front ends, compiled Model."""

from coopdyn.model.compiled import PRISMATIC, REVOLUTE, Model
from coopdyn.model.compile import compile_model
from coopdyn.model.description import (
    DH, Arm, Base, Description, Grasp, Inertia, Limits, Link, Payload, Pose, UrdfArm,
)
from coopdyn.model.errors import ModelError
from coopdyn.model.system import System, load_system

__all__ = ["DH", "PRISMATIC", "REVOLUTE", "Arm", "Base", "Description", "Grasp", "Inertia",
           "Limits", "Link", "Model", "ModelError", "Payload", "Pose", "System", "UrdfArm",
           "compile_model", "load_system"]
