"""File output that is never half-written: atomic files and atomic result sets.

* :func:`atomic_path` writes one file through a temporary file beside it and renames it into
  place; the file then takes the user's umask (``mkstemp`` alone would leave it 0600).
* :func:`result_set` stages every file of a command's result in a temporary folder and commits
  the set at the end in one transaction (see :class:`ResultSet`): readers see the old set or the
  new one, never a mix, whether the run ends by an error, Ctrl-C, SIGTERM, a full disk or a
  concurrent run into the same folder.
* :func:`check_output_dir` / :func:`check_output_file` say before any work whether an output
  path can be written at all.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import signal
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any, BinaryIO

from ebike_ocp.errors import InputError
from ebike_ocp.io.json_text import json_text

#: Name of the file listing the files of the result set a folder holds (written last).
MANIFEST_NAME = ".ebike-ocp-set.json"


def manifest_name(label: str = "") -> str:
    """The manifest of the result set called ``label`` (""): the folder's one set,
    :data:`MANIFEST_NAME`; else ``.ebike-ocp-set-LABEL.json``, a set of its own beside the
    others (``validate --name``: reports side by side in one folder, each replacing only its
    own files)."""
    return MANIFEST_NAME if not label else f".ebike-ocp-set-{label}.json"
#: Prefix of the temporary folders and files this module creates (for tests and clean-up).
TEMP_PREFIX = ".ebike-ocp-tmp-"

#: Result sets committed in this process (the CLI reports them when a run is interrupted).
COMMITTED: list[Path] = []

_UMASK_LOCK = threading.Lock()


def _umask() -> int:
    """The process umask (read by setting and restoring it; serialised across threads)."""
    with _UMASK_LOCK:
        mask = os.umask(0o022)
        os.umask(mask)
    return mask


def _apply_umask(path: Path, *, directory: bool = False) -> None:
    """Give ``path`` the mode a plain ``open``/``mkdir`` would have given it."""
    base = 0o777 if directory else 0o666
    os.chmod(path, base & ~_umask())


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends (a commit or a clean-up is not cut short).

    Outside the main thread, or where signal masks do not exist, the block runs as is.
    """
    sigs = {signal.SIGINT, signal.SIGTERM}
    try:
        old = signal.pthread_sigmask(signal.SIG_BLOCK, sigs)
    except (AttributeError, OSError, ValueError):
        yield
        return
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    The temporary file lives in the target's folder so the final rename is atomic; on any
    exception (including Ctrl-C) it is removed and ``path`` is untouched. The file gets the
    user's umask.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp: Path | None = None
    try:
        # Created with signals held: a Ctrl-C between mkstemp and ``tmp`` being known to the
        # cleanup below would leave the temporary file behind (a signal is delivered when the
        # block ends, where the cleanup already covers it).
        with signals_deferred():
            fd, tmp_name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{target.name}.",
                                            suffix=".tmp", dir=target.parent)
            os.close(fd)
            tmp = Path(tmp_name)
        yield tmp
        _apply_umask(tmp)
        os.replace(tmp, target)
    finally:
        with signals_deferred():
            if tmp is not None and tmp.exists():
                tmp.unlink()


