"""Output folders of the ``ffct`` subcommands: locked, committed in one step, cleaned safely.

One folder (``--out``) may hold the runs of several commands and files of your own.
What a run does there:

Lock
    ``--out/.ffct.lock`` is locked (``fcntl.flock``) for the whole run, from before the
    command computes anything (:func:`claim`, called by :func:`ffct.cli.main`): a
    second run into the folder refuses at once with
    :class:`~ffct.errors.OutputFolderBusyError`. The kernel releases the lock when the
    process ends, however it ends, so a killed run never blocks the next one.
Staging
    Files are written into ``--out/.ffct-staging-<command>-<pid>-*/``.
Commit
    When every file is complete, the new folder is assembled beside ``--out``
    (``.<name>.ffct-commit-<pid>-*``) from hard links: every entry of ``--out`` that
    the run does not replace, the staged files, and the new manifest. One
    ``renameat2(RENAME_EXCHANGE)`` then swaps the two folders, so what ``--out``
    holds changes in a single step: a kill at any moment (SIGKILL included) leaves
    the previous run or the new one, never a mix. ``--out`` stays a plain folder of
    plain files (``--out/metrics.json``...). The previous folder, now beside it, is
    taken apart (see Cleaning). Where the swap cannot be done -- not Linux, a file
    system without ``RENAME_EXCHANGE`` (NFS), ``--out`` a mount point or owned by
    another user, its parent not writable, hard links refused, more than
    :data:`MAX_CARRIED` entries to carry over, or the current folder inside
    ``--out`` (a shell there would be left in the replaced folder) -- the staged
    files are moved into place one by one (``os.replace``, atomic per file, Ctrl-C
    held until the last), which a SIGKILL between two renames can leave mixed.
Manifest
    ``.ffct-<command>.json``: the run's files with their SHA-256, the command line
    and every argument.
Cleaning
    A file is removed only when the previous run of the command wrote it: a regular
    file inside ``--out``, reached through no symbolic link, whose SHA-256 is the
    manifest's. Everything else -- your files, files you edited, symbolic links (never
    followed), whatever a crafted manifest names -- is kept. The staging folders and
    commit folders of a killed run are removed by the next run into the folder (it
    holds the lock, so no run is using them); a commit folder entry by entry, by the
    same rule (an entry also linked from ``--out`` goes: its data stays there), and
    whatever no rule covers is kept, with a warning.

An interrupted or failed run therefore leaves the previous run's files as they were.
"""

from __future__ import annotations

import contextlib
import ctypes
import errno
import fcntl
import hashlib
import json
import os
import re
import shutil
import signal
import stat
import sys
import tempfile
import threading
import time
import warnings
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from types import TracebackType
from typing import Any

from ffct.errors import FfctWarning, OutputFolderBusyError, OutputFolderError

#: The lock file inside an output folder (kept: removing it would race other runs).
LOCK_NAME = ".ffct.lock"
#: Most entries of other programs that a commit carries over by hard links; a folder
#: holding more is committed in place.
MAX_CARRIED = 10_000

_STAGING = ".ffct-staging-"
_COMMIT = ".ffct-commit-"
_MANIFEST = re.compile(r"\.ffct-[A-Za-z0-9_-]+\.json")
_MANIFEST_TMP = re.compile(r"\.\.ffct-[A-Za-z0-9_-]+\.json\..*\.tmp")
_MAX_MANIFEST_BYTES = 16 << 20
_RENAME_EXCHANGE = 2
_AT_FDCWD = -100
# errors of renameat2/link/mkdtemp that mean "this folder cannot be swapped": commit in place
_NO_SWAP_ERRNOS = frozenset(getattr(errno, name) for name in (
    "EINVAL", "ENOSYS", "EXDEV", "EBUSY", "EPERM", "EACCES", "EROFS", "ENOTSUP",
    "EOPNOTSUPP", "EMLINK", "ENAMETOOLONG") if hasattr(errno, name))


def manifest_path(out: Path, command: str) -> Path:
    """Where the manifest of the last ``command`` run into ``out`` is kept."""
    return Path(out) / f".ffct-{command}.json"


# ------------------------------------------------------------------------- lock
@dataclass
class _Claim:
    out: Path
    real: Path
    fd: int
    created: list[Path]
    committed: bool = False


