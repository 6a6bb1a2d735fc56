"""``aquawalk model``: write the MuJoCo model (menagerie layout) generated from the parameters."""

from __future__ import annotations

import argparse

from ..sim.model import compile_model, write_model
from .common import add_mount_argument, add_params_argument, ensure_out_dir, params_from_args


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "model", help="write DIR/robot.xml and DIR/scene.xml (open scene.xml in MuJoCo's viewer)"
    )
    add_params_argument(p)
    add_mount_argument(p)
    p.add_argument("--out", metavar="DIR", required=True, help="folder to write robot.xml and scene.xml into")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    compile_model(params)  # fail before writing anything if MuJoCo rejects the model
    robot, scene = write_model(params, ensure_out_dir(args.out))
    print(robot)
    print(scene)
    return 0
