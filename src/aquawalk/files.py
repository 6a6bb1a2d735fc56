"""Writing results: the one atomic writer of every output file.

Every output (CSV, Parquet, JSON, HTML, figures, videos, MJCF) is written to a temporary file in
the target's own folder and renamed over the target when it is complete, so an interrupted
write never leaves a partial file where a complete one is expected. The rules, in one place:

- the temporary name is unique (``.NAME.tmp-HOST-PID-RANDOM.SUFFIX``: several processes may write
  into one folder) and is removed when the write fails or is interrupted; temporaries left by a
  process that was killed (``kill -9``) are removed by the next write into that folder, once the
  process that made them is gone;
- the file's mode is what the user's umask gives (0644 under the usual umask 022), as for any
  file a program creates, not the 0600 of :func:`tempfile.mkstemp`;
- an error names the file that was asked for, never the temporary one.
"""

from __future__ import annotations

import contextlib
import errno
import json
import math
import os
import re
import secrets
import socket
import zlib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import ArrayLike

#: marks a temporary file of this module: ``.NAME.tmp-HOST-PID-RANDOM[.SUFFIX]``
_TMP_RE = re.compile(r"^\..+\.tmp-(?P<host>[0-9a-f]{8})-(?P<pid>\d+)-[0-9a-f]{8}(\.[^.]*)?$")

#: folders already cleaned of stale temporaries by this process
_cleaned: set[Path] = set()


def _host_tag() -> str:
    return f"{zlib.crc32(socket.gethostname().encode()):08x}"