_CLAIMS: dict[str, _Claim] = {}  # the folders this process holds, by real path


@contextlib.contextmanager
def claim(out: Path, command: str) -> Iterator[Path]:
    """Hold ``out`` (created if needed) for the block: no other ffct run may write there.

    Re-entrant within a process. A folder created here that no run committed to is
    removed again on exit (a failed first run leaves no folder behind).

    Yields:
        The real path of ``out`` (symbolic links resolved).

    Raises:
        OutputFolderBusyError: Another process holds the folder.
        OutputFolderError: The lock file is a symbolic link or not a file.
    """
    out = Path(out)
    created = _make_folders(out)
    real = Path(os.path.realpath(out))
    if str(real) in _CLAIMS:
        yield real
        return
    try:
        fd = os.open(real / LOCK_NAME, os.O_RDWR | os.O_CREAT | os.O_CLOEXEC | os.O_NOFOLLOW,
                     0o666)
    except OSError as exc:
        _remove_created(created, real, lock=False)
        if exc.errno == errno.ELOOP:
            raise OutputFolderError(str(out), f"'{LOCK_NAME}' in it is a symbolic link; "
                                    "remove it") from None
        raise
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            raise OutputFolderError(str(out), f"'{LOCK_NAME}' in it is not a regular file; "
                                    "remove it")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise OutputFolderBusyError(str(out), _holder(fd)) from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} ffct {command}\n".encode())
    except BaseException:
        os.close(fd)
        _remove_created(created, real, lock=False)
        raise
    state = _Claim(out, real, fd, created)
    _CLAIMS[str(real)] = state
    try:
        yield real
    finally:
        del _CLAIMS[str(real)]
        if not state.committed:
            _remove_created(created, real, lock=True)
        os.close(fd)  # releases the lock


def _holder(fd: int) -> str:
    """What the lock file says about the process that holds it (``"pid N, ffct CMD"``)."""
    with contextlib.suppress(OSError, ValueError):
        words = os.pread(fd, 200, 0).decode("utf-8", "replace").split()
        if words and words[0].isdigit():
            return f"pid {words[0]}" + (f", {' '.join(words[1:3])}" if len(words) > 1 else "")
    return "another process"


def _make_folders(out: Path) -> list[Path]:
    """``mkdir -p out``; the folders it created, outermost first."""
    missing = []
    p = Path(os.path.abspath(out))
    while not os.path.lexists(p):
        missing.append(p)
        p = p.parent
    for folder in reversed(missing):
        with contextlib.suppress(FileExistsError):
            os.mkdir(folder)
    return list(reversed(missing))


def _remove_created(created: list[Path], real: Path, lock: bool) -> None:
    """Remove the folders :func:`claim` created, if they hold nothing but the lock file."""
    if not created:
        return
    if lock:
        with contextlib.suppress(OSError):
            if set(os.listdir(real)) == {LOCK_NAME}:
                os.unlink(real / LOCK_NAME)
    for folder in reversed(created):
        try:
            os.rmdir(folder)  # only if empty
        except OSError:
            break


def _claim_of(out: Path) -> _Claim | None:
    return _CLAIMS.get(os.path.realpath(out))


