"""The MuJoCo twin of the planar hydraulic biped in water (paper Section 2.5)."""

from __future__ import annotations

from ..interface import Readings
from .current import CurrentField
from .log import LOG_COLUMNS, SimLog
from .model import JOINT_NAMES, compile_model, robot_xml, scene_xml, write_model
from .simulator import STATE_KEYS, Simulator
from .truth import Truth

__all__ = [
    "JOINT_NAMES",
    "LOG_COLUMNS",
    "STATE_KEYS",
    "CurrentField",
    "Readings",
    "SimLog",
    "Simulator",
    "Truth",
    "compile_model",
    "robot_xml",
    "scene_xml",
    "write_model",
]
