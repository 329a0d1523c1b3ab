"""ROS bags (ROS 2 mcap/sqlite3 from ``auvguide ros bringup``, and ROS 1 ``.bag``) as backseat runs.

:func:`load_bag` turns a bag into the :class:`~auvguide.analysis.backseat_logs.BackseatRun` that
``auvguide analyze`` computes its per-leg tables from (``cycles`` with the ``cycles.csv`` column
names, ``events``, ``meta``), so a ROS run and a standalone backseat run are analysed the same way.
Read with the pure-Python ``rosbags`` library; ROS itself is not needed.

Topic map (role -> topic; :data:`DEFAULT_TOPIC_MAP`, leading ``/`` optional; pass your own for a bag
recorded under other names, e.g. a ROS 1 field system):

========== ================================= ===================================================
role       type                              used for
========== ================================= ===================================================
odometry   nav_msgs/Odometry                 x, y, z (ENU -> NED), phi, theta, psi, u, v, w, the
                                             DVL crab angles alpha, beta (backseat rule)
diagnostics diagnostic_msgs/DiagnosticArray  y_e, z_e, x_e, alpha_hat, beta_hat, Delta_h, Delta_v,
                                             aux, k_active, psi_d, theta_d, law (one per step,
                                             ``odom_stamp_ns`` names the odometry it answered)
status     diagnostic_msgs/DiagnosticArray   one row per driver cycle: tick, t, state, watchdog,
                                             command sent, and the setpoints and diagnostics the
                                             driver used (held ones included); optional: without
                                             it every guidance step is a row, ``t`` from the
                                             odometry stamps
========== ================================= ===================================================

Rows: with ``status``, one per driver cycle (exactly the backseat log's ``cycles.csv`` rows), the
guidance values joined through the odometry stamp, the horizontal position ``x, y`` the status's
(with the mission's navigation filter on: the guidance node's filtered position, as in
``cycles.csv``; ``x_raw, y_raw`` the frontseat's); events ``watchdog``, ``completed`` and ``end``
are derived from the status states.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from auvguide.analysis.backseat_logs import BackseatRun
from auvguide.core.errors import ConfigError

DEFAULT_TOPIC_MAP = {
    "odometry": "/odometry",
    "diagnostics": "/guidance/diagnostics",
    "status": "/frontseat/status",
}
"""The topics of ``auvguide ros bringup`` (docs/ros2.md)."""

DIAG_FLOATS = ("x_e", "y_e", "z_e", "alpha_hat", "beta_hat", "Delta_h", "Delta_v", "aux", "psi_d", "theta_d")


def is_bag(path) -> bool:
    """A ROS 2 bag directory (``metadata.yaml``) or a ROS 1 ``.bag`` file."""
    p = Path(path)
    if p.is_dir():
        return (p / "metadata.yaml").is_file()
    return p.is_file() and p.suffix == ".bag"


def _norm(t: str) -> str:
    return "/" + t.lstrip("/")


def _values(msg) -> dict:
    out = {}
    if not msg.status:
        return out
    st = msg.status[0]
    for kv in st.values:
        v = kv.value
        if v in ("True", "False"):
            out[kv.key] = int(v == "True")
            continue
        try:
            out[kv.key] = int(v)
        except ValueError:
            try:
                out[kv.key] = float(v)
            except ValueError:
                out[kv.key] = v
    out["_message"] = st.message
    return out


def _stamp(h) -> int:
    return int(h.stamp.sec) * 1_000_000_000 + int(h.stamp.nanosec)


def load_bag(path, topic_map: dict | None = None) -> BackseatRun:
    """Read a bag into a :class:`BackseatRun` (see the module docstring). ``ConfigError`` naming the
    bag when it is not readable or lacks the odometry/diagnostics topics."""
    from rosbags.highlevel import AnyReader

    from auvguide.ros import frames

    p = Path(path)
    tm = dict(DEFAULT_TOPIC_MAP)
    tm.update(topic_map or {})
    want = {role: _norm(t) for role, t in tm.items()}
    odom: dict[int, dict] = {}
    steps: dict[int, dict] = {}
    status: list[dict] = []
    try:
        reader = AnyReader([p])
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises its own errors for unreadable bags
        raise ConfigError("bag", f"{p}: not a readable ROS bag ({exc})") from None
    try:
        topics = {_norm(c.topic) for c in reader.connections}
        for role in ("odometry", "diagnostics"):
            if want[role] not in topics:
                raise ConfigError("bag", f"{p}: no {role} topic {want[role]} (topics: {', '.join(sorted(topics))}); "
                                         "pass a topic map")
        conns = [c for c in reader.connections if _norm(c.topic) in want.values()]
        for conn, t_ns, raw in reader.messages(connections=conns):
            topic = _norm(conn.topic)
            msg = reader.deserialize(raw, conn.msgtype)
            if topic == want["odometry"]:
                ps = msg.pose.pose.position
                q = msg.pose.pose.orientation
                tw = msg.twist.twist.linear
                x, y, z = frames.ned_from_enu(ps.x, ps.y, ps.z)
                phi, theta, psi = frames.ned_euler_from_quat_enu_flu(q.x, q.y, q.z, q.w)
                u, v, w = frames.frd_from_flu(tw.x, tw.y, tw.z)
                alpha, beta = frames.crab_from_body(u, v, w, phi, theta)
                odom[_stamp(msg.header)] = {"x": x, "y": y, "z": z, "phi": phi, "theta": theta, "psi": psi,
                                            "u": u, "v": v, "w": w, "alpha": alpha, "beta": beta}
            elif topic == want["diagnostics"]:
                d = _values(msg)
                if "odom_stamp_ns" in d and "psi_d" in d:
                    steps[int(d["odom_stamp_ns"])] = d
            elif topic == want.get("status"):
                d = _values(msg)
                d["_t_bag"] = t_ns
                status.append(d)
    finally:
        reader.close()
    rows = []
    if status:
        for s in status:
            r = {k: s.get(k) for k in ("tick", "t", "state", "watchdog", "watchdog_reason", "link_up", "fs_mode",
                                       "nav_age", "att_age", "cmd_mode", "cmd_heading", "cmd_depth", "cmd_speed",
                                       "lines_in", "lines_out", "garbage")}
            stamp = s.get("odom_stamp_ns")
            if isinstance(stamp, int):
                r.update(odom.get(stamp, {}))
                st = steps.get(stamp)
                if st is not None and r.get("state") in ("active", "completed"):
                    r.update({k: st.get(k) for k in DIAG_FLOATS})
                    r["k_active"] = st.get("k_active")
            # the horizontal position the driver logged (cycles.csv): with a [navigation] filter the
            # guidance node's filtered one (the odometry carries the frontseat's, x_raw / y_raw)
            r.update({k: s[k] for k in ("x", "y", "x_raw", "y_raw") if isinstance(s.get(k), float)})
            # what the driver used this cycle (held setpoints included), when the status carries it
            r.update({k: s[k] for k in (*DIAG_FLOATS, "k_active") if k in s})
            rows.append(r)
    else:
        t0 = min(steps) if steps else 0
        for i, stamp in enumerate(sorted(steps)):
            st = steps[stamp]
            r = {"tick": i, "t": (stamp - t0) * 1e-9,
                 "state": st.get("state") if st.get("watchdog") == "ok" else "tripped",
                 "watchdog": int(st.get("watchdog") != "ok"), "k_active": st.get("k_active")}
            r.update(odom.get(stamp, {}))
            r.update({k: st.get(k) for k in DIAG_FLOATS})
            rows.append(r)
    cycles = pd.DataFrame(rows)
    for c in ("tick", "t", "x", "y", "z", "y_e", "z_e", "alpha", "beta", "alpha_hat", "beta_hat", "k_active", "state",
              "watchdog"):
        if c not in cycles:
            cycles[c] = np.nan
    for c in cycles.columns:
        if c not in ("state", "watchdog_reason", "fs_mode", "cmd_mode"):
            cycles[c] = pd.to_numeric(cycles[c], errors="coerce")
    events = _events(cycles)
    law = next((s.get("law") for s in steps.values() if s.get("law")), None)
    mode = next((m for m in cycles.get("cmd_mode", pd.Series(dtype=object)).dropna() if isinstance(m, str)), None)
    meta = {"law": law, "mode": mode, "source": "rosbag", "topics": sorted(topics), "topic_map": want}
    return BackseatRun(p, cycles, events, meta, False)


def _events(c: pd.DataFrame) -> list:
    ev = []
    if not len(c):
        return ev
    tripped = c[c["watchdog"] == 1] if "watchdog" in c else c.iloc[0:0]
    if len(tripped):
        r = tripped.iloc[0]
        ev.append({"event": "watchdog", "tick": int(r["tick"]), "t": float(r["t"]),
                   "reason": r.get("watchdog_reason") if isinstance(r.get("watchdog_reason"), str) else "unknown"})
    done = c[c["state"] == "completed"]
    if len(done):
        r = done.iloc[0]
        ev.append({"event": "completed", "tick": int(r["tick"]), "t": float(r["t"])})
    last = c["state"].dropna()
    last = last.iloc[-1] if len(last) else None
    status = {"completed": "completed", "tripped": "watchdog", "stopped": "interrupted"}.get(last)
    if status is not None:
        ev.append({"event": "end", "status": status, "reason": f"last recorded state {last!r}",
                   "t": float(c["t"].iloc[-1])})
    return ev