# ------------------------------------------------------------------------- runs
class RunOutput:
    """The output folder of one run: files are staged, then committed all at once.

    Use as a context manager; write every file under :attr:`dir`::

        with RunOutput(out, "simulate", record) as run:
            log.save_npz(run.dir / "log.npz")

    On a clean exit the staged files replace the previous run's in one step (see the
    module docstring); on an exception (``KeyboardInterrupt`` included) the staging
    folder is removed and ``out`` is untouched. The folder is claimed
    (:func:`claim`) for the block unless this process holds it already.

    Attributes:
        out: The output folder.
        command: Subcommand name (keys the manifest).
        record: Arguments and command line, stored in the manifest.
        dir: The staging folder (while the run is open).
        files: Paths written, relative to ``out`` (after the commit).
        in_place: Whether the commit was made file by file (see the module docstring).
    """

    def __init__(self, out: Path, command: str, record: Mapping[str, object]) -> None:
        self.out = Path(out)
        self.command = command
        self.record = dict(record)
        self.dir = self.out
        self.files: tuple[str, ...] = ()
        self.in_place = False
        self._stack = contextlib.ExitStack()

    def __enter__(self) -> RunOutput:
        real = self._stack.enter_context(claim(self.out, self.command))
        try:
            _remove_stale(real)
            self.dir = Path(tempfile.mkdtemp(
                prefix=f"{_STAGING}{self.command}-{os.getpid()}-", dir=self.out))
        except BaseException:
            self._stack.close()
            raise
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            if exc_type is None:
                self.commit()
        finally:
            try:
                shutil.rmtree(self.dir, ignore_errors=True)
            finally:
                self._stack.close()

    def final(self, staged: Path) -> Path:
        """Where a staged file ends up."""
        return self.out / Path(staged).relative_to(self.dir)

    def commit(self) -> tuple[str, ...]:
        """Put the staged files in place in one step, drop the previous run's, write the manifest.

        Raises:
            OutputFolderError: A folder in ``out`` where the run writes a file, or a
                file or symbolic link where it needs a folder (nothing is changed).
            OSError: A write failed (``out`` keeps the previous run).
        """
        new = _files_below(self.dir)
        hashes = {rel: _sha256_path(self.dir / rel) for rel in new}
        real = Path(os.path.realpath(self.out))
        _check_targets(real, new, self.out)
        owned = owned_files(real, self.command)
        name = manifest_path(real, self.command).name
        manifest = {"command": self.command, "ffct": _version(),
                    "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"), **self.record,
                    "files": new, "sha256": hashes}
        text = json.dumps(manifest, indent=2, default=str) + "\n"
        with _interrupts_deferred():
            try:
                kept = _commit_by_swap(real, self.dir, new, owned, name, text)
            except _NoSwap:
                self.in_place = True
                _commit_in_place(real, self.dir, new, owned, name, text)
                kept = []
        state = _claim_of(self.out)
        if state is not None:
            state.committed = True
        self.files = tuple(new)
        if kept:
            _warn_kept(kept)
        return self.files


def owned_files(out: Path, command: str) -> dict[str, str]:
    """Files the last ``command`` run wrote into ``out`` that are still as it wrote them.

    From the manifest: each path relative to ``out`` (no ``..``, not absolute) that is
    a regular file reached through no symbolic link and whose SHA-256 is the one
    recorded. Manifests without hashes (ffct 0.1) own nothing.

    Returns:
        ``{relative path: sha256}``.
    """
    return {rel: digest for rel, digest in owned_hashes(manifest_path(out, command)).items()
            if _hash_below(Path(out), rel) == digest}


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same folder."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)  # as open() would create it (mkstemp makes it 0600)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return path


@contextlib.contextmanager
def atomic_file(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) that replaces it on a clean exit.

    For commands that write one file (``ffct animate --out run.gif``): a kill or an
    error leaves the previous file, never a partial one. The temporary file is named
    ``.<stem>.ffct-<pid>-*<suffix>``; those of processes that no longer run are
    removed first. The folder is created if needed.

    Raises:
        OutputFolderError: ``path`` is a folder.
    """
    path = Path(path)
    parent = path.parent
    if path.is_dir():
        raise OutputFolderError(str(parent), f"'{path.name}' in it is a folder; name a file")
    parent.mkdir(parents=True, exist_ok=True)
    for name in _listdir(parent):
        match = re.fullmatch(rf"\.{re.escape(path.stem)}\.ffct-(\d+)-.*{re.escape(path.suffix)}",
                             name)
        if match and not _alive(int(match.group(1))) and os.path.isfile(parent / name) \
                and not os.path.islink(parent / name):
            with contextlib.suppress(OSError):
                os.unlink(parent / name)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.ffct-{os.getpid()}-", suffix=path.suffix,
                               dir=parent)
    os.close(fd)
    try:
        yield Path(tmp)
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:
        return True
    return True


# ---------------------------------------------------------------- commit: swap
class _NoSwap(Exception):
    """This folder cannot be committed by a swap; commit in place."""


def _renameat2() -> Any:
    """The C library's ``renameat2``, or ``None`` (not Linux, or too old a glibc)."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        fn = ctypes.CDLL(None, use_errno=True).renameat2
    except (OSError, AttributeError):
        return None
    fn.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    fn.restype = ctypes.c_int
    return fn


