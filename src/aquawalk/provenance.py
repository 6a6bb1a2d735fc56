"""Where a result comes from: aquawalk's version, the git commit, the date, the parameters, the seed.

Written into ``summary.json`` files, the report page and the MCAP logs' metadata, so that a
result can be traced to the code and the inputs that made it.
"""

from __future__ import annotations

import datetime
import hashlib
import importlib.metadata
import platform
import subprocess
from pathlib import Path
from typing import Any

from .params import Params


def params_digest(params: Params) -> str:
    """The first 12 hex digits of the SHA-256 of the parameters' TOML (equal parameters, equal digest)."""
    return hashlib.sha256(params.to_toml().encode("utf-8")).hexdigest()[:12]


def git_commit() -> str | None:
    """The commit of the source tree aquawalk is imported from (``+dirty`` if modified), or None
    when that tree is not a git checkout (an installed wheel) or git is not there."""
    here = Path(__file__).resolve().parent
    try:
        top = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "--show-toplevel"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
        if top.returncode != 0 or not (Path(top.stdout.strip()) / "src" / "aquawalk").is_dir():
            return None
        rev = subprocess.run(
            ["git", "-C", str(here), "describe", "--always", "--dirty=+dirty", "--abbrev=12"],
            capture_output=True,
            text=True,
            timeout=5,
            check=False,
        )
    except (OSError, subprocess.SubprocessError):
        return None
    return (rev.stdout.strip() or None) if rev.returncode == 0 else None


def provenance(params: Params, params_file: str | None = None, seed: int | None = None) -> dict[str, Any]:
    """The facts that identify a run; JSON-ready."""
    import mujoco
    import numpy as np

    return {
        "aquawalk_version": importlib.metadata.version("aquawalk"),
        "git_commit": git_commit(),
        "date_utc": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "params_file": params_file,
        "params_digest": params_digest(params),
        "seed": seed,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "mujoco": mujoco.__version__,
    }


__all__ = ["git_commit", "params_digest", "provenance"]
