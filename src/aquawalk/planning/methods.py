"""The pattern generators' names, in a module of its own so that the command line can offer them
without importing the planners (SciPy)."""

from __future__ import annotations

#: ``--method``: the MPC of Eq 10-12, the MPC with the support constraints, Kajita's preview control
METHODS: tuple[str, ...] = ("mpc", "mpc-constrained", "preview")