def _exchange(a: Path, b: Path) -> None:
    """Swap two folders in one step (``renameat2(RENAME_EXCHANGE)``)."""
    fn = _renameat2()
    if fn is None:
        raise _NoSwap("no renameat2")
    if fn(_AT_FDCWD, os.fsencode(a), _AT_FDCWD, os.fsencode(b), _RENAME_EXCHANGE) != 0:
        code = ctypes.get_errno()
        if code in _NO_SWAP_ERRNOS:
            raise _NoSwap(os.strerror(code))
        raise OSError(code, os.strerror(code), str(a))


def _commit_by_swap(real: Path, staging: Path, new: list[str], owned: Mapping[str, str],
                    manifest: str, text: str) -> list[str]:
    """Assemble the new folder beside ``real`` from hard links and swap it in.

    Returns:
        Entries of the previous folder that could not be removed after the swap (it
        is then kept beside ``real``), as paths.

    Raises:
        _NoSwap: The folder cannot be swapped (nothing changed).
    """
    if _renameat2() is None:
        raise _NoSwap("no renameat2")
    cwd = Path(os.path.realpath(os.getcwd()))
    if cwd == real or real in cwd.parents:
        raise _NoSwap("the current folder is inside --out")
    info = os.stat(real)
    if info.st_uid != os.geteuid() or os.path.ismount(real):
        raise _NoSwap("owned by another user, or a mount point")
    try:
        side = Path(tempfile.mkdtemp(prefix=f".{real.name}{_COMMIT}{os.getpid()}-",
                                     dir=real.parent))
    except OSError as exc:
        raise _NoSwap(str(exc)) from None
    try:
        modes: list[tuple[Path, int]] = [(side, stat.S_IMODE(info.st_mode))]
        skip = {*new, *owned, manifest}
        budget = [MAX_CARRIED]
        _carry(real, side, "", skip, modes, budget)
        for rel in new:
            target = side / rel
            target.parent.mkdir(parents=True, exist_ok=True)
            _link(staging / rel, target)
        write_atomic(side / manifest, text)
        for folder, mode in reversed(modes):
            os.chmod(folder, mode)
        _exchange(real, side)
    except BaseException:
        _remove_tree(side)  # links and our manifest only: the data stays in real
        raise
    try:  # committed: a failure to clean up beside --out is only reported
        return [str(side / rel) for rel in _dismantle(side, owned, set(new))]
    except OSError as exc:
        return [f"{side} ({exc.strerror or exc})"]


def _link(src: Path | str, dst: Path) -> None:
    try:
        os.link(src, dst, follow_symlinks=False)
    except OSError as exc:
        if exc.errno in _NO_SWAP_ERRNOS:
            raise _NoSwap(str(exc)) from None
        raise


def _carry(src: Path, dst: Path, prefix: str, skip: set[str],
           modes: list[tuple[Path, int]], budget: list[int]) -> bool:
    """Recreate ``src`` in ``dst`` from hard links, except the paths in ``skip``.

    Returns:
        Whether everything ``src`` held was skipped (a folder emptied by the run:
        the caller drops it, as an in-place commit removes emptied folders).
    """
    skipped = kept = 0
    with os.scandir(src) as entries:
        for entry in entries:
            rel = prefix + entry.name
            if (not prefix and entry.name.startswith(_STAGING)) or rel in skip:
                skipped += 1
                continue
            budget[0] -= 1
            if budget[0] < 0:
                raise _NoSwap("too many entries to carry over")
            target = dst / entry.name
            kept += 1
            if entry.is_symlink():
                os.symlink(os.readlink(entry.path), target)
            elif entry.is_dir(follow_symlinks=False):
                os.mkdir(target)
                mode = (target, stat.S_IMODE(entry.stat(follow_symlinks=False).st_mode))
                if _carry(Path(entry.path), target, rel + "/", skip, modes, budget):
                    os.rmdir(target)
                    kept -= 1
                else:
                    modes.append(mode)
            else:
                _link(entry.path, target)
    return skipped > 0 and kept == 0


