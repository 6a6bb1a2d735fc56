"""Parameters of the network bridge: the controller and the robot talking over UDP (docs/protocol.md)."""

from __future__ import annotations

from .base import Section, section, spec


@section
class BridgeParams(Section):
    """Watchdogs and retransmission of ``aquawalk control`` and ``aquawalk sim-robot``."""

    SECTION = "bridge"

    watchdog_s: float = spec(
        0.1,
        unit="s",
        doc="controller side: with no valid readings for this long it commands the safe state "
        "(and another robot may start a run)",
        low=0.005,
        high=10.0,
    )
    robot_watchdog_s: float = spec(
        0.1,
        unit="s",
        doc="robot side: with no valid command for this long it puts its valves in the safe state",
        low=0.005,
        high=10.0,
    )
    connect_timeout_s: float = spec(
        10.0,
        unit="s",
        doc="robot side: how long the first readings wait for a controller to answer",
        low=0.01,
        high=600.0,
    )
    retransmit_s: float = spec(
        0.02,
        unit="s",
        doc="lockstep: resend the readings when no command answered them for this long",
        low=0.001,
        high=1.0,
    )
