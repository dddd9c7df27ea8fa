"""Atomic writes of the file edge: write to a temporary file in the target folder, then
rename it over the target, so that no file is ever left half-written (one file:
:func:`atomic_open` / :func:`atomic_write_text`; several all-or-nothing: :func:`atomic_files`).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, TypeVar

from wirecal._errors import FileFormatError, WirecalError

# bound, not constrained: a mapping keyed by ``str | PathLike`` (mixed keys) is accepted too
_PathT = TypeVar("_PathT", bound=str | os.PathLike[str])


def _folder_of(target: Path) -> Path:
    folder = target.parent if str(target.parent) else Path(".")
    if not folder.is_dir():
        raise FileFormatError(f"{target}: folder {folder} does not exist")
    if target.is_dir():
        raise FileFormatError(f"{target}: is a folder; expected a file name")
    return folder


def _cannot_write(target: Path, exc: OSError) -> FileFormatError:
    """A write error that names the target, never the temporary file."""
    return FileFormatError(f"{target}: cannot write ({exc.strerror or type(exc).__name__})")


def _default_permissions(tmp: str) -> None:
    # mkstemp creates 0600; give the file the permissions a plain open() would
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)


def _unlink_quietly(path: str | os.PathLike[str]) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


@contextmanager
def _signals_deferred() -> Iterator[None]:
    """SIGINT and SIGTERM wait until the block is done (the renames of a transaction)."""
    import signal
    import threading

    blockable = hasattr(signal, "pthread_sigmask") and (
        threading.current_thread() is threading.main_thread()
    )
    if not blockable:
        yield
        return
    mask = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, mask)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextmanager
def atomic_open(path: str | os.PathLike[str], mode: str = "w", **kwargs: Any) -> Iterator[IO]:
    """Open a temporary file next to ``path``; rename it over ``path`` only on success.

    Nothing is left half-written: an exception inside the block (also KeyboardInterrupt or
    the SystemExit of a signal handler) removes the temporary file. Write errors name
    ``path``, not the temporary file.
    """
    target = Path(path)
    folder = _folder_of(target)
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=folder)
    except OSError as exc:
        raise _cannot_write(target, exc) from None
    try:
        with os.fdopen(fd, mode, **kwargs) as fh:
            yield fh
        _default_permissions(tmp)
        os.replace(tmp, target)
    except OSError as exc:
        _unlink_quietly(tmp)
        raise _cannot_write(target, exc) from None
    except BaseException:
        _unlink_quietly(tmp)
        raise


def atomic_write_text(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` atomically (UTF-8)."""
    with atomic_open(path, "w", encoding="utf-8", newline="") as fh:
        fh.write(text)


def atomic_write(path: str | os.PathLike[str], writer: Callable[[IO], None], **kw: Any) -> None:
    """Call ``writer(fh)`` on a temporary file and rename it over ``path`` on success."""
    with atomic_open(path, **kw) as fh:
        writer(fh)


class _Stage:
    """The temporary paths of one :func:`atomic_files` transaction."""

    def __init__(self) -> None:
        self.files: list[tuple[str, Path]] = []  # (temporary, target)

    def __call__(self, path: str | os.PathLike[str]) -> Path:
        target = Path(path)
        key = os.path.abspath(target)
        if any(os.path.abspath(t) == key for _, t in self.files):
            raise FileFormatError(f"{target}: given twice as an output file")
        folder = _folder_of(target)
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".part", dir=folder)
        except OSError as exc:
            raise _cannot_write(target, exc) from None
        os.close(fd)
        self.files.append((tmp, target))
        return Path(tmp)

    def named_target(self, message: str) -> str:
        for tmp, target in self.files:
            message = message.replace(tmp, str(target))
        return message


@contextmanager
def atomic_files() -> Iterator[Callable[[str | os.PathLike[str]], Path]]:
    """All-or-nothing writing of several files.

    The block receives ``stage(target) -> temporary path``; write each file to its
    temporary path (with any writer that takes a path). When the block ends without an
    exception every temporary file is renamed over its target (SIGINT and SIGTERM deferred
    meanwhile); on any exception, KeyboardInterrupt and SystemExit included, every temporary
    file is removed and no target is touched. Errors name the targets, not the temporary
    files.

    >>> with atomic_files() as stage:           # doctest: +SKIP
    ...     write_measurements(stage("data.csv"), ds)
    ...     save_robot(truth, stage("truth.yaml"))
    """
    stage = _Stage()
    try:
        try:
            yield stage
        except WirecalError as exc:
            text = stage.named_target(str(exc))
            if text == str(exc):
                raise
            raise type(exc)(text) from None
        except OSError as exc:
            target = next((t for tmp, t in stage.files if tmp in str(exc)), None)
            if target is None:
                raise
            raise _cannot_write(target, exc) from None
        with _signals_deferred():
            for k, (tmp, target) in enumerate(stage.files):
                try:
                    _default_permissions(tmp)
                    os.replace(tmp, target)
                except OSError as exc:
                    # earlier targets are already in place; say which
                    done = ", ".join(str(t) for _, t in stage.files[:k])
                    raise FileFormatError(
                        f"{target}: cannot write ({exc.strerror or type(exc).__name__})"
                        + (f"; already written: {done}" if done else "")
                    ) from None
                stage.files[k] = ("", target)
    finally:
        for tmp, _ in stage.files:
            if tmp:
                _unlink_quietly(tmp)


def atomic_write_many(files: Mapping[_PathT, str | bytes]) -> None:
    """Write several files all-or-nothing: ``{path: text or bytes}`` (text as UTF-8).

    Every temporary file is written first, then all are renamed; on a failure none of the
    targets is touched and the temporary files are removed (see :func:`atomic_files`).
    """
    with atomic_files() as stage:
        for path, content in files.items():
            tmp = stage(path)
            if isinstance(content, bytes):
                tmp.write_bytes(content)
            elif isinstance(content, str):
                with open(tmp, "w", encoding="utf-8", newline="") as fh:
                    fh.write(content)
            else:
                raise FileFormatError(
                    f"{path}: expected text or bytes to write, got {type(content).__name__}"
                )