def _pid_alive(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # alive, someone else's
        return True
    return True


def remove_stale_temporaries(folder: str | Path) -> list[Path]:
    """Remove the temporaries left in ``folder`` by writers of this host that no longer run.

    Returns the files removed. Temporaries of a running process, or of another host (a shared
    folder), are left alone.
    """
    d = Path(folder)
    host = _host_tag()
    removed: list[Path] = []
    try:
        entries = list(os.scandir(d))
    except OSError:
        return removed
    for entry in entries:
        m = _TMP_RE.match(entry.name)
        if m is None or m["host"] != host or _pid_alive(int(m["pid"])):
            continue
        with contextlib.suppress(OSError):
            os.unlink(entry.path)
            removed.append(Path(entry.path))
    return removed


def _temporary_name(target: Path) -> Path:
    tag = f"tmp-{_host_tag()}-{os.getpid()}-{secrets.token_hex(4)}"
    return target.with_name(f".{target.name}.{tag}{target.suffix}")


def _rename_error(err: OSError, target: Path, tmp: Path) -> OSError:
    """``err`` with the target's name in place of the temporary's."""
    text = (err.strerror or str(err)).replace(str(tmp), str(target))
    new = OSError(err.errno if err.errno is not None else errno.EIO, text, str(target))
    return new


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path`` for a writer that needs a file name; on success it
    becomes ``path``, on any error (or interruption) it is removed.

    The temporary exists (empty, with the umask's mode) when yielded, and ends in ``path``'s
    suffix, so that libraries that pick a format from the name (ffmpeg) pick the right one.
    """
    target = Path(path)
    if target.name in ("", ".", ".."):
        raise OSError(errno.EISDIR, "not a file name", str(target))
    folder = target.parent
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OSError(err.errno, f"cannot create the folder {folder} ({err.strerror})", str(target)) from err
    if folder.resolve() not in _cleaned:
        remove_stale_temporaries(folder)
        _cleaned.add(folder.resolve())
    tmp = _temporary_name(target)
    try:
        # 0o666 filtered by the umask, as open(path, "w") would give: not mkstemp's 0600
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666)
        os.close(fd)
    except OSError as err:
        raise _rename_error(err, target, tmp) from err
    try:
        yield tmp
        os.replace(tmp, target)
        record_output(target)
    except OSError as err:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        if err.filename in (str(tmp), tmp) or str(tmp) in str(err):
            raise _rename_error(err, target, tmp) from err
        raise
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


# ---- a run's outputs in its output folder (``--out``): the manifest
#: the list of the files a command wrote into its output folder (``--out``), one path relative to
#: the folder a line, appended as each file is complete: how a run's outputs are recognised, and
#: the only files ``--overwrite`` removes (with :data:`LEGACY_OUTPUTS`)
OUTPUTS_MANIFEST = ".aquawalk-outputs"
#: outputs recognised in a folder without a manifest (written before there was one)
LEGACY_OUTPUTS = ("summary.json", "log.csv", "log.parquet", "log.mcap")
_MANIFEST_HEADER = "# the files aquawalk wrote into this folder, one a line (--overwrite removes them)\n"

#: output folders of the command running in this process (resolved)
_output_folders: set[Path] = set()


def begin_outputs(folder: str | Path) -> Path:
    """From now on (until :func:`end_outputs`), every file written by :func:`atomic_path` (or
    given to :func:`record_output`) inside ``folder`` is listed in its :data:`OUTPUTS_MANIFEST`."""
    d = Path(folder).resolve()
    _output_folders.add(d)
    return d


def end_outputs() -> None:
    """Stop listing outputs (the command is done)."""
    _output_folders.clear()


def record_output(path: str | Path) -> None:
    """List the complete file ``path`` in the manifest of the output folder it is in (if any).

    The manifest is bookkeeping: a manifest that cannot be written (a full disk) never fails the
    output, which is complete; :data:`LEGACY_OUTPUTS` are recognised without it."""
    if not _output_folders:
        return
    target = Path(path).resolve()
    for folder in _output_folders:
        if target != folder and folder in target.parents:
            rel = target.relative_to(folder).as_posix()
            manifest = folder / OUTPUTS_MANIFEST
            with contextlib.suppress(OSError):
                new = not manifest.exists()
                with open(manifest, "a", encoding="utf-8") as fh:  # one short append a file
                    fh.write((_MANIFEST_HEADER if new else "") + rel + "\n")
            return


def _inside(folder: Path, rel: str) -> Path | None:
    """``folder / rel`` when ``rel`` is a plain relative path inside ``folder`` (no ``..``, not
    absolute, through no symbolic link); None otherwise (a manifest is never trusted further)."""
    parts = Path(rel).parts
    if not parts or Path(rel).is_absolute() or any(p in ("..", ".", "") for p in parts):
        return None
    cur = folder
    for part in parts[:-1]:
        cur = cur / part
        if cur.is_symlink() or not cur.is_dir():
            return None
    return folder / rel


def run_outputs(folder: str | Path) -> list[Path]:
    """The files of an earlier run in ``folder`` that exist: those its :data:`OUTPUTS_MANIFEST`
    lists, and :data:`LEGACY_OUTPUTS` (sorted; the manifest itself not included)."""
    d = Path(folder)
    found: set[Path] = set()
    try:
        lines = (d / OUTPUTS_MANIFEST).read_text(encoding="utf-8").splitlines()
    except (OSError, UnicodeDecodeError):
        lines = []
    for line in lines:
        if line and not line.startswith("#"):
            p = _inside(d, line)
            if p is not None and (p.is_file() or p.is_symlink()):
                found.add(p)
    found |= {d / n for n in LEGACY_OUTPUTS if (d / n).is_file()}
    return sorted(found)


def remove_run_outputs(folder: str | Path) -> list[Path]:
    """Remove the files of :func:`run_outputs` and the manifest, then the sub-folders that this
    left empty (never a file aquawalk did not list, never a folder that still holds one)."""
    d = Path(folder)
    removed: list[Path] = []
    for p in run_outputs(d):
        os.unlink(p)
        removed.append(p)
    with contextlib.suppress(FileNotFoundError):
        os.unlink(d / OUTPUTS_MANIFEST)
    for parent in sorted({p.parent for p in removed} - {d}, key=lambda q: -len(q.parts)):
        while parent != d:
            try:
                parent.rmdir()  # only an empty folder
            except OSError:
                break
            parent = parent.parent
    return removed


class LatchedFile:
    """A binary file for a library that writes through a file object and reports each failed
    write on its own (an MCAP writer logs every message after a failure as failed too): the
    first error is kept in :attr:`error` and every write after it is skipped, so that the
    library sees none; :meth:`check` (the owner's, once the library is done) raises it.

    ``name`` is the file's name in the error (:func:`atomic_path` puts the target's in place of
    the temporary's).
    """

    def __init__(self, fh: IO[bytes], name: str | Path) -> None:
        self.fh = fh
        self.name = str(name)
        self.error: OSError | None = None
        self._pos = 0
        self._size = 0

    def _guard(self, op: Callable[[], object]) -> None:
        if self.error is None:
            try:
                op()
            except OSError as err:
                self.error = err

    def write(self, data: bytes | bytearray) -> int:
        self._guard(lambda: self.fh.write(data))
        self._pos += len(data)
        self._size = max(self._size, self._pos)
        return len(data)

    def seek(self, offset: int, whence: int = os.SEEK_SET) -> int:
        base = {os.SEEK_SET: 0, os.SEEK_CUR: self._pos, os.SEEK_END: self._size}[whence]
        self._pos = base + offset
        self._guard(lambda: self.fh.seek(self._pos))
        return self._pos

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        self._guard(self.fh.flush)

    def check(self) -> None:
        """Flush, then raise the first error (naming :attr:`name`), if there was one."""
        self.flush()
        if self.error is not None:
            err = self.error
            raise OSError(
                err.errno if err.errno is not None else errno.EIO, err.strerror or str(err), self.name
            )


def write_with(path: str | Path, write: Callable[[IO[Any]], object], *, binary: bool = False) -> Path:
    """Write ``path`` atomically by calling ``write`` on an open file (text UTF-8, or ``binary``)."""
    target = Path(path)
    with atomic_path(target) as tmp:
        try:
            if binary:
                with open(tmp, "wb") as fb:
                    write(fb)
            else:
                with open(tmp, "w", encoding="utf-8", newline="") as ft:
                    write(ft)
        except OSError as err:
            raise _rename_error(err, target, tmp) from err
    return target


def write_text_atomic(path: str | Path, text: str) -> Path:
    """Write ``text`` to ``path`` (UTF-8) through a temporary file: never a partial file."""
    return write_with(path, lambda fh: fh.write(text))


def write_bytes_atomic(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file: never a partial file."""
    return write_with(path, lambda fh: fh.write(data), binary=True)


def write_figure(fig: Any, path: str | Path, *, dpi: float | None = None, **savefig: Any) -> Path:
    """Save the matplotlib ``fig`` to ``path`` atomically, in the format of ``path``'s suffix
    (``.png``, ``.svg``, ``.pdf``). The figure is not closed: it belongs to the caller."""
    target = Path(path)
    fmt = target.suffix.lstrip(".").lower() or "png"
    kwargs: dict[str, Any] = dict(savefig)
    if dpi is not None:
        kwargs["dpi"] = dpi
    return write_with(target, lambda fh: fig.savefig(fh, format=fmt, **kwargs), binary=True)


def write_frame_csv(path: str | Path, frame: Any, *, float_format: str | None = None) -> Path:
    """Write the pandas ``frame`` as CSV (no index) to ``path`` atomically."""
    return write_with(path, lambda fh: frame.to_csv(fh, index=False, float_format=float_format))


def write_frame_parquet(path: str | Path, frame: Any) -> Path:
    """Write the pandas ``frame`` as Parquet (no index) to ``path`` atomically."""
    return write_with(path, lambda fh: frame.to_parquet(fh, index=False), binary=True)


def jsonable(obj: Any) -> Any:
    """Plain JSON types; non-finite floats become null (JSON has no NaN)."""
    if isinstance(obj, dict):
        return {str(k): jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [jsonable(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return jsonable(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        x = float(obj)
        return x if math.isfinite(x) else None
    if isinstance(obj, Path):
        return str(obj)
    return obj


def dumps(obj: Any) -> str:
    return json.dumps(jsonable(obj), indent=2, allow_nan=False)


def write_json(path: str | Path, obj: Any) -> Path:
    return write_text_atomic(path, dumps(obj) + "\n")


def write_columns_csv(path: str | Path, names: Sequence[str], columns: Sequence[ArrayLike]) -> Path:
    """Write equal-length ``columns`` under the header ``names`` (``%.9g``) to ``path``.

    The one writer behind every ``to_csv`` of a result of named arrays.
    """
    data = np.column_stack([np.asarray(c, dtype=float) for c in columns])
    return write_with(
        path, lambda fh: np.savetxt(fh, data, delimiter=",", header=",".join(names), comments="", fmt="%.9g")
    )
