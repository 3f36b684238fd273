"""Safe output: atomic files and folders, and no writing over what is not ours.

Readers see the old file (or folder) or the new one, never a part; a command that
writes an output folder first checks that the folder is absent, empty or holds only
what the command itself writes there (:func:`check_output_dir`), so a mistyped
``--out`` never deletes someone's files.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import tempfile
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path

__all__ = [
    "OutputNotOursError",
    "atomic_path",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "replace_dir",
    "staged_dir",
]


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it is renamed onto ``path``
    (with the permissions a plain ``open`` would give), on error it is removed."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=path.suffix)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


class OutputNotOursError(ValueError):
    """An output path holds something this command did not write; ``--force`` replaces it."""


def check_output_dir(
    path: str | Path,
    ours: Iterable[str],
    force: bool = False,
    what: str = "output folder",
) -> Path:
    """Refuse an output folder that is not ours, before anything is written to it.

    ``path`` may be absent, an empty folder, or a folder whose every entry is one of
    ``ours``: the names this command writes there (``"records/"``, with a slash, is a
    folder; ``"summary.csv"`` a file), so an earlier output of the same command, or the
    logs of an interrupted training. Anything else (another file or folder, a link, a
    file where a folder belongs) raises :class:`OutputNotOursError` naming the first
    such entry, unless ``force``: one file of the right name beside someone's work does
    not make the folder ours. Returns ``path``.
    """
    path = Path(path)
    if force or not (path.exists() or path.is_symlink()):
        return path
    if not path.is_dir():
        raise OutputNotOursError(
            f"{what} {path} is a file, not a folder; choose another path or pass --force to "
            f"replace it"
        )
    files = {name for name in ours if not name.endswith("/")}
    folders = {name.rstrip("/") for name in ours if name.endswith("/")}
    for entry in sorted(path.iterdir()):
        mine = not entry.is_symlink() and (
            entry.name in folders if entry.is_dir() else entry.name in files)
        if not mine:
            kind = "folder" if entry.is_dir() and not entry.is_symlink() else "file"
            raise OutputNotOursError(
                f"{what} {path} holds {entry.name!r}, a {kind} this command did not write; "
                f"choose an empty or new folder, or pass --force to replace the folder "
                f"(everything in it is deleted)"
            )
    return path


def check_output_file(
    path: str | Path, is_ours: Callable[[Path], bool], force: bool = False,
    what: str = "output file",
) -> Path:
    """Refuse to overwrite ``path`` unless it is absent, ``is_ours(path)`` or ``force``;
    a folder is always refused (a file cannot replace it)."""
    path = Path(path)
    if path.is_dir():
        raise OutputNotOursError(f"{what} {path} is a folder; give a file path")
    if force or not path.exists() or is_ours(path):
        return path
    raise OutputNotOursError(
        f"{what} {path} exists and was not written by this command; choose another path or "
        f"pass --force to replace it"
    )


def replace_dir(new: str | Path, target: str | Path) -> Path:
    """Move the finished folder ``new`` onto ``target`` (a sibling), replacing what is
    there as a whole: a reader sees the old folder or the new one, never a mix.

    Under an exclusive ``flock`` of the parent folder (held for the two renames only),
    the old folder is renamed aside and ``new`` renamed into place; the old one is then
    deleted. Two runs into one output therefore never mix: the last to finish wins.
    """
    new, target = Path(new), Path(target)
    old = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.old-"))
    fd = os.open(target.parent, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        moved = False
        if target.exists() or target.is_symlink():
            os.replace(target, old / "previous")
            moved = True
        try:
            os.rename(new, target)
        except OSError:
            if moved:
                os.replace(old / "previous", target)  # put back what was there
            raise
    finally:
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)
        shutil.rmtree(old, ignore_errors=True)
    return target


@contextlib.contextmanager
def staged_dir(target: str | Path) -> Iterator[Path]:
    """Yield an empty temporary folder beside ``target``; on success it replaces
    ``target`` (:func:`replace_dir`), on error it is deleted and ``target`` is untouched."""
    target = Path(target).absolute()
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; outputs are plain
        yield tmp
        replace_dir(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
