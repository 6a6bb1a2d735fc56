"""Build the API reference (HTML, with pdoc) from the package's docstrings.

Usage: ``python tools/apidocs.py [--out build/api]`` (``make docs``). The reference opens at
``OUT/aquawalk/api.html``, the flat API (:mod:`aquawalk.api`: ``walk``, ``recover``, ``sweep``);
every module of the package but the command line's has its page (``OUT/index.html`` lists them).
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
import warnings
from pathlib import Path

#: modules left out of the reference: the command line's (documented by ``--help``)
LEFT_OUT: tuple[str, ...] = ("aquawalk.cli", "aquawalk.__main__")


def modules() -> list[str]:
    """Every module of aquawalk documented, the flat API first."""
    import aquawalk

    names = ["aquawalk.api", "aquawalk"]
    for info in pkgutil.walk_packages(aquawalk.__path__, "aquawalk."):
        if not info.name.startswith(LEFT_OUT) and info.name not in names:
            names.append(info.name)
    return names


def build(out: Path) -> Path:
    """Write the reference into ``out``; returns the flat API's page."""
    import pdoc
    import pdoc.render

    pdoc.render.configure(docformat="google", show_source=False, search=True)
    with warnings.catch_warnings():
        warnings.simplefilter(
            "ignore"
        )  # pdoc's notes on names it cannot resolve stay out of the build's output
        for name in modules():
            importlib.import_module(name)
        pdoc.pdoc(*modules(), output_directory=out)
    return out / "aquawalk" / "api.html"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=Path("build/api"), help="folder of the HTML (default: %(default)s)"
    )
    args = parser.parse_args(argv)
    page = build(args.out)
    print(f"API reference in {args.out}/index.html; the flat API: {page}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
