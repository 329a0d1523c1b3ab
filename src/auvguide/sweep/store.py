"""The results directory of a sweep: a Parquet dataset written as runs finish.

Layout of ``DIR``::

    DIR/sweep.json              manifest: the spec, the scenario digest, the task, the run count
    DIR/runs/part-*.parquet     one row per finished run; each part written to a hidden temporary
                                file and renamed into place (atomic), so a killed sweep leaves only
                                whole parts and loses at most the runs not yet flushed. Part names
                                sort in the order they were written (UTC time of the writing
                                session, then a sequence number)
    DIR/.lock                   held (``flock``) by the sweep writing to DIR

Columns: ``run_id``, ``law``, ``seed``, ``param.<dotted path>`` (float64) for every override,
``metric.<name>`` (float64) for every metric a task returned, ``status`` (``ok``/``failed``),
``error`` (text or null), ``wall_time_s`` (the task call), ``worker`` (host:pid).
Parts written at different times may hold different metric columns (a part of failed runs has
none): read the dataset with :func:`load_results`, which unifies them. A run re-run after a failure
(``--resume --retry-failed``) has several rows; the newest (last part in name order) is its result.
"""

from __future__ import annotations

import json
import os
import re
import uuid
from datetime import datetime, timedelta, timezone
from pathlib import Path
from typing import Any, Iterable, Mapping

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from auvguide.core.errors import AuvguideError, ConfigError

PARAM_PREFIX = "param."
METRIC_PREFIX = "metric."
FIXED_COLUMNS = ("run_id", "law", "seed")
TAIL_COLUMNS = ("status", "error", "wall_time_s", "worker")
_TYPES = {
    "run_id": pa.string(),
    "law": pa.string(),
    "seed": pa.int64(),
    "status": pa.string(),
    "error": pa.string(),
    "wall_time_s": pa.float64(),
    "worker": pa.string(),
}
MANIFEST = "sweep.json"
FORMAT_VERSION = 1
_STAMP_FORMAT = "%Y%m%dT%H%M%S%f"
_PART_TIME = re.compile(r"^part-(\d{8}T\d{12})-")


def flatten(record: Mapping[str, Any]) -> dict[str, Any]:
    """A worker record (nested params/metrics) as one flat row."""
    row = {k: record[k] for k in FIXED_COLUMNS}
    row.update({PARAM_PREFIX + k: float(v) for k, v in record["params"].items()})
    row.update({METRIC_PREFIX + k: float(v) for k, v in record["metrics"].items()})
    row.update({k: record[k] for k in TAIL_COLUMNS})
    return row


def _ordered(columns: Iterable[str]) -> list[str]:
    cols = set(columns)
    params = sorted(c for c in cols if c.startswith(PARAM_PREFIX))
    metrics = sorted(c for c in cols if c.startswith(METRIC_PREFIX))
    return [c for c in FIXED_COLUMNS if c in cols] + params + metrics + [c for c in TAIL_COLUMNS if c in cols]


def records_table(records: list[Mapping[str, Any]]) -> pa.Table:
    """Records as an Arrow table with the fixed column types (params and metrics float64)."""
    rows = [flatten(r) for r in records]
    names = _ordered({k for row in rows for k in row})
    arrays = [pa.array([row.get(name) for row in rows], type=_TYPES.get(name, pa.float64())) for name in names]
    return pa.Table.from_arrays(arrays, names=names)


