"""The study storage of ``auvguide tune``: ``DIR/trials.jsonl``, an append-only journal.

One JSON object per line, appended, flushed and ``fsync``-ed before the tune goes on:

* ``{"event": "ask", "law", "trial", "params"}`` when a trial's runs are submitted;
* ``{"event": "tell", "law", "trial", "params", "state", "values", "reason", "values_if_valid",
  "system_attrs", "cpu_s"}`` when it is finished (``state`` ``"complete"`` or ``"invalid"``).

A process killed with SIGKILL loses at most the line it was writing: :meth:`TrialLog.load` drops a
last line without its newline (and truncates the file there, so the next append starts clean). An
``ask`` without its ``tell`` is a trial the killed process left running: it is reported as
interrupted and never counted as finished. On resume each law's Optuna study is rebuilt in memory
from the told trials (parameters, values, and the sampler's system attributes such as the NSGA-II
generation), so the search continues from where it stopped and no finished trial is evaluated again.

Why not Optuna's RDB storage on SQLite: it costs about 60 ms of CPU per trial in the tuning process
(measured with NSGA-II, 200 trials, 3 objectives), on the same two cores the simulations need,
against under 1 ms for an in-memory study and one appended line.
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path
from typing import Any


def _jsonable(v: Any) -> Any:
    if isinstance(v, float) and not math.isfinite(v):
        return str(v)
    if isinstance(v, dict):
        return {str(k): _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    return v


class TrialLog:
    """Append-only trial journal (module docstring)."""

    def __init__(self, path: Path):
        self.path = Path(path)

    def load(self) -> list[dict]:
        """All complete records, in order; a torn last line is dropped and cut off the file."""
        if not self.path.exists():
            return []
        data = self.path.read_bytes()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            with self.path.open("r+b") as fh:
                fh.truncate(end)
                fh.flush()
                os.fsync(fh.fileno())
        out = []
        for i, line in enumerate(data[:end].splitlines()):
            if not line.strip():
                continue
            try:
                out.append(json.loads(line))
            except ValueError:
                raise ValueError(f"{self.path}: line {i + 1} is not a JSON record") from None
        return out

    def append(self, record: dict) -> None:
        line = (json.dumps(_jsonable(record), separators=(",", ":")) + "\n").encode("utf-8")
        with self.path.open("ab") as fh:
            fh.write(line)
            fh.flush()
            os.fsync(fh.fileno())


def trial_state(records: list[dict], law: str) -> tuple[list[dict], list[dict], int]:
    """``(told records, interrupted ask records, next trial number)`` of ``law``."""
    asks: dict[int, dict] = {}
    told: list[dict] = []
    told_ids: set[int] = set()
    for r in records:
        if r.get("law") != law:
            continue
        if r.get("event") == "ask":
            asks[int(r["trial"])] = r
        elif r.get("event") == "tell":
            told.append(r)
            told_ids.add(int(r["trial"]))
    interrupted = [a for n, a in sorted(asks.items()) if n not in told_ids]
    nxt = max([*asks, *told_ids], default=-1) + 1
    return told, interrupted, nxt
