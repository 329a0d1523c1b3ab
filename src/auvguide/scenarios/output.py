"""Output directories that are written whole or not at all, and never over results they did not make.

Every command that writes a directory (``run``, ``reproduce``, ``plot``) follows the same policy:

1. **Checked before any work starts** (:func:`check_output_dir`): the path must not be an existing file,
   the nearest existing parent must be a writable directory, and the directory must be missing, empty,
   or made by the *same* command (it holds an ``auvguide-manifest.json`` naming that command).
   Anything else is refused with a :class:`~auvguide.core.errors.ConfigError` naming the option
   (exit code 2 at the CLI), unless ``force`` is given.
2. **Staged**: everything is written into a temporary sibling directory first. On an error the staging
   directory is removed and the output directory is left exactly as it was.
3. **Committed whole** (:meth:`OutputDir.commit`): into a missing or empty directory the staging
   directory is renamed into place (one atomic rename). Into a directory made earlier by the same
   command, the files listed in its old manifest are replaced or removed, so no file of the old output
   survives beside the new one; files the command did not make (a user's own notes, also under
   ``traces/``) are never deleted. Figure directories made by ``auvguide plot`` from this directory's
   traces describe the old traces and are removed with them.
   With ``force`` a directory made by another command, or holding other files, is accepted: files of the
   same name are replaced, the other command's listed files are removed, other files are kept.

The manifest records the command, the full command line and every file written, relative to the
directory.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator

from auvguide.core.errors import ConfigError

MANIFEST = "auvguide-manifest.json"


def read_manifest(directory: str | Path) -> dict | None:
    """The manifest of ``directory`` as a dict, or ``None`` if it has none (or an unreadable one)."""
    p = Path(directory) / MANIFEST
    try:
        doc = json.loads(p.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return doc if isinstance(doc, dict) and isinstance(doc.get("command"), str) else None


def _nearest_existing(p: Path) -> Path:
    q = p
    while not q.exists():
        if q.parent == q:
            break
        q = q.parent
    return q


def check_writable_path(path: str | Path, option: str) -> Path:
    """Check that ``path`` can be created (its nearest existing parent is a writable directory)."""
    p = Path(os.path.abspath(os.fspath(path)))
    anc = _nearest_existing(p.parent if not p.exists() else p)
    if not anc.is_dir():
        raise ConfigError(option, f"cannot write {path}: {anc} is a file, not a directory")
    if not os.access(anc, os.W_OK | os.X_OK):
        raise ConfigError(option, f"cannot write {path}: {anc} is not writable")
    try:  # access() says yes to root on read-only file systems: try it (an empty directory, removed at once)
        os.rmdir(tempfile.mkdtemp(prefix=".auvguide-probe-", dir=anc))
    except OSError as exc:
        raise ConfigError(option, f"cannot write {path}: {exc.strerror} ({anc})") from None
    return p


@dataclass
class OutputDir:
    """A checked output directory (made by :func:`check_output_dir`); :meth:`staged` writes into it."""

    path: Path
    command: str
    argv: str = ""
    force: bool = False
    previous: dict | None = None  # the manifest found in the directory (None if there was none)
    extra: dict = field(default_factory=dict)  # recorded in the manifest (e.g. the source of a plot)

    @contextmanager
    def staged(self) -> Iterator[Path]:
        """A temporary sibling directory to write into; committed only if the block ends without error."""
        out = self.path
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=out.parent))
        try:
            yield tmp
            self.commit(tmp)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)

    def _derived_plot_dirs(self) -> list[Path]:
        if not self.path.is_dir():
            return []
        out = []
        for sub in self.path.iterdir():
            if sub.is_dir():
                m = read_manifest(sub)
                if m and m.get("command") == "plot" and Path(str(m.get("source", ""))).resolve() == self.path.resolve():
                    out.append(sub)
        return out

    def commit(self, tmp: Path) -> None:
        """Move the staged files of ``tmp`` into place (see the module docstring)."""
        out = self.path
        files = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*") if p.is_file())
        manifest = {
            "command": self.command,
            "argv": self.argv,
            "written_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
            "files": files,
            **self.extra,
        }
        (tmp / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n", encoding="utf-8")
        if out.is_dir() and not any(out.iterdir()):
            out.rmdir()
        if not out.exists():
            os.rename(tmp, out)
            tmp.mkdir()  # the caller's cleanup removes it
            return
        for sub in self._derived_plot_dirs():
            shutil.rmtree(sub, ignore_errors=True)
        old = [] if self.previous is None else [str(f) for f in self.previous.get("files", []) if isinstance(f, str)]
        new = set(files)
        for rel in old:
            if rel in new or ".." in Path(rel).parts or Path(rel).is_absolute():
                continue
            target = out / rel
            if target.is_file() or target.is_symlink():
                target.unlink()
                parent = target.parent
                while parent != out and parent.is_dir() and not any(parent.iterdir()):
                    parent.rmdir()
                    parent = parent.parent
        for rel in files:
            dest = out / rel
            if dest.is_dir() and not dest.is_symlink():
                shutil.rmtree(dest)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp / rel, dest)
        os.replace(tmp / MANIFEST, out / MANIFEST)


def check_output_dir(path: str | Path, command: str, *, force: bool = False, argv: str = "",
                     option: str = "--out") -> OutputDir:
    """Check ``path`` as the output directory of ``command`` before any work (see the module docstring)."""
    if path is None or str(path).strip() == "":
        raise ConfigError(option, "must name a directory")
    p = Path(os.path.abspath(os.fspath(path)))
    if p.exists() and not p.is_dir():
        raise ConfigError(option, f"{path} exists and is not a directory")
    check_writable_path(p, option)
    previous = None
    if p.is_dir():
        try:
            entries = list(p.iterdir())
        except OSError as exc:
            raise ConfigError(option, f"cannot read {path}: {exc.strerror}") from None
        if entries:
            previous = read_manifest(p)
            if previous is None and not force:
                raise ConfigError(option, f"{path} is not empty and was not made by `auvguide {command}`; "
                                          "choose a new or empty directory, or pass --force")
            if previous is not None and previous["command"] != command and not force:
                raise ConfigError(option, f"{path} holds the output of `auvguide {previous['command']}`, not of "
                                          f"`auvguide {command}`; choose another directory, or pass --force")
    return OutputDir(path=p, command=command, argv=argv, force=force, previous=previous)


@contextmanager
def staged_output(out_dir: str | Path, command: str = "output", *, force: bool = True) -> Iterator[Path]:
    """``with staged_output(out_dir) as tmp:`` write into ``tmp``; moved into ``out_dir`` when the block
    ends without an error, left as it was otherwise (the older interface; new code calls
    :func:`check_output_dir` before its work and then :meth:`OutputDir.staged`)."""
    od = check_output_dir(out_dir, command, force=force)
    with od.staged() as tmp:
        yield tmp
