"""The water of a legged robot, computed inside MuJoCo's own step.

- :mod:`aquawalk.water.law`: the water's wrench on each body (Eq 4 with the Morison term, drag
  per body axis or across a cylinder, rotational damping, the buoyancy's moment) and the current;
- :mod:`aquawalk.water.mjcf`: how a model carries its water (``<custom>`` fields, ``userdata``);
- :mod:`aquawalk.water.callback`: MuJoCo's passive-force callback that applies it.

To step a watered model (``aquawalk model --out DIR``, then ``DIR/scene.xml``) with plain MuJoCo::

    import aquawalk.water, mujoco
    m = mujoco.MjModel.from_xml_path("scene.xml")
    d = mujoco.MjData(m)
    aquawalk.water.attach(m, d)  # installs the callback once per process; True: m has water
    mujoco.mj_step(m, d)        # buoyancy, added mass, drag, Morison and the current included
    aquawalk.water.raise_pending()  # a Ctrl-C that landed inside the water's callback
"""

from __future__ import annotations

from .callback import (
    attach,
    attached,
    body_wrenches,
    detach,
    install,
    installed,
    model_water,
    raise_pending,
    water_state,
)
from .mjcf import WaterModel, read_water, water_elements

__all__ = [
    "WaterModel",
    "attach",
    "attached",
    "body_wrenches",
    "detach",
    "install",
    "installed",
    "model_water",
    "raise_pending",
    "read_water",
    "water_elements",
    "water_state",
]