def write_text_atomic(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` (UTF-8) to ``path`` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json_atomic(path: str | os.PathLike, data: Any) -> None:
    """Write ``data`` as indented, strict JSON to ``path`` atomically (non-finite numbers as
    null: :mod:`ebike_ocp.io.json_text`)."""
    write_text_atomic(path, json_text(data) + "\n")


def write_with_atomic(path: str | os.PathLike, writer: Callable[[BinaryIO], None]) -> None:
    """Call ``writer`` with a binary file object and move the result onto ``path`` atomically."""
    with atomic_path(path) as tmp, tmp.open("wb") as fh:
        writer(fh)


# ---------------------------------------------------------------------------- checks before work
def _nearest_existing(path: Path) -> Path:
    p = path
    while not p.exists() and not p.is_symlink():
        if p.parent == p:
            break
        p = p.parent
    return p


def check_output_dir(path: str | os.PathLike, option: str = "--out") -> Path:
    """Raise InputError unless ``path`` is, or can be created as, a writable folder.

    Nothing is created: the folder appears only when a result set is committed.
    """
    target = Path(path)
    if str(path) == "":
        raise InputError(f"{option}: empty path")
    if target.exists():
        if not target.is_dir():
            raise InputError(f"{option} {target}: exists and is not a folder")
        _probe(target, f"{option} {target}: cannot write into it")
        return target
    if target.is_symlink():
        raise InputError(f"{option} {target}: is a broken symbolic link")
    anc = _nearest_existing(target.parent if target.parent != target else target)
    if not anc.is_dir():
        raise InputError(f"{option} {target}: cannot be created, {anc} is not a folder")
    _probe(anc, f"{option} {target}: cannot be created in {anc}")
    return target


def _probe(folder: Path, message: str) -> None:
    """Create and remove a temporary folder in ``folder`` (permission bits do not tell root,
    a read-only mount or /proc the truth); InputError with ``message`` if that fails."""
    try:
        probe = tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}probe.", dir=folder)
    except OSError as exc:
        raise InputError(f"{message} ({exc.strerror or exc})") from None
    os.rmdir(probe)


def check_output_file(path: str | os.PathLike, option: str) -> Path:
    """Raise InputError unless the file ``path`` can be written (its folder created)."""
    target = Path(path)
    if str(path) == "":
        raise InputError(f"{option}: empty path")
    if target.is_dir():
        raise InputError(f"{option} {target}: is a folder, not a file")
    try:
        check_output_dir(target.parent, option="its folder")
    except InputError as exc:
        raise InputError(f"{option} {target}: {exc}") from None
    return target


# ---------------------------------------------------------------------------- result sets
def _lock_file(target: Path) -> Path:
    """A per-user lock file for the folder ``target`` (the same for every spelling of it)."""
    key = str(target.resolve())  # symbolic links of the existing part resolved
    digest = hashlib.sha1(key.encode("utf-8", "surrogateescape")).hexdigest()[:20]
    folder = Path(tempfile.gettempdir()) / f"ebike-ocp-locks-{os.getuid()}"
    folder.mkdir(mode=0o700, exist_ok=True)
    return folder / f"{digest}.lock"


@contextlib.contextmanager
def _locked(target: Path) -> Iterator[None]:
    """Exclusive lock on the result folder ``target`` (waits for a concurrent commit)."""
    lock = _lock_file(target)
    fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o600)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)  # releases the lock


def _files_under(root: Path) -> list[Path]:
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file() or p.is_symlink())


class ResultSet:
    """The files of one command's result, written into a staging folder and committed together.

    Write the files into :attr:`dir` (created on first use, beside the target folder) and the
    files that live elsewhere (``--save-table``) at :meth:`extra`; :meth:`commit` then swaps the
    set in. A new folder is one ``rename``; an existing folder receives the files in one
    transaction under a lock, with SIGINT/SIGTERM held: the files of the previous set (listed
    in its manifest) are moved aside, the new ones moved in, and on any failure everything is
    moved back. Files in the folder that belong to no set (another command's sub-folder, the
    user's own files) are left alone.
    """

    def __init__(self, target: str | os.PathLike, *, extras: Mapping[str, str | os.PathLike]
                 | None = None, command: str = "", manifest: str = MANIFEST_NAME,
                 extra_options: Mapping[str, str] | None = None) -> None:
        self.target = Path(target)
        self.extra_options = dict(extra_options or {})  # an extra's flag, for errors
        self.manifest = manifest  # the file listing this set's files (manifest_name)
        self.extras = {k: Path(v) for k, v in (extras or {}).items()}
        self.command = command
        #: What else the manifest records of the set (``export``: the options its exports
        #: were rendered with, :mod:`ebike_ocp.export.options`); "command" and "files" are
        #: the set's own.
        self.record: dict[str, Any] = {}
        self._dir: Path | None = None
        self._staged_root: Path | None = None  # where the staging folder was (for final())
        self._extra_tmp: dict[str, Path] = {}
        self._extra_map: dict[Path, Path] = {}  # staged extra -> its final path
        self._created_dirs: list[Path] = []
        self._moves: list[tuple[Path, Path]] = []  # renames of the commit: (from, to)
        self.committed = False

    # -- staging
    def _stage_parent(self) -> Path:
        t = self.target
        if t.exists() and (t.is_symlink() or os.path.ismount(t)
                           or not os.access(t.parent, os.W_OK | os.X_OK)):
            return t  # stage inside: the renames must stay on one file system
        return t.parent

    def _mkdirs(self, folder: Path) -> None:
        missing = []
        p = folder
        while not p.exists():
            missing.append(p)
            if p.parent == p:
                break
            p = p.parent
        folder.mkdir(parents=True, exist_ok=True)
        self._created_dirs.extend(reversed(missing))

    @property
    def dir(self) -> Path:
        """The staging folder to write the set into."""
        if self._dir is None:
            parent = self._stage_parent()
            self._mkdirs(parent)
            with signals_deferred():  # known to the clean-up as soon as it exists
                self._dir = Path(tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}{self.target.name}.",
                                                  dir=parent))
                self._staged_root = self._dir
        return self._dir

    def extra(self, key: str) -> Path:
        """Staging path of the extra file ``key`` (committed onto ``extras[key]``)."""
        final = self.extras[key]
        if key not in self._extra_tmp:
            self._mkdirs(final.parent)
            with signals_deferred():  # known to the clean-up as soon as it exists
                fd, name = tempfile.mkstemp(prefix=f"{TEMP_PREFIX}{final.name}.",
                                            suffix=".tmp", dir=final.parent)
                os.close(fd)
                self._extra_tmp[key] = Path(name)
                self._extra_map[Path(name)] = final
        return self._extra_tmp[key]

    def final(self, path: str | os.PathLike) -> Path:
        """Where a staged ``path`` ends up once committed."""
        p = Path(path)
        if p in self._extra_map:
            return self._extra_map[p]
        if self._staged_root is not None:
            with contextlib.suppress(ValueError):
                return self.target / p.relative_to(self._staged_root)
        return p

    # -- commit
    def _manifest(self, files: list[Path]) -> dict[str, Any]:
        own = {"command": self.command, "files": [str(f) for f in files]}
        return {**own, **{k: v for k, v in self.record.items() if k not in own}}

    def commit(self) -> None:
        """Swap the staged set in (see the class docstring); InputError if that fails."""
        staged = self.dir
        files = _files_under(staged)
        for key, final in self.extras.items():  # an extra may not replace the set's own file
            check_extra_path(final, self.target, self.extra_options.get(key, key), "--out",
                             [self.manifest, *(str(f) for f in files)])
        (staged / self.manifest).write_text(
            json.dumps(self._manifest(files), indent=2) + "\n", encoding="utf-8")
        _apply_umask(staged / self.manifest)
        for f in files:
            if not (staged / f).is_symlink():
                _apply_umask(staged / f)
        _apply_umask(staged, directory=True)
        for sub in {p.parent for p in files if p.parent != Path(".")}:
            _apply_umask(staged / sub, directory=True)
        with _locked(self.target), signals_deferred():
            try:
                if not self.target.exists() and staged.parent == self.target.parent:
                    os.rename(staged, self.target)
                    self._moves = [(staged, self.target)]
                else:
                    self._commit_into_existing(staged, files)
                try:
                    for key, tmp in self._extra_tmp.items():
                        _apply_umask(tmp)
                        os.replace(tmp, self.extras[key])
                except OSError:
                    self._undo_moves()
                    raise
            except OSError as exc:
                raise InputError(
                    f"cannot write the results into {self.target}: "
                    f"{exc.strerror or exc}; nothing changed"
                ) from None
            if not staged.exists():
                self._dir = None  # the staging folder became the target
            self._extra_tmp.clear()
            self._created_dirs.clear()
            self.committed = True
            COMMITTED.append(self.target)

    def _commit_into_existing(self, staged: Path, files: list[Path]) -> None:
        target = self.target
        new = [*files, Path(self.manifest)]
        old: list[Path] = []
        manifest = target / self.manifest
        if manifest.is_file():
            with contextlib.suppress(OSError, ValueError, TypeError, AttributeError):
                listed = json.loads(manifest.read_text(encoding="utf-8")).get("files", [])
                old = [Path(f) for f in listed if isinstance(f, str) and ".." not in Path(f).parts
                       and not Path(f).is_absolute()]
        backup = staged / f"{TEMP_PREFIX}previous"
        self._moves = []
        try:
            for rel in dict.fromkeys([*new, *old]):
                src = target / rel
                if src.is_file() or src.is_symlink():
                    dst = backup / rel
                    dst.parent.mkdir(parents=True, exist_ok=True)
                    os.rename(src, dst)
                    self._moves.append((src, dst))
            for rel in new:
                dst = target / rel
                if not dst.parent.exists():
                    dst.parent.mkdir(parents=True)
                os.rename(staged / rel, dst)
                self._moves.append((staged / rel, dst))
        except OSError:
            self._undo_moves()
            raise

    def _undo_moves(self) -> None:
        """Move back every rename of the commit so far (newest first)."""
        for src, dst in reversed(self._moves):
            with contextlib.suppress(OSError):
                os.rename(dst, src)
        self._moves = []

    # -- clean-up
    def cleanup(self) -> None:
        """Remove the staging folder, staged extras and folders created for a set never
        committed."""
        with signals_deferred():
            if self._dir is not None and self._dir.exists():
                shutil.rmtree(self._dir, ignore_errors=True)
            self._dir = None
            for tmp in self._extra_tmp.values():
                with contextlib.suppress(FileNotFoundError):
                    tmp.unlink()
            self._extra_tmp.clear()
            if not self.committed:
                for d in reversed(self._created_dirs):
                    with contextlib.suppress(OSError):
                        d.rmdir()  # only if still empty
            self._created_dirs.clear()


def _inside(path: Path, folder: Path) -> Path | None:
    """``path`` relative to ``folder`` if it is the folder or lies in it, else None."""
    where, top = path.resolve(), folder.resolve()
    if where == top:
        return Path(".")
    return where.relative_to(top) if top in where.parents else None


def check_extra_path(path: Path, out_dir: Path, flag: str, option: str,
                     taken: Iterable[str]) -> None:
    """Raise InputError if the extra file ``path`` (one that may live outside the result
    folder, ``--save-table``) is the folder ``out_dir`` itself or would overwrite one of the
    result's own files there (``taken``: their names relative to the folder, the manifest
    always among them)."""
    rel = _inside(path, out_dir)
    if rel is None:
        return
    if rel == Path("."):
        raise InputError(f"{flag} {path}: is the {option} folder, not a file in it")
    if str(rel) in set(taken):
        raise InputError(f"{flag} {path}: would overwrite the result's own {rel} in the "
                         f"{option} folder; give another name")


@contextlib.contextmanager
def result_set(
    out_dir: str | os.PathLike,
    *,
    extras: Mapping[str, str | os.PathLike] | None = None,
    option: str = "--out",
    extra_options: Mapping[str, str] | None = None,
    command: str = "",
    manifest: str = MANIFEST_NAME,
    result_files: Iterable[str] = (),
) -> Iterator[ResultSet]:
    """Check the output paths now, yield a :class:`ResultSet`, commit it if the block succeeds.
    ``result_files``: the names the command will write into the folder, as far as it knows
    them before the work (an extra file may not take one; the commit checks again).

    Use it around the whole run so that a folder that cannot be written is refused before any
    work. On an exception (Ctrl-C and SIGTERM included) nothing is written and no temporary
    file is left.
    """
    check_output_dir(out_dir, option=option)
    for key, path in (extras or {}).items():
        flag = (extra_options or {}).get(key, key)
        check_output_file(path, option=flag)
        check_extra_path(Path(path), Path(out_dir), flag, option, [manifest, *result_files])
    rs = ResultSet(out_dir, extras=extras, command=command, manifest=manifest,
                   extra_options=extra_options)
    try:
        yield rs
        rs.commit()
    finally:
        rs.cleanup()


__all__ = [
    "COMMITTED",
    "MANIFEST_NAME",
    "TEMP_PREFIX",
    "ResultSet",
    "atomic_path",
    "check_output_dir",
    "check_output_file",
    "manifest_name",
    "read_manifest",
    "result_set",
    "signals_deferred",
    "write_json_atomic",
    "write_text_atomic",
    "write_with_atomic",
]


def read_manifest(folder: str | os.PathLike) -> dict[str, Any] | None:
    """The manifest of the result set in ``folder`` (:data:`MANIFEST_NAME`) as written, or
    None: no manifest, or none this tool can read (not a JSON object with a list of files)."""
    path = Path(folder) / MANIFEST_NAME
    try:
        record = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(record, dict) or not isinstance(record.get("files"), list):
        return None
    return record


def add_to_result_set(folder: str | os.PathLike, files: Mapping[str, bytes],
                      record: Mapping[str, Any] | None = None, *,
                      since: Mapping[str, Any] | None = None) -> list[Path]:
    """Write derived files (name -> content) into a committed result folder and list them in
    its manifest, with ``record``'s keys (what the files were made with) in place of the
    manifest's own: in one transaction under the folder's lock, as a result set is committed
    (every file staged first, then moved in with SIGINT and SIGTERM held, the manifest last;
    on a failure every file moved back: the folder holds the old files or the new ones).

    Used for files made from a result after it was written (``ebike-ocp export PLAN_DIR``):
    listed in the manifest, they belong to that result, so the next result set committed into
    the folder moves them aside with the rest and an export never outlives the plan it was
    made from. A folder without a manifest this tool can read (not written by a result set)
    just receives the files. ``since``: the manifest as the caller read it before it made the
    files from the result; if another result was committed since, nothing is written
    (InputError).
    """
    target = Path(folder)
    check_output_dir(target)
    target.mkdir(parents=True, exist_ok=True)
    with signals_deferred():  # known to the clean-up as soon as it exists
        staged = Path(tempfile.mkdtemp(prefix=f"{TEMP_PREFIX}{target.name}.", dir=target))
    try:
        for name, content in files.items():
            (staged / name).write_bytes(content)
            _apply_umask(staged / name)
        with _locked(target), signals_deferred():
            manifest = read_manifest(target)
            if since is not None and manifest != since:
                raise InputError(f"another result was written into {target} meanwhile; "
                                 "nothing written: run the command again")
            if manifest is not None:
                manifest.update({k: v for k, v in (record or {}).items()
                                 if k not in ("command", "files")})
                manifest["files"] = list(dict.fromkeys([*map(str, manifest["files"]), *files]))
                (staged / MANIFEST_NAME).write_text(json.dumps(manifest, indent=2) + "\n",
                                                    encoding="utf-8")
                _apply_umask(staged / MANIFEST_NAME)
            _move_in(staged, target, [*files, *([MANIFEST_NAME] if manifest is not None
                                                 else [])])
    finally:
        with signals_deferred():
            shutil.rmtree(staged, ignore_errors=True)
    return [target / name for name in files]


def _move_in(staged: Path, target: Path, names: list[str]) -> None:
    """Move each of ``names`` from ``staged`` into ``target``, the files they replace moved
    aside first; on a failure every move undone (InputError: nothing changed)."""
    backup = staged / f"{TEMP_PREFIX}previous"
    backup.mkdir()
    moves: list[tuple[Path, Path]] = []
    try:
        for name in names:
            if (target / name).is_file() or (target / name).is_symlink():
                os.rename(target / name, backup / name)
                moves.append((target / name, backup / name))
            os.rename(staged / name, target / name)
            moves.append((staged / name, target / name))
    except OSError as exc:
        for src, dst in reversed(moves):
            with contextlib.suppress(OSError):
                os.rename(dst, src)
        raise InputError(f"cannot write the results into {target}: {exc.strerror or exc}; "
                         "nothing changed") from None
