"""``auvguide sweep --scheduler``: the address is checked before any work (exit 2), an unreachable or
wrong server fails fast with one line (exit 1), a scheduler killed mid-sweep ends the sweep with one
line (exit 1) and the finished runs are kept for ``--resume``, and ``tls://`` clusters with
certificates. Every cluster is real (``dask scheduler`` / ``dask worker`` processes on 127.0.0.1)."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from auvguide.cli.main import main
from auvguide.sweep import load_results
from tests.sweep.cluster import CertFiles, Certificates, Cluster, SilentServer, free_port
from tests.sweep.conftest import cli, write_scenario, write_spec

distributed = pytest.importorskip("distributed")


def _one_line(err: str) -> str:
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err and "Exception ignored" not in err, err
    return lines[0]


@pytest.fixture
def spec_file(tmp_path):
    write_scenario(tmp_path / "scenario.toml")
    return write_spec(tmp_path / "spec.toml", """
        laws = ["alos", "afxtlos"]
        seeds = 2
        [sweep.grid]
        "guidance.k1" = [0.5, 1]
        """)


@pytest.mark.parametrize("address, says", [
    ("notaurl", "no port"),
    ("foo://127.0.0.1:8786", "unsupported scheme 'foo'"),
    ("http://127.0.0.1:8786", "unsupported scheme 'http'"),
    ("tcp://127.0.0.1:99999", "must be an integer in 1..65535"),
    ("tcp://127.0.0.1:notaport", "must be an integer in 1..65535"),
    ("tcp://127.0.0.1:0", "must be an integer in 1..65535"),
    ("tcp://:8786", "no port"),
    ("tcp://bad host:8786", "is not a host name or IP address"),
    ("tcp://[::1:8786", "is not a scheduler address"),
    ("tcp://[nothex]:8786", "is not an IPv6 address"),
    ("", "must be a Dask scheduler address"),
])
def test_bad_scheduler_address_is_a_usage_error_before_any_work(tmp_path, spec_file, capsys, address, says):
    t0 = time.monotonic()
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler", address]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith("auvguide: error: scheduler: ") and says in line, line
    assert time.monotonic() - t0 < 5  # nothing was tried
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("extra, option", [
    (["--scheduler", "tcp://127.0.0.1:8786", "--tls-ca-file", "ca.pem"], "tls-ca-file"),
    (["--tls-cert", "c.pem"], "tls-cert"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "missing.pem"], "tls-ca-file"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "spec.toml"], "tls-ca-file"),
    (["--scheduler", "tls://127.0.0.1:8786"], "tls-ca-file"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "ca.pem"], "tls-cert"),  # Dask's TLS is mutual
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "ca.pem", "--tls-key", "ca.pem"], "tls-key"),
    (["--scheduler", "tls://127.0.0.1:8786", "--tls-ca-file", "ca.pem", "--tls-cert", "ca.pem"], "tls-cert"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--connect-timeout", "0"], "connect-timeout"),
    (["--scheduler", "tcp://127.0.0.1:8786", "--no-workers-timeout", "inf"], "no-workers-timeout"),
])
def test_bad_tls_options_are_usage_errors(tmp_path, spec_file, capsys, monkeypatch, extra, option):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ca.pem").write_text("-----BEGIN CERTIFICATE-----\nnot base64\n-----END CERTIFICATE-----\n")
    import dask

    no_tls_config = {"distributed.comm.tls.ca-file": None, "distributed.comm.tls.client.cert": None,
                     "distributed.comm.tls.client.key": None}
    with dask.config.set(no_tls_config):  # whatever a user's Dask config says
        assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), *extra]) == 2
    line = _one_line(capsys.readouterr().err)
    assert line.startswith(f"auvguide: error: {option}: "), line
    assert not (tmp_path / "out").exists()


def test_refused_scheduler_fails_at_once(tmp_path, spec_file, capsys):
    # Nobody listens: the OS refuses at once, so the sweep must not wait for its connect time-out.
    t0 = time.monotonic()
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler",
                 f"tcp://127.0.0.1:{free_port()}", "--connect-timeout", "60"]) == 1
    took = time.monotonic() - t0
    line = _one_line(capsys.readouterr().err)
    assert "cannot connect to the Dask scheduler at tcp://127.0.0.1:" in line and "refused" in line, line
    assert took < 20, took  # far below the 60 s time-out
    assert not (tmp_path / "out" / "runs").exists()


def test_unknown_host_fails_with_the_resolver_reason(tmp_path, spec_file, capsys):
    # ".invalid" never resolves (RFC 6761); the resolver answers locally, no traffic leaves the machine.
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler",
                 "tcp://no-such-host.invalid:8786"]) == 1
    line = _one_line(capsys.readouterr().err)
    assert "cannot resolve 'no-such-host.invalid'" in line, line


def test_a_port_that_does_not_answer_fails_after_the_connect_timeout(tmp_path, spec_file, capsys):
    # A listening socket whose accept queue is full: the kernel drops further SYNs, as a firewall that
    # drops packets would, so the connection neither succeeds nor is refused.
    import socket

    server = socket.socket()
    server.bind(("127.0.0.1", 0))
    server.listen(0)
    port = server.getsockname()[1]
    fill = []
    try:
        for _ in range(3):
            c = socket.socket()
            c.setblocking(False)
            try:
                c.connect(("127.0.0.1", port))
            except BlockingIOError:
                pass
            fill.append(c)
        time.sleep(0.2)
        t0 = time.monotonic()
        assert main(["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler",
                     f"tcp://127.0.0.1:{port}", "--connect-timeout", "2"]) == 1
        took = time.monotonic() - t0
    finally:
        for c in fill:
            c.close()
        server.close()
    line = _one_line(capsys.readouterr().err)
    assert line == (f"auvguide: error: cannot connect to the Dask scheduler at tcp://127.0.0.1:{port}: "
                    "no answer within 2 s")
    assert 1.9 <= took < 20, took


@pytest.mark.parametrize("greeting", [b"", b"HTTP/1.1 400 Bad Request\r\n\r\n" * 4])
def test_a_server_that_is_not_a_scheduler_fails_within_the_connect_timeout(tmp_path, spec_file, greeting):
    # Run as a user does, so that whatever the Dask client prints at interpreter exit is seen too.
    server = SilentServer(greeting)
    try:
        t0 = time.monotonic()
        r = cli("sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler",
                f"tcp://127.0.0.1:{server.port}", "--connect-timeout", "2", "--no-progress", timeout=90)
        took = time.monotonic() - t0
    finally:
        server.close()
    assert r.returncode == 1, r.stderr
    line = _one_line(r.stderr)
    assert f"at tcp://127.0.0.1:{server.port}" in line and "Dask scheduler" in line, line
    # 2 s to connect + about 1 s to close the failed client + interpreter start-up (a loaded machine).
    assert took < 40, took


def _kill_scheduler_mid_sweep(tmp_path, cluster: Cluster, victim=None, extra=()):
    write_scenario(tmp_path / "scenario.toml", synthetic="sleep_s = 0.25\n")
    spec = write_spec(tmp_path / "spec.toml", """
        laws = ["alos"]
        seeds = 40
        """)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "auvguide", "sweep", str(spec), "--out", str(out),
                             "--scheduler", cluster.address, "--chunksize", "1", "--flush-interval", "0.2",
                             "--no-progress", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    try:
        deadline = time.monotonic() + 90
        while not list((out / "runs").glob("part-*.parquet")):  # some runs are on disk
            assert proc.poll() is None, proc.communicate()
            assert time.monotonic() < deadline, "no part written"
            time.sleep(0.05)
        victim = victim or cluster.scheduler
        t_kill = time.monotonic()
        victim.send_signal(signal.SIGKILL if victim is cluster.scheduler else signal.SIGTERM)
        victim.wait(timeout=60)
        stdout, stderr = proc.communicate(timeout=60)  # it used to hang here for ever
        took = time.monotonic() - t_kill
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    return spec, out, proc.returncode, stdout, stderr, took


@pytest.mark.slow
def test_scheduler_killed_mid_sweep_ends_the_sweep_resumably(tmp_path):
    cluster = Cluster(tmp_path / "cluster", n_workers=1)
    try:
        spec, out, rc, stdout, stderr, took = _kill_scheduler_mid_sweep(tmp_path, cluster)
    finally:
        cluster.stop()
    assert rc == 1, (stdout, stderr)
    assert stderr.startswith("sweep: 40 runs to do (0 already done) on dask cluster"), stderr
    line = _one_line(stderr.split("\n", 1)[1])
    assert f"lost the connection to the Dask scheduler at {cluster.address}" in line, line
    assert "continue with --resume" in line and str(out / "runs") in line, line
    assert took < 30, took  # ended by the lost connection, not by a time-out
    kept = load_results(out, all_rows=True)
    assert 1 <= len(kept) < 40 and kept["run_id"].is_unique
    assert (kept["status"] == "ok").all()  # no run was blamed for the lost scheduler
    n_kept = int(line.split("the sweep stopped: ")[1].split(" of 40")[0])
    assert n_kept == len(kept)
    # Continue on the local pool: only the missing runs, each run once, the same metrics as a fresh sweep.
    r = cli("sweep", str(spec), "--out", str(out), "--resume", "--workers", "2", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith(f"40 runs: {40 - len(kept)} ok, 0 failed, {len(kept)} skipped")
    rows = load_results(out, all_rows=True)
    assert len(rows) == 40 and rows["run_id"].is_unique and (rows["status"] == "ok").all()
    fresh = tmp_path / "fresh"
    assert main(["sweep", str(spec), "--out", str(fresh), "--workers", "2", "--no-progress"]) == 0
    drop = ["wall_time_s", "worker"]
    a = rows.drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    b = load_results(fresh).drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.mark.slow
def test_a_cluster_left_without_workers_ends_the_sweep_resumably(tmp_path):
    # The scheduler stays up but its only worker is stopped: the queued calls would wait for ever.
    cluster = Cluster(tmp_path / "cluster", n_workers=1)
    try:
        spec, out, rc, stdout, stderr, took = _kill_scheduler_mid_sweep(
            tmp_path, cluster, victim=cluster.procs[1], extra=("--no-workers-timeout", "3"))
    finally:
        cluster.stop()
    assert rc == 1, (stdout, stderr)
    line = _one_line(stderr.split("\n", 1)[1])
    assert f"the Dask cluster at {cluster.address} has had no workers for " in line, line
    assert "(limit 3 s)" in line and "continue with --resume" in line, line
    assert 3 <= took < 40, took
    kept = load_results(out, all_rows=True)
    assert 1 <= len(kept) < 40 and kept["run_id"].is_unique and (kept["status"] == "ok").all()
    r = cli("sweep", str(spec), "--out", str(out), "--resume", "--workers", "2", "--no-progress")
    assert r.returncode == 0, r.stderr
    assert len(load_results(out, all_rows=True)) == 40


@pytest.fixture(scope="module")
def tls_cluster(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tls")
    certs = Certificates(tmp / "certs")
    cluster = Cluster(tmp, n_workers=1, tls=certs)
    try:
        yield cluster, certs
    finally:
        cluster.stop()


@pytest.mark.slow
def test_tls_scheduler_with_certificates(tmp_path, spec_file, tls_cluster, capsys):
    cluster, certs = tls_cluster
    assert cluster.address.startswith("tls://127.0.0.1:")
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "tls"), "--scheduler", cluster.address,
                 "--tls-ca-file", str(certs.ca), "--tls-cert", str(certs.client_cert),
                 "--tls-key", str(certs.client_key), "--no-progress"]) == 0
    assert f"on dask cluster {cluster.address}" in capsys.readouterr().out
    assert main(["sweep", str(spec_file), "--out", str(tmp_path / "local"), "--workers", "1", "--no-progress"]) == 0
    drop = ["wall_time_s", "worker"]
    a = load_results(tmp_path / "tls").drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    b = load_results(tmp_path / "local").drop(columns=drop).sort_values("run_id").reset_index(drop=True)
    assert len(a) == 8
    pd.testing.assert_frame_equal(a, b, check_exact=True)


@pytest.mark.slow
def test_tls_scheduler_from_the_dask_config(tmp_path, spec_file, tls_cluster):
    # No --tls-* option: the client takes its certificates from Dask's own configuration.
    cluster, certs = tls_cluster
    conf = tmp_path / "dask-config"
    conf.mkdir()
    (conf / "distributed.yaml").write_text(
        "distributed:\n  comm:\n    tls:\n"
        f"      ca-file: {certs.ca}\n      client:\n        cert: {certs.client_cert}\n"
        f"        key: {certs.client_key}\n", encoding="utf-8")
    r = cli("sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler", cluster.address,
            "--no-progress", env_extra={"DASK_CONFIG": str(conf)})
    assert r.returncode == 0, r.stderr
    assert len(load_results(tmp_path / "out")) == 8


@pytest.mark.slow
@pytest.mark.parametrize("case", ["certificate of another CA", "untrusted CA", "tcp to a tls scheduler"])
def test_tls_refusals_are_one_line(tmp_path, spec_file, tls_cluster, capsys, case):
    cluster, certs = tls_cluster
    args = ["sweep", str(spec_file), "--out", str(tmp_path / "out"), "--connect-timeout", "3"]
    if case == "certificate of another CA":  # the scheduler refuses this client
        other = Certificates(tmp_path / "other")
        args += ["--scheduler", cluster.address, "--tls-ca-file", str(certs.ca),
                 "--tls-cert", str(other.client_cert), "--tls-key", str(other.client_key)]
    elif case == "untrusted CA":
        args += ["--scheduler", cluster.address, "--tls-ca-file", str(certs.other_ca),
                 "--tls-cert", str(certs.client_cert), "--tls-key", str(certs.client_key)]
    else:
        args += ["--scheduler", cluster.address.replace("tls://", "tcp://")]
    t0 = time.monotonic()
    assert main(args) == 1
    assert time.monotonic() - t0 < 30
    line = _one_line(capsys.readouterr().err)
    assert cluster.address.split("://")[1] in line, line
    if case == "untrusted CA":
        assert "TLS handshake" in line and "CERTIFICATE_VERIFY_FAILED" in line.upper(), line
    elif case == "certificate of another CA":
        assert "refused this client's certificate" in line or "did not accept this client's certificate" in line, line
    else:
        assert "is the scheme tcp:// or tls:// right?" in line, line
    assert not (tmp_path / "out" / "runs").exists()


DOCS = Path(__file__).resolve().parents[2] / "docs" / "sweep.md"


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("openssl") is None, reason="needs the openssl command")
def test_the_documented_certificate_recipe_makes_a_working_tls_cluster(tmp_path, spec_file):
    # The recipe of docs/sweep.md, run as written; its files then secure a real scheduler and worker.
    recipe = DOCS.read_text(encoding="utf-8").split("<!-- tls-certificates -->", 1)[1]
    recipe = recipe.split("```bash\n", 1)[1].split("```", 1)[0]
    certs_dir = tmp_path / "certs"
    certs_dir.mkdir()
    r = subprocess.run(["bash", "-euo", "pipefail", "-c", recipe], cwd=certs_dir, capture_output=True, text=True,
                       timeout=60)
    assert r.returncode == 0, r.stderr
    c = certs_dir
    files = CertFiles(c / "ca.pem", c / "scheduler.pem", c / "scheduler.key", c / "worker.pem", c / "worker.key",
                      c / "client.pem", c / "client.key")
    cluster = Cluster(tmp_path / "cluster", n_workers=1, tls=files)
    try:
        r = cli("sweep", str(spec_file), "--out", str(tmp_path / "out"), "--scheduler", cluster.address,
                "--tls-ca-file", str(c / "ca.pem"), "--tls-cert", str(c / "client.pem"),
                "--tls-key", str(c / "client.key"), "--no-progress")
    finally:
        cluster.stop()
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("8 runs: 8 ok, 0 failed") and f"on dask cluster {cluster.address}" in r.stdout