# ------------------------------------------------------------ commit: in place
def _commit_in_place(real: Path, staging: Path, new: list[str], owned: Mapping[str, str],
                     manifest: str, text: str) -> None:
    for rel in new:
        target = real / rel
        target.parent.mkdir(parents=True, exist_ok=True)  # checked: no links on the way
        os.replace(staging / rel, target)
    for rel in sorted(set(owned) - set(new)):
        _remove_owned(real, rel, owned[rel])
    write_atomic(real / manifest, text)


def _check_targets(real: Path, new: list[str], shown: Path) -> None:
    """Every folder on the way to a new file is a real folder (or absent), no file a folder."""
    for rel in new:
        parts = PurePosixPath(rel).parts
        for depth in range(1, len(parts) + 1):
            sub = PurePosixPath(*parts[:depth])
            try:
                st = os.lstat(real / sub)
            except FileNotFoundError:
                break
            last = depth == len(parts)
            if stat.S_ISLNK(st.st_mode) and not last:
                raise OutputFolderError(str(shown), f"'{sub}' in it is a symbolic link where "
                                        "the run writes a folder; ffct never writes through "
                                        "links: remove or rename it (nothing written)")
            if last and stat.S_ISDIR(st.st_mode):
                raise OutputFolderError(str(shown), f"'{sub}' in it is a folder where the run "
                                        "writes a file: remove or rename it (nothing written)")
            if not last and not stat.S_ISDIR(st.st_mode):
                raise OutputFolderError(str(shown), f"'{sub}' in it is a file where the run "
                                        "writes a folder: remove or rename it (nothing written)")


# --------------------------------------------------------------------- cleaning
def _safe_relative(rel: object) -> str | None:
    """``rel`` as a normalized relative POSIX path inside a folder, or ``None``."""
    if not isinstance(rel, str) or not rel or "\0" in rel:
        return None
    p = PurePosixPath(rel)
    if p.is_absolute() or ".." in p.parts or not p.parts:
        return None
    return p.as_posix()


def _open_dir(dir_fd: int | None, name: str | Path) -> int:
    """Open a folder without following a symbolic link (relative to ``dir_fd``)."""
    return os.open(name, os.O_RDONLY | os.O_DIRECTORY | os.O_NOFOLLOW | os.O_CLOEXEC,
                   dir_fd=dir_fd)


@contextlib.contextmanager
def _parent_fd(root: Path, rel: str) -> Iterator[tuple[list[int], str]]:
    """File descriptors of ``root`` and each folder down to ``rel``'s parent, no links followed.

    Yields:
        The descriptors (root first) and the last component of ``rel``.

    Raises:
        OSError: A component is missing, not a folder, or a symbolic link.
    """
    parts = PurePosixPath(rel).parts
    fds = [_open_dir(None, root)]
    try:
        for part in parts[:-1]:
            fds.append(_open_dir(fds[-1], part))
        yield fds, parts[-1]
    finally:
        for fd in reversed(fds):
            os.close(fd)


def _sha256_fd(fd: int) -> str:
    digest = hashlib.sha256()
    while chunk := os.read(fd, 1 << 20):
        digest.update(chunk)
    return digest.hexdigest()


def _sha256_path(path: Path) -> str:
    fd = os.open(path, os.O_RDONLY | os.O_CLOEXEC)
    try:
        return _sha256_fd(fd)
    finally:
        os.close(fd)


def _hash_at(dir_fd: int, name: str) -> str | None:
    """SHA-256 of a regular file in a folder (``None``: a link, not a regular file, gone)."""
    try:
        fd = os.open(name, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC,
                     dir_fd=dir_fd)
    except OSError:
        return None
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return None
        return _sha256_fd(fd)
    finally:
        os.close(fd)


def _hash_below(root: Path, rel: str) -> str | None:
    try:
        with _parent_fd(root, rel) as (fds, name):
            return _hash_at(fds[-1], name)
    except OSError:
        return None


def _remove_owned(root: Path, rel: str, digest: str) -> None:
    """Remove ``root/rel`` if it is still the file the manifest recorded; then empty parents."""
    try:
        with _parent_fd(root, rel) as (fds, name):
            if _hash_at(fds[-1], name) != digest:
                return
            os.unlink(name, dir_fd=fds[-1])
            parts = PurePosixPath(rel).parts
            for depth in range(len(parts) - 1, 0, -1):
                try:
                    os.rmdir(parts[depth - 1], dir_fd=fds[depth - 1])  # only if empty
                except OSError:
                    break
    except OSError:
        return


