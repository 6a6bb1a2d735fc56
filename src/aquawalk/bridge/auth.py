"""Authenticated datagrams: HMAC-SHA256 under a key both ends share (docs/protocol.md).

With a key, a datagram ends in the 32-byte HMAC-SHA256 tag (RFC 2104, :mod:`hmac`) of every byte
before it, in place of the CRC-32: only a holder of the key can make a datagram the other end
accepts. The key is the exact bytes of a file (``--key-file``), at least :data:`MIN_KEY_BYTES`
long, e.g. ``head -c 32 /dev/urandom > bridge.key``; give both ends the same file.
"""

from __future__ import annotations

import hashlib
import hmac
import os
import stat
from pathlib import Path

from ..errors import ParameterError

#: bytes of a tag (a whole HMAC-SHA256)
TAG_SIZE = 32
#: the shortest key accepted, bytes (128 bits)
MIN_KEY_BYTES = 16
#: the longest key file read, bytes
MAX_KEY_BYTES = 4096


def tag(key: bytes, body: bytes | memoryview) -> bytes:
    """The HMAC-SHA256 of ``body`` under ``key``."""
    return hmac.new(key, body, hashlib.sha256).digest()


def verify(key: bytes, body: bytes | memoryview, got: bytes | memoryview) -> bool:
    """True if ``got`` is the tag of ``body`` (compared in constant time)."""
    return hmac.compare_digest(tag(key, body), bytes(got))


def read_key(path: str | Path, flag: str = "--key-file") -> bytes:
    """The key held by the file ``path`` (its bytes as they are); a :class:`ParameterError` naming
    ``flag`` for a path that is not a regular file, or a key shorter or longer than allowed."""
    text = str(path)
    try:
        mode = os.stat(path).st_mode
    except OSError as err:
        raise ParameterError(flag, text, f"cannot read the key file ({err.strerror or err})") from err
    if not stat.S_ISREG(mode):
        raise ParameterError(flag, text, "must be a regular file holding the shared key")
    try:
        with open(path, "rb") as fh:
            key = fh.read(MAX_KEY_BYTES + 1)
    except OSError as err:
        raise ParameterError(flag, text, f"cannot read the key file ({err.strerror or err})") from err
    if not MIN_KEY_BYTES <= len(key) <= MAX_KEY_BYTES:
        size = f"{len(key)} bytes" if len(key) <= MAX_KEY_BYTES else f"more than {MAX_KEY_BYTES} bytes"
        raise ParameterError(
            flag, text, f"must hold a key of {MIN_KEY_BYTES} to {MAX_KEY_BYTES} bytes (it holds {size})"
        )
    return key


__all__ = ["MAX_KEY_BYTES", "MIN_KEY_BYTES", "TAG_SIZE", "read_key", "tag", "verify"]
