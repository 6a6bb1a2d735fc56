"""The built-in quadruped twin (``[robot] model = "quadruped"``, docs/quadruped.md): its design
from the parameters (:mod:`.design`) and its watered MuJoCo model (:mod:`.model`). A model only:
the 3-D walking controller is not built yet."""

from __future__ import annotations

from .design import LEGS, summary
from .model import compile_model, joint_names, robot_xml, scene_xml, water_bodies, write_model

__all__ = [
    "LEGS",
    "compile_model",
    "joint_names",
    "robot_xml",
    "scene_xml",
    "summary",
    "water_bodies",
    "write_model",
]