def _remove_tree(path: Path) -> None:
    """Remove a folder ffct made (links never followed)."""
    with contextlib.suppress(FileNotFoundError):
        if os.path.islink(path):
            os.unlink(path)
        else:
            shutil.rmtree(path)


def _dismantle(folder: Path, owned: Mapping[str, str], replaced: set[str]) -> list[str]:
    """Take apart a commit folder (a previous ``--out``, or a killed run's new one).

    Removed: entries whose data is also linked elsewhere (``st_nlink > 1``: carried
    over into ``--out``), symbolic links (copied into ``--out``, never followed),
    files of ``owned`` (or of a manifest in the folder) with their recorded SHA-256,
    files at the paths in ``replaced`` (the run wrote a new file there, as an in-place
    ``os.replace`` would have), ffct's own manifests, lock and staging folders at the
    top. The rest is kept.

    Returns:
        Paths (relative to ``folder``) of what was kept; the folder is removed when
        nothing is.
    """
    hashes = dict(owned)
    for name in _listdir(folder):
        if _MANIFEST.fullmatch(name):
            hashes.update({k: v for k, v in owned_hashes(folder / name).items()
                           if k not in hashes})
    kept: list[str] = []
    try:
        fd = _open_dir(None, folder)
    except OSError:
        return kept
    try:
        _dismantle_at(fd, "", hashes, replaced, kept, ours=False)
    finally:
        os.close(fd)
    if not kept:
        with contextlib.suppress(OSError):
            os.rmdir(folder)
    return kept


def _dismantle_at(dir_fd: int, prefix: str, owned: Mapping[str, str], replaced: set[str],
                  kept: list[str], ours: bool) -> None:
    """:func:`_dismantle` below ``dir_fd``; ``ours``: a staging folder (every file ffct's)."""
    # the manifests last: a kill while taking the folder apart leaves the hashes that let
    # the next run remove the rest
    for name in sorted(os.listdir(dir_fd), key=lambda n: (bool(_MANIFEST.fullmatch(n)), n)):
        rel = prefix + name
        try:
            st = os.stat(name, dir_fd=dir_fd, follow_symlinks=False)
        except FileNotFoundError:
            continue
        top = not prefix
        if stat.S_ISDIR(st.st_mode):
            sub = _open_dir(dir_fd, name)
            try:
                os.fchmod(sub, stat.S_IMODE(st.st_mode) | stat.S_IRWXU)
                _dismantle_at(sub, rel + "/", owned, replaced, kept,
                              ours or (top and name.startswith(_STAGING)))
            finally:
                os.close(sub)
            with contextlib.suppress(OSError):
                os.rmdir(name, dir_fd=dir_fd)
            continue
        removable = (stat.S_ISLNK(st.st_mode) or st.st_nlink > 1
                     or (top and (_MANIFEST.fullmatch(name) or _MANIFEST_TMP.fullmatch(name)
                                  or (name == LOCK_NAME and stat.S_ISREG(st.st_mode))))
                     or ((ours or rel in replaced) and stat.S_ISREG(st.st_mode))
                     or (rel in owned and _hash_at(dir_fd, name) == owned[rel]))
        if removable:
            os.unlink(name, dir_fd=dir_fd)
        else:
            kept.append(rel)


def owned_hashes(manifest: Path) -> dict[str, str]:
    """The ``{relative path: sha256}`` a manifest records (nothing if unreadable)."""
    try:
        fd = os.open(manifest, os.O_RDONLY | os.O_NOFOLLOW | os.O_NONBLOCK)
    except OSError:
        return {}
    try:
        if not stat.S_ISREG(os.fstat(fd).st_mode):
            return {}
        data = json.loads(os.read(fd, _MAX_MANIFEST_BYTES).decode("utf-8"))
    except (OSError, ValueError):
        return {}
    finally:
        os.close(fd)
    hashes = data.get("sha256") if isinstance(data, dict) else None
    if not isinstance(hashes, dict):
        return {}
    return {r: d for rel, d in hashes.items()
            if (r := _safe_relative(rel)) is not None and isinstance(d, str)}


