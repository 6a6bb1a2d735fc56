"""The network bridge: the controller/plant seam over UDP (docs/protocol.md).

:mod:`~aquawalk.bridge.protocol` defines the datagrams (generated from the seam's layout tables
in :mod:`aquawalk.interface`), :mod:`~aquawalk.bridge.auth` their authentication with a shared
key, :mod:`~aquawalk.bridge.link` the two ends of a link (the client library),
:mod:`~aquawalk.bridge.peer` what an end accepts from its peer (its address, its sequence, its
time), :mod:`~aquawalk.bridge.transport` the UDP endpoints and the fault injection. This
package imports :mod:`aquawalk.interface` and neither the controller nor the simulator; the
processes built on it (``aquawalk control``, ``aquawalk sim-robot``) live in :mod:`aquawalk.hil`.
"""

from __future__ import annotations

from .auth import read_key
from .link import ControllerLink, Link, RobotLink
from .protocol import (
    COMMAND_MESSAGE,
    MAGIC,
    PROTOCOL_VERSION,
    READINGS_MESSAGE,
    REJECT_REASONS,
    Codec,
    CommandStatus,
    Kind,
    Message,
    ReadingsStatus,
    RejectCounts,
    Rejected,
    sequence_step,
)
from .transport import Faults, FaultyEndpoint, UdpEndpoint, parse_address

__all__ = [
    "COMMAND_MESSAGE",
    "MAGIC",
    "PROTOCOL_VERSION",
    "READINGS_MESSAGE",
    "REJECT_REASONS",
    "Codec",
    "CommandStatus",
    "ControllerLink",
    "Faults",
    "FaultyEndpoint",
    "Kind",
    "Link",
    "Message",
    "ReadingsStatus",
    "RejectCounts",
    "Rejected",
    "RobotLink",
    "UdpEndpoint",
    "parse_address",
    "read_key",
    "sequence_step",
]