class ResultStore:
    """Reads and appends the Parquet parts of one sweep directory."""

    def __init__(self, root: str | Path):
        self.root = Path(root)
        self.runs_dir = self.root / "runs"
        self._seq = 0
        self._lock_fh = None
        self._stamp: str | None = None  # set at the first write (see _session_stamp)

    # -- parts ---------------------------------------------------------------------------------
    def parts(self) -> list[Path]:
        if not self.runs_dir.is_dir():
            return []
        return sorted(p for p in self.runs_dir.glob("part-*.parquet"))

    def has_results(self) -> bool:
        return bool(self.parts())

    def finished_ids(self) -> set[str]:
        """Run ids already written (ok or failed)."""
        ids: set[str] = set()
        for p in self.parts():
            ids.update(pq.read_table(p, columns=["run_id"]).column("run_id").to_pylist())
        return ids

    def latest_status(self) -> dict[str, str]:
        """Run id -> status (``ok`` / ``failed``) of its newest row."""
        latest: dict[str, str] = {}
        for p in self.parts():
            t = pq.read_table(p, columns=["run_id", "status"])
            latest.update(zip(t.column("run_id").to_pylist(), t.column("status").to_pylist()))
        return latest

    def latest_errors(self) -> dict[str, str]:
        """Run id -> error text, for the runs whose newest row is ``failed`` (in write order)."""
        latest: dict[str, str | None] = {}
        for p in self.parts():
            t = pq.read_table(p, columns=["run_id", "status", "error"])
            for rid, status, error in zip(t.column("run_id").to_pylist(), t.column("status").to_pylist(),
                                          t.column("error").to_pylist()):
                latest.pop(rid, None)  # re-insert: dict order is the order of the newest rows
                latest[rid] = (error or "failed") if status != "ok" else None
        return {rid: e for rid, e in latest.items() if e is not None}

    def _session_stamp(self) -> str:
        """Unique per store object (UTC time, pid, random tag), so a later session never overwrites a
        part, and later than every part already there, so name order is write order even if the clock
        was set back between sessions (the writer lock keeps sessions apart)."""
        now = datetime.now(timezone.utc).replace(tzinfo=None)
        times = [m.group(1) for p in self.parts() if (m := _PART_TIME.match(p.name))]
        if times and max(times) >= now.strftime(_STAMP_FORMAT):
            now = datetime.strptime(max(times), _STAMP_FORMAT) + timedelta(microseconds=1)
        return f"{now.strftime(_STAMP_FORMAT)}-{os.getpid()}-{uuid.uuid4().hex[:8]}"

    def write(self, records: list[Mapping[str, Any]]) -> Path | None:
        """Write one part atomically (temporary file, fsync, rename); None for no records."""
        if not records:
            return None
        self.runs_dir.mkdir(parents=True, exist_ok=True)
        if self._stamp is None:
            self._stamp = self._session_stamp()
        self._seq += 1
        final = self.runs_dir / f"part-{self._stamp}-{self._seq:06d}.parquet"
        tmp = self.runs_dir / f".{final.name}.tmp"
        table = records_table(records)
        with open(tmp, "wb") as fh:
            pq.write_table(table, fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)
        return final

    def remove_temporaries(self) -> int:
        """Delete leftovers of parts that were being written when a sweep was killed."""
        n = 0
        if self.runs_dir.is_dir():
            for p in self.runs_dir.glob(".part-*.tmp"):
                p.unlink(missing_ok=True)
                n += 1
        return n

    # -- manifest ------------------------------------------------------------------------------
    def read_manifest(self) -> dict[str, Any] | None:
        path = self.root / MANIFEST
        if not path.exists():
            return None
        return json.loads(path.read_text(encoding="utf-8"))

    def write_manifest(self, manifest: Mapping[str, Any]) -> None:
        self.root.mkdir(parents=True, exist_ok=True)
        path = self.root / MANIFEST
        tmp = self.root / f".{MANIFEST}.tmp"
        tmp.write_text(json.dumps(manifest, indent=2, sort_keys=True, default=str) + "\n", encoding="utf-8")
        os.replace(tmp, path)

    # -- lock ----------------------------------------------------------------------------------
    def lock(self) -> None:
        """Take the directory's writer lock (released by :meth:`unlock` or when the process dies).

        A directory that cannot be created or written is a :class:`ConfigError` naming ``out``."""
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            fh = open(self.root / ".lock", "a+")
        except OSError as exc:
            raise ConfigError("out", f"cannot create or write {self.root}: {exc.strerror or exc}") from None
        try:
            import fcntl
        except ImportError:  # pragma: no cover - Windows: no lock
            self._lock_fh = fh
            return
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.close()
            raise AuvguideError(f"another sweep is writing to {self.root}") from None
        self._lock_fh = fh

    def unlock(self) -> None:
        if self._lock_fh is not None:
            try:
                import fcntl

                # Released explicitly: processes forked while it was held (a local pool's workers)
                # share the lock's file description, and closing this copy alone would not release it.
                fcntl.flock(self._lock_fh.fileno(), fcntl.LOCK_UN)
            except (ImportError, OSError):  # pragma: no cover - Windows: no lock
                pass
            self._lock_fh.close()
            self._lock_fh = None


def load_results(root: str | Path, *, all_rows: bool = False) -> pd.DataFrame:
    """The results of a sweep directory (or of its ``runs`` folder) as one DataFrame, one row per run.

    Parts are read in name order (write order) and unified (a column missing in a part is null
    there). A run with several rows (re-run with ``--retry-failed``) keeps its newest; ``all_rows``
    keeps every row, oldest first. Columns are ordered run_id, law, seed, params, metrics, status,
    error, wall_time_s, worker.
    """
    root = Path(root)
    store = ResultStore(root.parent if root.name == "runs" and not (root / "runs").is_dir() else root)
    parts = store.parts()
    if not parts:
        if not store.root.exists():
            raise ConfigError("DIR", f"no such sweep directory: {store.root}")
        raise ConfigError("DIR", f"{store.root} holds no sweep results (no runs/part-*.parquet)")
    table = pa.concat_tables([pq.read_table(p) for p in parts], promote_options="default")
    df = table.to_pandas()
    if not all_rows:
        df = df.drop_duplicates("run_id", keep="last").reset_index(drop=True)
    return df[_ordered(df.columns)]


def manifest_for(spec_manifest: Mapping[str, Any], n_runs: int) -> dict[str, Any]:
    from auvguide import __version__

    return {
        "format": FORMAT_VERSION,
        "auvguide": __version__,
        "updated": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        "n_runs": n_runs,
        "spec": dict(spec_manifest),
    }

