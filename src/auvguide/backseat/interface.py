"""The text of ``auvguide backseat --interface``: every sentence read and written, with examples.

Examples are produced by the codec itself, so their checksums are right by construction.
"""

from __future__ import annotations

from auvguide.backseat.iver import (
    ACK, DVL, GPRMC, OJW, OMP, OMS, OMSTART, OMSTOP, OPI, OSD, OSI, Compass, format_message,
)


def _ex(msg) -> str:
    return format_message(msg).decode("ascii").rstrip()


def interface_text() -> str:
    rows_in = [
        ("$OSI", "state: fins (10 hex), mode, next wp, lat, lon (deg), speed (kn), dist to next, error state, "
                 "altimeter (ft), park time, mag. decl., mission, remaining time, true heading (deg), DFS (ft)",
         OSI(fins=(128, 128, 131, 131, 166), mode="A", next_wp=2, lat_deg=40.4245993, lon_deg=-86.9212,
             speed_kn=2.92, dist_to_next=42.5, error_state="N", altimeter_ft=19.69, park_time="P0",
             mag_decl_deg=-4.5, mission_name="field.mis", remaining_time=310.0, true_heading_deg=2.5,
             depth_dfs=6.56)),
        ("$C", "compass: heading, pitch, roll (deg), temperature (deg C), depth (ft); no commas",
         Compass(82.8, -3.89, -2.63, 20.3, 3.2)),
        ("$GPRMC", "NMEA RMC (ddmm.mmmmm); used only for logging (UVC folds GPS into $OSI)",
         GPRMC.from_degrees(40.4237, -86.9212, utc="153012.00", speed_kn=2.9, course_deg=88.0, date="120625")),
        ("$DVL", "body velocities vx, vy, vz (m/s), x/y distance, DFS, altitude (m): crab angles alpha, beta",
         DVL(1.482, 0.051, -0.012, 0.0, 0.0, 2.01, 5.99)),
        ("$OPI", "power: %, Wh, W, V, A, minutes, state C/D/F, leak", OPI(80.0, 400.0, 60.0, 28.5, -2.1, 400.0, "D", 0)),
        ("$ACK", "acknowledgement: message type (8 = OSD, 9 = OMS, 10 = OMP, ...), status (0 ok), error",
         ACK(8, 0, 0)),
    ]
    rows_out = [
        ("$OSD", "data request (G GPS, C compass, S state, P power, D DVL), every osd_every ticks",
         OSD(("G", "C", "S", "P", "D"))),
        ("$OMS", "oms mode: heading (deg), depth (m for Remote Helm >= 5, ft below), max pitch (deg), speed (kn), "
                 "timeout (s); every command_every ticks", OMS(2.5, 1.85, 20.0, 2.92, 5)),
        ("$OMP", "omp mode: yaw top, yaw bottom, pitch left, pitch right, motor bytes (0x80 neutral), 00, timeout (s)",
         OMP(fins=(136, 136, 120, 120, 188), timeout_s=5)),
        ("$OMSTOP", "safe action 'stop' / on_complete = 'stop'", OMSTOP(0)),
        ("$OMSTART", "start a frontseat mission (not sent by the driver; codec only)",
         OMSTART(0, 0, 0, 0, "field.mis", None)),
        ("$OJW", "jump to waypoint (codec only)", OJW(3)),
    ]
    out = ["auvguide backseat: Iver Remote Helm (UVC) NMEA, CR LF, checksum = XOR between '$' and '*'", "",
           "READ (UVC -> backseat):"]
    for name, desc, msg in rows_in:
        out += [f"  {name:<9} {desc}", f"            e.g. {_ex(msg)}"]
    out += ["", "WRITTEN (backseat -> UVC):"]
    for name, desc, msg in rows_out:
        out += [f"  {name:<9} {desc}", f"            e.g. {_ex(msg)}"]
    out += ["", "Lines that fail (non_ascii, no_start, truncated, checksum, unknown_id, malformed, absurd, overlong)",
            "are counted by reason, logged in raw.log with '!', and never stop the loop.",
            "Simulation only: with --lockstep the simulated frontseat answers each $OSD with $ACK,8,0,0 after the",
            "data of one period, and the driver starts its next tick on that acknowledgement."]
    return "\n".join(out)
