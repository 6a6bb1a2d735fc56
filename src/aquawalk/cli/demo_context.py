"""What every step of ``aquawalk demo`` works on: the output folder, parameters, report, summary."""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import Any

from ..params import Params
from ..report import Report


@dataclasses.dataclass
class DemoContext:
    out_dir: Path
    params: Params
    report: Report
    summary: dict[str, Any]
    video: bool = True
    #: results later steps may reuse instead of running again (``"walk"``: the walk's
    #: :class:`~aquawalk.experiments.walk.WalkResult`, ``"recover"``: the recovery's
    #: :class:`~aquawalk.experiments.recover.RecoverResult`, both on the parameters' mount)
    runs: dict[str, Any] = dataclasses.field(default_factory=dict)