def _listdir(folder: Path) -> list[str]:
    try:
        return os.listdir(folder)
    except OSError:
        return []


def _remove_stale(real: Path) -> None:
    """Commit folders beside ``real`` and staging folders in it that killed runs left.

    Called with the folder's lock held, so no live run is using them.
    """
    kept: list[str] = []
    current = {rel for name in _listdir(real) if _MANIFEST.fullmatch(name)
               for rel in owned_hashes(real / name)}  # superseded in a commit folder
    prefix = f".{real.name}{_COMMIT}"
    for name in sorted(_listdir(real.parent)):
        path = real.parent / name
        if name.startswith(prefix) and os.path.isdir(path) and not os.path.islink(path):
            kept += [str(path / rel) for rel in _dismantle(path, {}, current)]
    for name in _listdir(real):
        if name.startswith(_STAGING):
            _remove_tree(real / name)
    if kept:
        _warn_kept(kept)


def _warn_kept(kept: list[str]) -> None:
    shown = ", ".join(kept[:3]) + (f", ... ({len(kept) - 3} more)" if len(kept) > 3 else "")
    warnings.warn(f"kept {len(kept)} file(s) of an earlier ffct commit folder that no ffct "
                  f"run wrote and that the output folder does not hold: {shown}; look at "
                  "them, then remove that folder", FfctWarning, stacklevel=3)


def _files_below(folder: Path) -> list[str]:
    """Regular files below ``folder`` (relative POSIX paths, sorted; links not followed)."""
    found = []
    for root, dirs, files in os.walk(folder):
        base = Path(root).relative_to(folder)
        dirs[:] = [d for d in dirs if not os.path.islink(os.path.join(root, d))]
        for name in files:
            if os.path.isfile(os.path.join(root, name)) and not os.path.islink(
                    os.path.join(root, name)):
                found.append((base / name).as_posix())
    return sorted(found)


def _version() -> str:
    from ffct import __version__

    return __version__


@contextlib.contextmanager
def _interrupts_deferred() -> Iterator[None]:
    """Hold Ctrl-C while files are moved into place, then deliver it."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: received.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)
    if received:
        raise KeyboardInterrupt


# ---------------------------------------------------------------------- progress
def show_progress(quiet: bool) -> bool:
    """Whether to draw progress bars: not ``--quiet`` and stderr is a terminal."""
    from ffct.progress import enabled

    return enabled(quiet)


def progress_bar(total: float, desc: str, quiet: bool, unit: str = "it") -> Any:
    """A tqdm bar on stderr, disabled with ``--quiet`` or when stderr is not a terminal."""
    from ffct.progress import bar

    return bar(total, desc, unit=unit, quiet=quiet)


class StepProgress:
    """A bar driven by ``"[i/n] what"`` messages (report sections, benchmark cases).

    Other messages go above the bar; without a bar (``--quiet`` off, stderr not a
    terminal) every message is printed as a line, and with ``--quiet`` none is.
    """

    _STEP = re.compile(r"\[(\d+)/(\d+)\]\s*(.*)")

    def __init__(self, desc: str, quiet: bool) -> None:
        self.quiet = quiet
        self.bar = progress_bar(0, desc, quiet) if show_progress(quiet) else None

    def __call__(self, message: str) -> None:
        """Advance on a step message; show any other message."""
        step = self._STEP.match(message)
        if self.bar is not None and step:
            i, n, what = int(step.group(1)), int(step.group(2)), step.group(3)
            self.bar.total = n
            self.bar.n = i - 1
            self.bar.set_postfix_str(what[:40], refresh=True)
        elif self.bar is not None:
            self.bar.write(message, file=sys.stderr)
        elif not self.quiet:
            print(message, file=sys.stderr, flush=True)

    def close(self) -> None:
        """Remove the bar."""
        if self.bar is not None:
            self.bar.close()


__all__ = ["LOCK_NAME", "MAX_CARRIED", "RunOutput", "StepProgress", "atomic_file", "claim",
           "manifest_path", "owned_files", "owned_hashes", "progress_bar", "show_progress",
           "write_atomic"]
