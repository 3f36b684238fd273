"""Safe output: atomic files and folders, and no writing over what is not ours.

Readers see the old file (or folder) or the new one, never a part; a command that
writes an output folder first checks that the folder is absent, empty or one of its
own earlier outputs (:func:`check_output_dir`), so a mistyped ``--out`` never deletes
someone's files.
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


def _listing(path: Path, limit: int = 4) -> str:
    names = sorted(p.name for p in path.iterdir())
    shown = ", ".join(names[:limit])
    return shown + (f", ... ({len(names)} entries)" if len(names) > limit else "")


def check_output_dir(
    path: str | Path,
    markers: Iterable[str],
    allowed: Iterable[str] = (),
    force: bool = False,
    what: str = "output folder",
) -> Path:
    """Refuse an output folder that is not ours, before anything is written to it.

    ``path`` may be absent, an empty folder, a folder holding one of ``markers`` (a file
    this command writes, e.g. ``agent.json``: an earlier output of the same command), or
    a folder holding nothing but ``allowed`` entries (e.g. the logs of an interrupted
    training). Anything else (another file, a folder of other files) raises
    :class:`OutputNotOursError` naming it, unless ``force``. Returns ``path``.
    """
    path = Path(path)
    if force or not (path.exists() or path.is_symlink()):
        return path
    if not path.is_dir():
        raise OutputNotOursError(
            f"{what} {path} is a file, not a folder; choose another path or pass --force to "
            f"replace it"
        )
    entries = {p.name for p in path.iterdir()}
    if not entries or entries & set(markers) or entries <= set(allowed):
        return path
    raise OutputNotOursError(
        f"{what} {path} holds files this command did not write ({_listing(path)}); choose "
        f"an empty or new folder, or pass --force to replace its contents"
    )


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
    ``target`` (:func:`replace_dir`), on error it is deleted and ``target`` is untouched.
    A ``target`` that is a symbolic link stays one: the folder it points to is replaced."""
    target = Path(target).absolute()
    if target.is_symlink():
        target = Path(os.path.realpath(target))
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(dir=target.parent, prefix=f".{target.name}.tmp-"))
    try:
        os.chmod(tmp, 0o777 & ~_umask())  # mkdtemp makes it private; outputs are plain
        yield tmp
        replace_dir(tmp, target)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
