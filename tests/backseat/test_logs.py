"""``RunLog`` written from two threads at once (the loop and the watchdog monitor)."""

from __future__ import annotations

import json
import threading

from auvguide.analysis.backseat_logs import load_run
from auvguide.backseat.logs import CYCLE_COLUMNS, RunLog

N = 4000


def _hammer(log: RunLog, name: str, barrier: threading.Barrier, errors: list) -> None:
    try:
        barrier.wait()
        for i in range(N):
            # records of very different sizes, some far beyond the text layer's 8 kB chunk
            pad = "x" * ((i * 7919) % 20000)
            log.event(i, i * 0.2, "hammer", thread=name, seq=i, pad=pad)
            log.raw(i, ">", f"$OMS,{i},{name},{pad[:300]}*00\r\n".encode())
            if name == "loop":
                log.cycle({"tick": i, "t": i * 0.2, "state": "active", "fins": pad[:50]})
            elif i % 97 == 0:
                log.flush()
    except BaseException as exc:  # noqa: BLE001 - reported by the test
        errors.append(exc)


def test_two_threads_hammering_the_log_write_whole_lines(tmp_path):
    log = RunLog(tmp_path, fsync=False)
    barrier = threading.Barrier(2)
    errors: list = []
    threads = [threading.Thread(target=_hammer, args=(log, n, barrier, errors)) for n in ("loop", "watchdog")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    log.close()
    assert errors == []
    lines = (tmp_path / "events.jsonl").read_text(encoding="utf-8").split("\n")
    assert lines[-1] == ""
    recs = [json.loads(line) for line in lines[:-1]]  # every line is one complete JSON object
    assert len(recs) == 2 * N
    for name in ("loop", "watchdog"):
        mine = [r for r in recs if r["thread"] == name]
        assert [r["seq"] for r in mine] == list(range(N))  # none lost, none doubled, in order
        assert all(len(r["pad"]) == (r["seq"] * 7919) % 20000 for r in mine)
    raw = (tmp_path / "raw.log").read_text().splitlines()
    assert len(raw) == 2 * N
    for r in raw:
        _, tick, _, line = r.split("\t")
        _, seq, name, pad = line[: -len("*00")].split(",")
        assert seq == tick and name in ("loop", "watchdog") and len(pad) == min(300, (int(seq) * 7919) % 20000)
    run = load_run(tmp_path)
    assert not run.dropped_partial_line and list(run.cycles["tick"]) == list(range(N))
    assert list(run.cycles.columns) == list(CYCLE_COLUMNS)


def test_a_late_write_from_the_watchdog_thread_after_close_is_dropped(tmp_path):
    # The monitor thread can still be writing when the run ends and the CLI closes the log.
    log = RunLog(tmp_path, fsync=False)
    stop = threading.Event()
    errors: list = []
    written = []

    def monitor():
        i = 0
        try:
            while not stop.is_set():
                log.event(i, 0.0, "watchdog", reason="loop_stalled", seq=i)
                log.raw(i, "x", b"$OMSTOP,0*00", "write failed")
                log.flush()
                written.append(i)
                i += 1
        except BaseException as exc:  # noqa: BLE001
            errors.append(exc)

    t = threading.Thread(target=monitor)
    t.start()
    while len(written) < 200:
        pass
    log.close()
    n_closed = len(written)
    while len(written) < n_closed + 200:  # it keeps writing after the close, without an error
        if errors:
            break
    stop.set()
    t.join()
    assert errors == []
    recs = [json.loads(line) for line in (tmp_path / "events.jsonl").read_text().splitlines()]
    assert [r["seq"] for r in recs] == list(range(len(recs)))
    assert n_closed - 1 <= len(recs) <= n_closed + 1
