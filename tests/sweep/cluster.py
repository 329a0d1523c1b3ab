"""Real Dask clusters on 127.0.0.1 for the sweep tests: a ``dask scheduler`` and ``dask worker``
processes (optionally TLS with certificates made here), and loopback servers that are not Dask."""

from __future__ import annotations

import datetime as dt
import ipaddress
import json
import os
import shutil
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path


def dask_cmd(kind: str) -> list[str]:
    exe = shutil.which("dask")
    if exe:
        return [exe, kind]
    module = {"scheduler": "distributed.cli.dask_scheduler", "worker": "distributed.cli.dask_worker"}[kind]
    return [sys.executable, "-m", module]


def stop(procs: list[subprocess.Popen]) -> None:
    """Workers first, then the scheduler; SIGTERM, then SIGKILL after 20 s."""
    for p in reversed(procs):
        if p.poll() is None:
            p.terminate()
    for p in reversed(procs):
        try:
            p.wait(timeout=20)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


class Cluster:
    """A scheduler on 127.0.0.1 (random port, no dashboard) and ``n_workers`` single-threaded workers.

    ``tls``: a :class:`Certificates`; the scheduler and the workers then speak ``tls://`` with
    certificates signed by its CA.
    """

    def __init__(self, tmp: Path, n_workers: int = 1, tls: "CertFiles | None" = None, timeout_s: float = 90):
        self.dir = tmp
        self.logs = tmp / "dask-logs"
        self.logs.mkdir(parents=True, exist_ok=True)
        env = {**os.environ, "MPLBACKEND": "Agg", "DASK_DISTRIBUTED__WORKER__DAEMON": "False"}
        sched_file = tmp / "scheduler.json"
        tls_args = (["--protocol", "tls", "--tls-ca-file", str(tls.ca), "--tls-cert", str(tls.server_cert),
                     "--tls-key", str(tls.server_key)] if tls else [])
        self.scheduler = subprocess.Popen(
            [*dask_cmd("scheduler"), "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
             "--scheduler-file", str(sched_file), *tls_args],
            stdout=open(self.logs / "scheduler.out", "w"), stderr=subprocess.STDOUT, env=env, cwd=tmp)
        self.procs = [self.scheduler]
        try:
            deadline = time.monotonic() + timeout_s
            while not sched_file.exists() or not sched_file.read_text().strip():
                assert self.scheduler.poll() is None, (self.logs / "scheduler.out").read_text()
                assert time.monotonic() < deadline, "scheduler did not start"
                time.sleep(0.1)
            self.address = json.loads(sched_file.read_text())["address"]
            assert self.address.startswith(("tls" if tls else "tcp") + "://127.0.0.1:"), self.address
            worker_tls = (["--tls-ca-file", str(tls.ca), "--tls-cert", str(tls.worker_cert),
                           "--tls-key", str(tls.worker_key)] if tls else [])
            for i in range(n_workers):
                self.procs.append(subprocess.Popen(
                    [*dask_cmd("worker"), self.address, "--host", "127.0.0.1", "--nworkers", "1", "--nthreads", "1",
                     "--no-dashboard", "--local-directory", str(tmp / f"w{i}"), "--death-timeout", "20",
                     *worker_tls],
                    stdout=open(self.logs / f"worker{i}.out", "w"), stderr=subprocess.STDOUT, env=env, cwd=tmp))
            self._wait_for_workers(n_workers, tls, deadline)
        except BaseException:
            stop(self.procs)
            raise

    def _wait_for_workers(self, n: int, tls, deadline: float) -> None:
        import distributed

        security = tls.client_security() if tls else None
        with distributed.Client(self.address, timeout=30, security=security) as client:
            client.wait_for_workers(n, timeout=max(1.0, deadline - time.monotonic()))
            # Import the task in every worker now, so that no test's timing includes it.
            import importlib

            client.run(importlib.import_module, "auvguide.sweep.testing")

    def log(self) -> str:
        return "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(self.logs.glob("*.out")))

    def stop(self) -> None:
        stop(self.procs)


