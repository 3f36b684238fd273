"""Safe output: atomic files and folders, and no writing over what is not ours; bounded
input from zip archives.

Readers see the old file (or folder) or the new one, never a part; a command that
writes an output folder first checks that the folder is absent, empty or holds only
what the command itself writes there (:func:`check_output_dir`), so a mistyped
``--out`` never deletes someone's files. An error raised while writing names the path
the caller gave, not the temporary one beside it. A zip (``.npz``, a PPO ``model.zip``)
is read only after the sizes its members inflate to are checked
(:func:`zip_size_problem`, :func:`read_npz`).
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import shutil
import tempfile
import zipfile
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "OutputNotOursError",
    "atomic_path",
    "atomic_write_text",
    "check_output_dir",
    "check_output_file",
    "read_npz",
    "replace_dir",
    "staged_dir",
    "zip_size_problem",
]


def _name_user_path(err: BaseException, tmp: Path, path: Path) -> None:
    """Rewrite, in place, the temporary path ``tmp`` to ``path`` in an error escaping a
    write: its ``filename``/``filename2`` (an ``OSError``) and its string arguments."""
    old, new = str(tmp), str(path)
    if isinstance(err, OSError):
        for attr in ("filename", "filename2"):
            value = getattr(err, attr, None)
            if isinstance(value, str) and old in value:
                setattr(err, attr, value.replace(old, new))
    if any(isinstance(a, str) and old in a for a in err.args):
        err.args = tuple(a.replace(old, new) if isinstance(a, str) else a for a in err.args)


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
    except Exception as err:
        _name_user_path(err, tmp_path, path)
        raise
    finally:
        tmp_path.unlink(missing_ok=True)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file atomically (UTF-8)."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


class OutputNotOursError(ValueError):
    """An output path holds something this command did not write; ``--force`` replaces it."""


def _kind(path: Path) -> str:
    """What ``path`` (which exists or is a link) is, for a message."""
    if path.is_symlink() and not path.exists():
        return f"a dangling symbolic link (to {os.readlink(path)}, which does not exist)"
    return "a file" if path.is_file() else "neither a file nor a folder"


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
            f"{what} {path} is {_kind(path)}, not a folder; choose another path or pass "
            f"--force to replace it"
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
    if not force and path.is_symlink() and not path.exists():
        raise OutputNotOursError(f"{what} {path} is {_kind(path)}; choose another path or "
                                 f"pass --force to replace the link")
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
    except Exception as err:
        _name_user_path(err, tmp, target)
        raise
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _size_text(n: int) -> str:
    return f"{n / 2**20:.1f} MiB" if n >= 2**20 else f"{n} bytes"


def zip_size_problem(archive: zipfile.ZipFile, limits: Mapping[str, int],
                     default: int) -> str | None:
    """Why ``archive`` is too large to read, from its directory alone (nothing is
    inflated), or None: a member that inflates to more than ``limits[name]`` bytes
    (``default`` for a name not in ``limits``), or members that inflate to more than
    ``sum(limits) + default`` together. A member that inflates to more than its header
    says fails its CRC check when read, so the header's size bounds what is read."""
    total = 0
    budget = sum(limits.values()) + default
    for info in archive.infolist():
        limit = limits.get(info.filename, default)
        if info.file_size > limit:
            return (f"its member {info.filename} inflates to {_size_text(info.file_size)}, "
                    f"more than the {_size_text(limit)} this reader accepts")
        total += info.file_size
        if total > budget:
            return (f"its members inflate to more than {_size_text(budget)} together "
                    f"({len(archive.infolist())} members)")
    return None


def read_npz(path: str | Path, keys: Iterable[str], max_bytes: int,
             what: str = "file") -> dict[str, Any]:
    """The arrays ``keys`` of the ``.npz`` file ``path``, read without unpickling, after
    checking that each of them inflates to at most ``max_bytes`` (any other member to at
    most 1 MiB). A file that is not a zip archive, one too large
    (:func:`zip_size_problem`), one without a key or one holding anything but plain
    arrays raises ``ValueError`` naming ``what`` and ``path``; a missing file raises
    ``FileNotFoundError``."""
    path = Path(path)
    keys = tuple(keys)
    if not path.is_file():
        raise FileNotFoundError(f"{what} not found: {path}")
    try:
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
            problem = zip_size_problem(archive, {f"{k}.npy": max_bytes for k in keys}, 2**20)
    except (zipfile.BadZipFile, OSError, EOFError) as err:
        raise ValueError(f"{what} {path}: not an .npz file (not a readable zip archive: "
                         f"{err})") from None
    if problem is not None:
        raise ValueError(f"{what} {path}: refused: {problem}")
    missing = [k for k in keys if f"{k}.npy" not in names]
    if missing:
        found = sorted(n.removesuffix(".npy") for n in names)
        raise ValueError(f"{what} {path}: has no array {', '.join(map(repr, missing))} "
                         f"(it holds {found[:8]}{' ...' if len(found) > 8 else ''})")
    try:
        with np.load(path, allow_pickle=False) as data:
            return {k: data[k] for k in keys}
    except ValueError as err:
        if "pickle" in str(err):
            raise ValueError(f"{what} {path}: holds an object array, not plain numbers; "
                             f"refused (nothing in it is unpickled)") from None
        raise ValueError(f"{what} {path}: not readable as arrays ({err})") from None
    except (OSError, EOFError, zipfile.BadZipFile) as err:
        raise ValueError(f"{what} {path}: not readable as arrays ({err})") from None
