"""How the local pool starts its processes (executors.choose_start_method): forked from a sweep process
that runs no other thread, so that the workers start with what it loaded; from the fork server
otherwise. Each case runs in a fresh interpreter (the test process itself may run threads)."""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from auvguide.core.errors import ConfigError
from auvguide.sweep import LocalExecutor
from auvguide.sweep.executors import choose_start_method

ROOT = Path(__file__).resolve().parents[2]


def _script(tmp_path: Path, body: str) -> dict:
    src = tmp_path / "probe.py"
    src.write_text("import json, signal, sys, threading\n" + textwrap.dedent(body))
    r = subprocess.run([sys.executable, str(src)], capture_output=True, text=True, timeout=240, cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


def test_an_unknown_start_method_is_refused_at_once():
    with pytest.raises(ConfigError, match="start_method"):
        choose_start_method("vfork")
    with pytest.raises(ConfigError, match="start_method"):
        LocalExecutor(2, start_method="vfork")
    assert choose_start_method("spawn") == "spawn"


@pytest.mark.slow
def test_a_single_threaded_process_forks_its_pool_and_a_threaded_one_uses_the_fork_server(tmp_path):
    out = _script(tmp_path, """
        from auvguide.sweep import LocalExecutor
        from auvguide.sweep import testing
        from auvguide.sweep.executors import choose_start_method

        def main():
            seen = {"alone": choose_start_method()}
            signal.signal(signal.SIGTERM, lambda *a: None)  # the sweep process's own handler
            testing.PROBE_MARK = "loaded in the sweep process"
            with LocalExecutor(2) as ex:
                ex.start()
                probes = [ex.submit(testing.probe_worker).result() for _ in range(4)]
                seen["forked"] = {"method": ex.start_method, "description": ex.description, "probes": probes}
            stop = threading.Event()
            t = threading.Thread(target=stop.wait)
            t.start()
            try:
                seen["threaded"] = choose_start_method()
                with LocalExecutor(2, preload=["auvguide.sweep.testing"]) as ex:
                    probes = [ex.submit(testing.probe_worker).result() for _ in range(4)]
                    seen["served"] = {"method": ex.start_method, "probes": probes}
            finally:
                stop.set()
            seen["me"] = __import__("os").getpid()
            print(json.dumps(seen))

        if __name__ == "__main__":
            main()
        """)
    assert out["alone"] == "fork" and out["threaded"] == "forkserver"
    f, s = out["forked"], out["served"]
    assert f["method"] == "fork" and "fork" in f["description"] and s["method"] == "forkserver"
    for p in f["probes"]:
        # a copy of the sweep process: its loaded state, none of its signal handlers, Ctrl-C ignored
        assert p["ppid"] == out["me"] and p["mark"] == "loaded in the sweep process"
        assert (p["sigterm"], p["sigint"]) == ("default", "ignore")
    for p in s["probes"]:
        assert p["ppid"] != out["me"] and p["mark"] is None
        assert (p["sigterm"], p["sigint"]) == ("default", "ignore")
    assert len({p["pid"] for p in f["probes"]}) <= 2 and len({p["pid"] for p in s["probes"]}) <= 2


@pytest.mark.slow
def test_the_store_lock_is_released_while_forked_workers_live_on(tmp_path):
    # The workers of an executor that outlives run_sweep were forked while the sweep held its lock:
    # they share the lock's file description. The next sweep into the directory must not be refused.
    out = _script(tmp_path, """
        from auvguide.sweep import LocalExecutor, ResultStore, SweepSpec, run_sweep
        from auvguide.sweep.testing import TASK

        def main():
            spec = SweepSpec(scenario={"synthetic": {"steps": 20}}, laws=("alos",), seeds=tuple(range(6)), task=TASK)
            with LocalExecutor(2) as ex:
                a = run_sweep(spec, "out", executor=ex, chunksize=1)
                alive = [p.is_alive() for p in ex._pool._processes.values()]
                store = ResultStore("out")
                store.lock()  # refused ('another sweep is writing') if the lock were still held
                store.unlock()
                b = run_sweep(spec, "out", executor=ex, resume=True)
                print(json.dumps({"method": ex.start_method, "alive": alive, "ok": a.ok, "skipped": b.skipped}))

        if __name__ == "__main__":
            main()
        """)
    assert out["method"] == "fork" and out["alive"] and all(out["alive"])
    assert out["ok"] == 6 and out["skipped"] == 6


@pytest.mark.slow
def test_forked_and_fork_server_pools_give_the_same_metrics(tmp_path):
    out = _script(tmp_path, """
        from auvguide.sweep import DEFAULT_TASK, LocalExecutor, SweepSpec, load_results, run_sweep

        def main():
            spec = SweepSpec(scenario="paper/straight-v1", laws=("afxtlos",), seeds=(0, 1, 2, 3), task=DEFAULT_TASK)
            got = {}
            for method in ("fork", "forkserver"):
                with LocalExecutor(2, start_method=method, preload=["auvguide.scenarios.runner"]) as ex:
                    run_sweep(spec, method, executor=ex, chunksize=1)
                df = load_results(method).sort_values("run_id").reset_index(drop=True)
                got[method] = df[["run_id", *[c for c in df.columns if c.startswith("metric.")]]]
            # equal bit for bit, NaN where NaN (DataFrame.equals)
            print(json.dumps({"same": bool(got["fork"].equals(got["forkserver"])), "n": len(got["fork"])}))

        if __name__ == "__main__":
            main()
        """)
    assert out == {"same": True, "n": 4}