class CertFiles:
    """The PEM files of a TLS cluster: the CA, and a certificate and key per role."""

    def __init__(self, ca, server_cert, server_key, worker_cert, worker_key, client_cert, client_key):
        self.ca, self.server_cert, self.server_key = Path(ca), Path(server_cert), Path(server_key)
        self.worker_cert, self.worker_key = Path(worker_cert), Path(worker_key)
        self.client_cert, self.client_key = Path(client_cert), Path(client_key)

    def client_security(self):
        from distributed.security import Security

        return Security(tls_ca_file=str(self.ca), tls_client_cert=str(self.client_cert),
                        tls_client_key=str(self.client_key), require_encryption=True)


class Certificates(CertFiles):
    """A CA and certificates for 127.0.0.1 (scheduler, worker, client), PEM files in ``tmp``; and
    ``other_ca``, a CA that signed none of them."""

    def __init__(self, tmp: Path):
        from cryptography import x509
        from cryptography.hazmat.primitives import hashes, serialization
        from cryptography.hazmat.primitives.asymmetric import ec
        from cryptography.x509.oid import NameOID

        tmp.mkdir(parents=True, exist_ok=True)
        now = dt.datetime.now(dt.timezone.utc)

        def name(cn):
            return x509.Name([x509.NameAttribute(NameOID.COMMON_NAME, cn)])

        def ca(cn):
            key = ec.generate_private_key(ec.SECP256R1())
            cert = (x509.CertificateBuilder().subject_name(name(cn)).issuer_name(name(cn))
                    .public_key(key.public_key()).serial_number(x509.random_serial_number())
                    .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=1))
                    .add_extension(x509.BasicConstraints(ca=True, path_length=None), critical=True)
                    .sign(key, hashes.SHA256()))
            return key, cert

        def write(path, *objs):
            data = b""
            for o in objs:
                if isinstance(o, x509.Certificate):
                    data += o.public_bytes(serialization.Encoding.PEM)
                else:
                    data += o.private_bytes(serialization.Encoding.PEM, serialization.PrivateFormat.PKCS8,
                                            serialization.NoEncryption())
            path.write_bytes(data)
            return path

        ca_key, ca_cert = ca("auvguide test CA")
        self.ca = write(tmp / "ca.pem", ca_cert)
        _, other = ca("some other CA")
        self.other_ca = write(tmp / "other-ca.pem", other)
        for role in ("server", "worker", "client"):
            key = ec.generate_private_key(ec.SECP256R1())
            cert = (x509.CertificateBuilder().subject_name(name(f"auvguide-{role}")).issuer_name(ca_cert.subject)
                    .public_key(key.public_key()).serial_number(x509.random_serial_number())
                    .not_valid_before(now - dt.timedelta(minutes=5)).not_valid_after(now + dt.timedelta(days=1))
                    .add_extension(x509.SubjectAlternativeName([x509.DNSName("localhost"),
                                                                x509.IPAddress(ipaddress.ip_address("127.0.0.1"))]),
                                   critical=False)
                    .sign(ca_key, hashes.SHA256()))
            setattr(self, f"{role}_cert", write(tmp / f"{role}.pem", cert))
            setattr(self, f"{role}_key", write(tmp / f"{role}.key", key))

class SilentServer:
    """A TCP server on 127.0.0.1 that accepts connections and never answers (not a Dask scheduler)."""

    def __init__(self, greeting: bytes = b""):
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(16)
        self.port = self.sock.getsockname()[1]
        self.greeting = greeting
        self.conns: list[socket.socket] = []
        self._stop = False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        self.sock.settimeout(0.2)
        while not self._stop:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                continue
            self.conns.append(conn)
            if self.greeting:
                try:
                    conn.sendall(self.greeting)
                except OSError:
                    pass

    def close(self) -> None:
        self._stop = True
        self.thread.join(5)
        for c in self.conns:
            c.close()
        self.sock.close()


def free_port() -> int:
    """A loopback port nobody listens on (bound and released)."""
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]
