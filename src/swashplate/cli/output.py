"""Output folders the commands write into: checked before any work, written through a staging folder, and never
a file touched that the command did not write.

:func:`staged_out` checks ``--out`` (not a file, no file among its parents, writable: probed by creating the
staging folder, a hidden sibling, on the same file system), hands the staging folder to the command, and on
success moves only the command's own files into ``--out`` (creating it, and sub-folders, as needed; a file of the
same name is replaced, nothing else is removed). On an error or an interruption the staging folder is removed and
``--out`` is as it was.
"""

from __future__ import annotations

import errno
import os
import shutil
import signal
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from ..errors import ConfigError

__all__ = ["check_out_dir", "staged_out", "STAGING", "check_out_file"]

#: Staging folders alive in this process (removed by the interruption handler if it has to exit hard).
STAGING: set[Path] = set()


def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists():
        if p.parent == p:
            break
        p = p.parent
    return p


def check_out_dir(out: Path, flag: str = "--out") -> Path:
    """The absolute ``--out`` folder, or a one-line error when it is a file or cannot be a folder."""
    out = Path(os.path.abspath(os.fspath(out)))
    if out.exists() and not out.is_dir():
        raise ConfigError(f"{flag} {out}: exists and is a file; give a folder (the results are written into it)")
    base = _nearest_existing(out)
    if not base.is_dir():
        raise ConfigError(f"{flag} {out}: {base} is a file, so the folder cannot be created; choose another path")
    tmp = _staging(out, flag)  # probe: the folder the results will be staged in can be made
    os.rmdir(tmp)
    STAGING.discard(tmp)
    return out


def check_out_file(path: Path, flag: str = "--out") -> Path:
    """An output *file* path: not an existing folder, its folder creatable (no file among the parents)."""
    path = Path(os.path.abspath(os.fspath(path)))
    if path.is_dir():
        raise ConfigError(f"{flag} {path}: is a folder; give a file name (e.g. {path / 'data.csv'})")
    base = _nearest_existing(path.parent)
    if not base.is_dir():
        raise ConfigError(f"{flag} {path}: {base} is a file, so the folder cannot be created; choose another path")
    _probe(base, path, flag)
    return path


def _probe(base: Path, out: Path, flag: str) -> None:
    tmp = _make_staging(base, out, flag)
    os.rmdir(tmp)
    STAGING.discard(tmp)


def _make_staging(base: Path, out: Path, flag: str) -> Path:
    try:
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name or 'out'}.swashplate-", dir=base))
    except OSError as exc:
        raise ConfigError(f"{flag} {out}: cannot write into {base} ({exc.strerror or exc}); choose a writable "
                          "folder") from None
    STAGING.add(tmp)
    return tmp


def _staging(out: Path, flag: str) -> Path:
    """A fresh staging folder: a hidden sibling of --out (or inside it when only --out itself is writable)."""
    base = out.parent if out.exists() else _nearest_existing(out)
    try:
        return _make_staging(base, out, flag)
    except ConfigError:
        if not out.exists():
            raise
        return _make_staging(out, out, flag)


def _move_in(tmp: Path, out: Path, flag: str) -> None:
    """Move every file of ``tmp`` to the same relative place under ``out`` (signals held off meanwhile)."""
    blocked = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, blocked)
    try:
        for src in sorted(tmp.rglob("*")):
            if src.is_dir():
                continue
            dst = out / src.relative_to(tmp)
            if dst.is_dir():
                raise ConfigError(f"{flag} {out}: {dst} is a folder where the command writes a file; move it away")
            dst.parent.mkdir(parents=True, exist_ok=True)
            try:
                os.replace(src, dst)
            except OSError as exc:
                if exc.errno != errno.EXDEV:
                    raise
                shutil.move(src, dst)  # the staging folder sits on another file system
    except OSError as exc:
        raise ConfigError(f"{flag} {out}: cannot write ({exc.strerror or exc}); choose a writable folder") from None
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def staged_out(out: Path, flag: str = "--out") -> Iterator[Path]:
    """Check ``out`` now, yield a staging folder to write into, then move its files into ``out``."""
    out = check_out_dir(out, flag)
    tmp = _staging(out, flag)
    try:
        yield tmp
        _move_in(tmp, out, flag)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        STAGING.discard(tmp)
