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
