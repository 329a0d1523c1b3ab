"""``SimulationResult``: named, equal-length channels of a run, plus ``meta``, ``status``, ``t_complete``.

Channel names are fixed by ``docs/architecture.md`` (:data:`CHANNELS`, in the closed-loop kernel's
column order). Access: ``result["y_e"]`` or ``result.y_e``; ``result.to_dataframe()``;
``result.save(path)`` / ``SimulationResult.load(path)`` as Parquet (``.parquet``/``.pq``) or CSV
(``.csv``). Both formats keep ``meta`` (a JSON-able dict), ``status`` and ``t_complete``:

* Parquet: a JSON document under the schema metadata key ``b"auvguide"``;
* CSV: a first line ``# auvguide: <JSON>``, then the header and the rows (``%.17g``, exact round trip).

``status`` is ``"completed"``, ``"timeout"`` or ``"diverged"``; ``t_complete`` (s) is the time the
path was completed (the switch onto the extension past the last waypoint), NaN otherwise.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, Iterator, Mapping

import numpy as np

from auvguide.core.errors import ConfigError

CHANNELS = (
    "t",
    "u", "v", "w", "p", "q", "r",
    "x", "y", "z",
    "phi", "theta", "psi",
    "U",
    "delta_r", "delta_s", "n_rpm",
    "psi_d", "theta_d",
    "psi_ref", "theta_ref",
    "x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux",
    "k_active",
    "alpha", "beta",
    "Vc", "betaVc", "w_c",
)
N_CH = len(CHANNELS)
CH = {name: i for i, name in enumerate(CHANNELS)}
STATUSES = ("completed", "timeout", "diverged")
_META_KEY = b"auvguide"
_CSV_PREFIX = "# auvguide: "


def _json_default(o):
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return str(o)


class SimulationResult:
    """Equal-length float64 channels sampled every ``record_every`` base steps, with metadata.

    ``channels``: mapping name -> 1-D array (all the same length; extra channels beyond
    :data:`CHANNELS` are allowed and kept). ``meta``: JSON-able dict (scenario id, law, params, seed,
    options). ``status``: one of :data:`STATUSES`. ``t_complete`` (s): NaN unless completed.
    """

    __slots__ = ("_ch", "meta", "status", "t_complete", "_block")

    def __init__(self, channels: Mapping[str, Any], meta: Mapping[str, Any] | None = None,
                 status: str = "timeout", t_complete: float = math.nan):
        ch = {}
        n = None
        for name, arr in channels.items():
            a = np.asarray(arr, dtype=np.float64).reshape(-1)
            if n is None:
                n = a.size
            elif a.size != n:
                raise ConfigError("channels", f"channel {name!r} has {a.size} samples, expected {n}")
            a.flags.writeable = False
            ch[str(name)] = a
        if status not in STATUSES:
            raise ConfigError("status", f"must be one of {', '.join(STATUSES)}, got {status!r}")
        object.__setattr__(self, "_ch", ch)
        object.__setattr__(self, "_block", None)
        object.__setattr__(self, "meta", dict(meta or {}))
        object.__setattr__(self, "status", status)
        object.__setattr__(self, "t_complete", float(t_complete))

    @classmethod
    def from_record(cls, rec: np.ndarray, n: int, meta: Mapping[str, Any] | None = None, status: str = "timeout",
                    t_complete: float = math.nan) -> "SimulationResult":
        """The result whose channel ``CHANNELS[j]`` is ``rec[j, :n]`` (a read-only view, no copy): what
        the closed loop's record block holds. Same object as ``SimulationResult({name: rec[j, :n]})``,
        built without the per-channel checks (the block is float64 and its rows have one length)."""
        block = np.asarray(rec)
        if block.dtype != np.float64 or block.ndim != 2 or block.shape[0] != N_CH or not (0 <= n <= block.shape[1]):
            raise ConfigError("rec", f"must be a float64 ({N_CH}, >= {n}) block, got {block.dtype} {block.shape}")
        if status not in STATUSES:
            raise ConfigError("status", f"must be one of {', '.join(STATUSES)}, got {status!r}")
        view = block[:, :n]
        view.flags.writeable = False
        self = object.__new__(cls)
        object.__setattr__(self, "_ch", dict(zip(CHANNELS, view)))
        full = block.view()  # the whole record (C-contiguous), read-only, and the samples used
        full.flags.writeable = False
        object.__setattr__(self, "_block", (full, n) if full.flags.c_contiguous else None)
        object.__setattr__(self, "meta", dict(meta or {}))
        object.__setattr__(self, "status", status)
        object.__setattr__(self, "t_complete", float(t_complete))
        return self

    # --- access -------------------------------------------------------------------------------
    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self._ch[name]
        except KeyError:
            raise KeyError(f"no channel {name!r}; channels: {', '.join(self._ch)}") from None

    def __getattr__(self, name: str) -> np.ndarray:
        ch = object.__getattribute__(self, "_ch")
        if name in ch:
            return ch[name]
        raise AttributeError(name)

    def __setattr__(self, name, value):
        raise AttributeError("SimulationResult is immutable")

    def __contains__(self, name: object) -> bool:
        return name in self._ch

    def __iter__(self) -> Iterator[str]:
        return iter(self._ch)

    def __len__(self) -> int:
        """Number of recorded samples."""
        for a in self._ch.values():
            return int(a.size)
        return 0

    def keys(self):
        return self._ch.keys()

    @property
    def channels(self) -> tuple[str, ...]:
        return tuple(self._ch)

    @property
    def completed(self) -> bool:
        return self.status == "completed"

    def __repr__(self) -> str:
        law = self.meta.get("law", "?")
        return (f"SimulationResult(law={law!r}, status={self.status!r}, t_complete={self.t_complete:g}, "
                f"samples={len(self)}, channels={len(self._ch)})")

    def __eq__(self, other) -> bool:
        if not isinstance(other, SimulationResult):
            return NotImplemented
        if self.channels != other.channels or self.status != other.status:
            return False
        if not (self.t_complete == other.t_complete or (math.isnan(self.t_complete) and math.isnan(other.t_complete))):
            return False
        if json.dumps(self.meta, sort_keys=True, default=_json_default) != json.dumps(other.meta, sort_keys=True, default=_json_default):
            return False
        return all(np.array_equal(self._ch[k], other._ch[k], equal_nan=True) for k in self._ch)

    __hash__ = None  # type: ignore[assignment]

    # --- conversion and I/O ----------------------------------------------------------------------
    def to_dataframe(self):
        """A pandas DataFrame with one column per channel; ``df.attrs`` holds meta, status, t_complete."""
        import pandas as pd

        df = pd.DataFrame({k: np.array(v) for k, v in self._ch.items()})
        df.attrs.update({"meta": self.meta, "status": self.status, "t_complete": self.t_complete})
        return df

    def _header(self) -> str:
        return json.dumps({"meta": self.meta, "status": self.status,
                           "t_complete": None if math.isnan(self.t_complete) else self.t_complete},
                          default=_json_default, allow_nan=True)

    def save(self, path) -> Path:
        """Write to ``path``: Parquet for ``.parquet``/``.pq``, CSV for ``.csv``. Returns the path."""
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix in (".parquet", ".pq"):
            import pyarrow as pa
            import pyarrow.parquet as pq

            table = pa.table({k: pa.array(np.array(v), type=pa.float64()) for k, v in self._ch.items()})
            table = table.replace_schema_metadata({_META_KEY: self._header().encode()})
            pq.write_table(table, p)
        elif suffix == ".csv":
            with open(p, "w", encoding="utf-8", newline="") as f:
                f.write(_CSV_PREFIX + self._header() + "\n")
                self.to_dataframe().to_csv(f, index=False, float_format="%.17g")
        else:
            raise ConfigError("path", f"unknown result format {p.suffix!r}; use .parquet or .csv")
        return p

    @classmethod
    def _from_header(cls, channels, header: str | None) -> "SimulationResult":
        doc = json.loads(header) if header else {}
        tc = doc.get("t_complete")
        return cls(channels, meta=doc.get("meta", {}), status=doc.get("status", "timeout"),
                   t_complete=math.nan if tc is None else float(tc))

    @classmethod
    def load(cls, path) -> "SimulationResult":
        """Read a result written by :meth:`save` (format from the suffix)."""
        p = Path(path)
        suffix = p.suffix.lower()
        if suffix in (".parquet", ".pq"):
            import pyarrow.parquet as pq

            table = pq.read_table(p)
            md = table.schema.metadata or {}
            header = md.get(_META_KEY)
            channels = {name: table.column(name).to_numpy() for name in table.column_names}
            return cls._from_header(channels, header.decode() if header else None)
        if suffix == ".csv":
            import pandas as pd

            with open(p, encoding="utf-8") as f:
                first = f.readline()
                header = first[len(_CSV_PREFIX):] if first.startswith(_CSV_PREFIX) else None
                if header is None:
                    f.seek(0)
                df = pd.read_csv(f)
            return cls._from_header({c: df[c].to_numpy(dtype=float) for c in df.columns}, header)
        raise ConfigError("path", f"unknown result format {p.suffix!r}; use .parquet or .csv")
