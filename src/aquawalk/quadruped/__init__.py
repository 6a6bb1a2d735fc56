"""The built-in quadruped twin (``[robot] model = "quadruped"``, docs/quadruped.md): its design
from the parameters (:mod:`.design`), its watered MuJoCo model (:mod:`.model`), its 3-D walking
controller (:mod:`.gait`, :mod:`.kinematics`, :mod:`.control`) and run (:mod:`.walk`), its
ceilings in a current (:mod:`.ceiling`); a user's four-legged MJCF watered (:mod:`.user`) and
walked (:mod:`.user_walk`)."""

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
