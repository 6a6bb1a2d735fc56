"""``aquawalk model``: write the watered MuJoCo model (menagerie layout); ``aquawalk view``: open it in
MuJoCo's interactive viewer with the water on."""

from __future__ import annotations

import argparse
from typing import Any

from ..params import Params
from .common import (
    add_mount_argument,
    add_overwrite_argument,
    add_params_argument,
    add_robot_argument,
    ensure_out_dir,
    params_from_args,
    robot_file,
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    register_view(sub)
    p = sub.add_parser(
        "model",
        help="write DIR/robot.xml and DIR/scene.xml, the water in them (step scene.xml with MuJoCo after "
        "aquawalk.water.attach; see docs/simulation.md)",
    )
    add_params_argument(p)
    add_mount_argument(p)
    add_robot_argument(p, allow_file=True)
    p.add_argument("--out", metavar="DIR", required=True, help="folder to write robot.xml and scene.xml into")
    add_overwrite_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    path = robot_file(args)
    if path is not None:
        from ..quadruped import user

        user.watered_xml(path, params)  # fail before creating --out if the model is bad
        print(user.write_model(path, params, ensure_out_dir(args.out, overwrite=args.overwrite)))
        return 0
    if params.robot.model == "quadruped":
        from ..quadruped import model as builder
    else:
        from ..sim import model as builder  # type: ignore[no-redef]
    builder.compile_model(params)  # fail before writing anything if MuJoCo rejects the model
    robot, scene = builder.write_model(params, ensure_out_dir(args.out, overwrite=args.overwrite))
    print(robot)
    print(scene)
    return 0


def register_view(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "view",
        help="open MuJoCo's interactive viewer on the twin with its water (buoyancy, drag, the current)",
    )
    add_params_argument(p)
    add_mount_argument(p)
    add_robot_argument(p)
    p.set_defaults(func=run_view)


def run_view(args: argparse.Namespace) -> int:
    import os
    import sys

    from ..errors import ParameterError

    params = params_from_args(args)
    if sys.platform.startswith("linux") and not (
        os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    ):
        raise ParameterError("DISPLAY", "", "must name a display: the viewer opens a window (none here)")
    model, data = viewer_model(params)
    import mujoco.viewer

    mujoco.viewer.launch(model, data)
    return 0


def viewer_model(params: Params) -> tuple[Any, Any]:
    """The twin's scene and a simulation of it standing (the ``standing`` keyframe, the spools at
    the holding command), its water attached (:func:`aquawalk.water.attach`): what ``aquawalk
    view`` opens."""
    import mujoco

    from .. import water

    if params.robot.model == "quadruped":
        from ..quadruped.model import compile_model as quadruped_model

        model = quadruped_model(params)
        data = mujoco.MjData(model)
        mujoco.mj_resetDataKeyframe(model, data, 0)
        water.attach(model, data)
        mujoco.mj_forward(model, data)
        return model, data
    from ..sim.model import compile_model

    model = compile_model(params)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "standing"))
    from ..sim.simulator import Simulator

    hold = Simulator(params, n_steps=1, log_every=0).holding_command()
    data.act[: hold.size] = hold
    data.ctrl[: hold.size] = hold
    water.attach(model, data)
    mujoco.mj_forward(model, data)
    return model, data
