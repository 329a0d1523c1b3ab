"""The multi-rate closed loop: REMUS 100 + autopilots + guidance + waypoint switching.

Two layers:

* :func:`closed_loop_kernel`, one compiled function (numba; interpreted under ``AUVGUIDE_NO_JIT=1``)
  that takes the guidance law's kernel as a first-class function argument (numba specialises and
  caches the loop once per law) and runs the whole simulation with preallocated recording.
* :func:`simulate`, the Python driver: validates the frozen configs (:class:`SimConfig`,
  :class:`~auvguide.control.AutopilotConfig`, the switching policy, the current model), samples the
  current on the simulation grid *before* the run, calls the kernel and wraps the recorded arrays in
  a :class:`~auvguide.sim.result.SimulationResult`.

Time grid and rates (integer ticks, never float comparisons): tick ``i`` is ``t_i = i h``; the
loop computes the commands at ticks ``i = 0 .. n_ticks - 1`` (``n_ticks = round(t_max / h) + 1``,
as MSS's ``t = 0:h:T_final``) and integrates the plant over ``[t_i, t_i + h)`` with inputs and
current held (zero-order hold). Guidance runs when ``i % guidance_every == 0`` with
``dt = guidance_every h``; the observers, autopilots and propeller when ``i % autopilot_every == 0``
with ``dt = autopilot_every h``. Row ``j`` of the record is tick ``j record_every``: the state at
``t_i`` and the commands applied over ``[t_i, t_i + h)``.

Order of operations at a tick (``order="sampled"``, the default)::

    1. measure x_i (Euler angles from the quaternion in 13-state runs); true crab angles alpha, beta
    2. guidance tick: switch_kernel -> k, segment_kernel, law kernel -> psi_d, theta_d, diagnostics
       (with ``navigation``: first the sensors and the filter give the position they use; the
       law's fault-tolerant hold, when its params enable it, after the law kernel)
    3. autopilot tick: LOS observers (if enabled) update with the latest command and their *updated*
       angles become psi_ref/theta_ref (without an observer psi_ref = psi_d); desired rates;
       heading and pitch laws -> delta_r, delta_s; their integrals += dt wrap(angle - ref);
       propeller update
    4. plant step with ui = [delta_r, -s delta_s, n] (s = the model's stern-plane input sign, MSS: +1)
    5. stop events: divergence (non-finite state, speed, pitch, track error), path completion + run-on

``order="mss"`` replays MSS ``SIMremus100.m`` method 4 (the order of operations of its step i)::

    1. measure; 2. rudder from psi_ref, r_ref of the previous step (SMC integral updated with that
    psi_ref); 3. stern plane from theta_ref, theta_int; 4. guidance (ALOS3D with MSS switching);
    5. observers update (their outputs become next step's references; r_d clipped);
    6. (current from the pre-sampled arrays); 7. propeller ramp; 8. ui = [delta_r, -delta_s, n];
    9. plant step; 10. theta_int += h wrap(theta_i - theta_ref_updated)  (MSS uses the updated theta_d)

Config vector (``cfg``, layout ``CFG_*``), status codes ``STATUS_*`` and channel order
:data:`auvguide.sim.result.CHANNELS` are the kernel's interface.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from auvguide.control.autopilot import AutopilotConfig
from auvguide.control.heading import heading_kernel
from auvguide.control.observer import los_observer_kernel
from auvguide.control.pitch import pitch_pid_kernel
from auvguide.control.propeller import propeller_kernel
from auvguide.core.angles import wrap_scalar
from auvguide.core.errors import ConfigError
from auvguide.core.jit import HAVE_NUMBA, njit
from auvguide.guidance.base import _H_IDX, _V_IDX, DIAG_N, GuidanceLaw, get_law
from auvguide.guidance.los import THETA_D_MAX
from auvguide.navigation import simnav as _nav
from auvguide.navigation.simnav import (NV_DR_LIM, NV_DS_LIM, NV_HOLD_SAT, NV_HOLD_UNREL, NV_ON, NV_RECOVER, NV_THETA_LIM,
                                        NavSimConfig, nav_record_kernel, nav_tick_kernel)
from auvguide.paths.segment import SEG_N, track_errors_kernel
from auvguide.paths.switching import GEO_N, MssAcceptanceSphere, SwitchingPolicy, segment_table_kernel, switch_table_kernel
from auvguide.paths.waypoints import Waypoints, segment_kernel
from auvguide.sim.integrators import METHOD_RK4, METHODS, WORK_N, rk4_step_ned_kernel, step_kernel
from auvguide.sim.result import CH, CHANNELS, N_CH, SimulationResult
from auvguide.vehicles.crab import crab_angles_trig_kernel
from auvguide.vehicles.remus100 import P_S_IN, Remus100Params

# ----------------------------------------------------------------------------------------------
# kernel interface

CFG_H = 0  # base step h (s)
CFG_N_TICKS = 1  # number of ticks (max)
CFG_G_EVERY = 2  # guidance every n ticks
CFG_A_EVERY = 3  # autopilots every n ticks
CFG_REC_EVERY = 4  # record every n ticks
CFG_METHOD = 5  # integrator: sim.integrators METHOD_*
CFG_ORDER = 6  # 0 sampled, 1 MSS
CFG_RUN_ON = 7  # ticks to run after completion (< 0: do not stop on completion)
CFG_OBS_PSI = 8  # 1: yaw LOS observer on
CFG_OBS_THETA = 9  # 1: pitch LOS observer on
CFG_RATE_SRC = 10  # desired rate: 0 observer, 1 difference, 2 zero
CFG_CRAB = 11  # 1: pass the true crab angles to the law, 0: NaN
CFG_DIV_SPEED = 12  # divergence: |[u v w]| above (m/s)
CFG_DIV_PITCH = 13  # divergence: |theta| above (rad)
CFG_DIV_TRACK = 14  # divergence: |y_e| or |z_e| above (m)
CFG_PSI0 = 15  # initial yaw reference (rad)
CFG_THETA0 = 16  # initial pitch reference (rad)
CFG_N0 = 17  # initial propeller command (rpm)
CFG_N = 18

ORDERS = {"sampled": 0, "mss": 1}
RATE_SOURCES = {"observer": 0, "difference": 1, "zero": 2}

STATUS_TIMEOUT = 0
STATUS_COMPLETED = 1
STATUS_DIVERGED = 2
STATUS_NAMES = {STATUS_TIMEOUT: "timeout", STATUS_COMPLETED: "completed", STATUS_DIVERGED: "diverged"}

INFO_STATUS = 0
INFO_T_COMPLETE = 1
INFO_TICKS = 2  # plant steps taken
INFO_T_END = 3  # time of the last tick computed
INFO_K = 4  # final active segment
INFO_N_REC = 5  # rows recorded
INFO_DIVERGE_REASON = 6  # 0 none, 1 non-finite, 2 speed, 3 pitch, 4 track error
INFO_N = 7

# record columns (``sim.result.CHANNELS`` order; consecutive groups checked below)
R_T = CH["t"]
R_U = CH["u"]
R_X = CH["x"]
R_PHI = CH["phi"]
R_SPEED = CH["U"]
R_DR = CH["delta_r"]
R_PSI_D = CH["psi_d"]
R_PSI_REF = CH["psi_ref"]
R_DIAG = CH["x_e"]
R_K = CH["k_active"]
R_ALPHA = CH["alpha"]
R_VC = CH["Vc"]
for _first, _group in (("u", "u v w p q r"), ("x", "x y z"), ("phi", "phi theta psi"), ("delta_r", "delta_r delta_s n_rpm"),
                       ("psi_d", "psi_d theta_d"), ("psi_ref", "psi_ref theta_ref"),
                       ("x_e", "x_e y_e z_e alpha_hat beta_hat Delta_h Delta_v aux"), ("alpha", "alpha beta"),
                       ("Vc", "Vc betaVc w_c")):
    if tuple(CHANNELS[CH[_first]:CH[_first] + len(_group.split())]) != tuple(_group.split()):  # pragma: no cover
        raise ImportError(f"sim.result.CHANNELS changed: the loop expects {_group!r} from {_first!r}")

_NAV_XE_TRUE = _nav.NAV_CHANNELS.index("x_e_true")
_H0, _H1 = _H_IDX  # state entries the hold keeps per plane (guidance.base.apply_hold)
_V0, _V1 = _V_IDX

DIVERGE_REASONS = {0: "", 1: "non-finite state", 2: "speed limit", 3: "pitch limit", 4: "track-error limit"}


@njit
def quat_to_euler_kernel(eta, e1, e2, e3):
    """``(phi, theta, psi)`` of a unit quaternion (MSS ``q2euler``: from R(q); theta via a clamped asin)."""
    R32 = 2.0 * (e2 * e3 + eta * e1)
    R33 = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    R31 = 2.0 * (e1 * e3 - eta * e2)
    R21 = 2.0 * (e1 * e2 + eta * e3)
    R11 = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
    if R31 > 1.0:
        R31 = 1.0
    elif R31 < -1.0:
        R31 = -1.0
    return math.atan2(R32, R33), -math.asin(R31), math.atan2(R21, R11)


@njit
def euler_to_quat_kernel(phi, theta, psi):
    """Unit quaternion ``(eta, e1, e2, e3)`` (scalar first, eta >= 0) of zyx Euler angles."""
    cp = math.cos(0.5 * phi)
    sp = math.sin(0.5 * phi)
    ct = math.cos(0.5 * theta)
    st = math.sin(0.5 * theta)
    cy = math.cos(0.5 * psi)
    sy = math.sin(0.5 * psi)
    eta = cp * ct * cy + sp * st * sy
    e1 = sp * ct * cy - cp * st * sy
    e2 = cp * st * cy + sp * ct * sy
    e3 = cp * ct * sy - sp * st * cy
    if eta < 0.0:
        return -eta, -e1, -e2, -e3
    return eta, e1, e2, e3


@njit
def closed_loop_kernel(law, lp, s0, wpts, swp, P, cfg, hp, pp, prp, op_psi, op_theta, x0,
                       nav, nav_noise, nav_st, nav_rec, Vc, betaVc, w_c, rec, switch_ticks, x_end, info):
    """Run the closed loop (see the module docstring). Writes ``rec`` rows, ``switch_ticks``
    (``switch_ticks[j]`` = first tick at which segment ``j`` was active, -1 if never), the final state
    ``x_end`` and ``info`` (``INFO_*``). Returns the number of recorded rows.

    ``nav`` (layout ``navigation.simnav.NV_*``): the law's fault-tolerant hold options and limits and,
    when ``nav[NV_ON]`` is set, the navigation mode: at each guidance tick the sensors, dead
    reckoning and filter of :func:`~auvguide.navigation.simnav.nav_tick_kernel` (noise pre-drawn in
    ``nav_noise``, one row per guidance tick; state ``nav_st``) give the position handed to the
    guidance, recorded in ``nav_rec`` (``NAV_CHANNELS``, one column per record row)."""
    h = cfg[CFG_H]
    n_ticks = int(cfg[CFG_N_TICKS])
    g_every = int(cfg[CFG_G_EVERY])
    a_every = int(cfg[CFG_A_EVERY])
    r_every = int(cfg[CFG_REC_EVERY])
    method = int(cfg[CFG_METHOD])
    mss_order = cfg[CFG_ORDER] == 1.0
    run_on = int(cfg[CFG_RUN_ON])
    obs_psi = cfg[CFG_OBS_PSI] != 0.0
    obs_theta = cfg[CFG_OBS_THETA] != 0.0
    rate_src = int(cfg[CFG_RATE_SRC])
    div_speed = cfg[CFG_DIV_SPEED]
    div_pitch = cfg[CFG_DIV_PITCH]
    div_track = cfg[CFG_DIV_TRACK]
    s_in = P[P_S_IN]
    dt_g = g_every * h
    dt_a = a_every * h
    nx = x0.shape[0]
    quat = nx == 13
    n_wp = wpts.shape[0]
    last = n_wp - 1

    x = x0.copy()
    x_next = np.empty(nx)
    work = np.empty(WORK_N)
    ui = np.zeros(3)
    seg = np.empty(SEG_N)
    # the active segment's layout, computed when the segment changes (copied into seg every
    # guidance tick, so a law that writes into seg cannot change the next tick's segment)
    seg_k = -1
    seg_cache = np.empty(SEG_N)
    # the along-track geometry of every segment for the switching test, once per run
    geo = np.empty((n_wp - 1, GEO_N))
    segment_table_kernel(wpts, geo)
    # the held current's NED components (an RK4 step's first computation), kept while Vc[i] and
    # betaVc[i] repeat, bit for bit, the samples they were computed from (tick cur_k): compared as
    # int64 views, so a -0.0 after a 0.0 counts as a new sample
    Vc_bits = Vc.view(np.int64)
    beta_bits = betaVc.view(np.int64)
    cur_k = -1
    V_n = 0.0
    V_e = 0.0
    s = s0.copy()
    s_next = np.empty(s0.shape[0])
    diag = np.zeros(DIAG_N)
    pos = np.zeros(3)
    crab = np.zeros(2)
    for j in range(n_wp):
        switch_ticks[j] = -1.0

    # guidance output, references, controller states
    k = 0
    pending = 0
    psi_d = cfg[CFG_PSI0]
    theta_d = cfg[CFG_THETA0]
    psi_ref = psi_d
    theta_ref = theta_d
    r_obs = 0.0
    q_obs = 0.0
    psi_ref_prev = psi_ref
    theta_ref_prev = theta_ref
    psi_int = 0.0
    theta_int = 0.0
    n_rpm = cfg[CFG_N0]
    n_int = 0.0
    delta_r = 0.0
    delta_s = 0.0
    r_ref = 0.0
    q_ref = 0.0

    crab_on = cfg[CFG_CRAB] != 0.0
    nav_on = nav[NV_ON] != 0.0
    hold_unrel = nav[NV_HOLD_UNREL] != 0.0
    hold_sat = nav[NV_HOLD_SAT] != 0.0
    hold_any = hold_unrel or hold_sat
    # recovery ramp after a hold (GuidanceRunner + guidance.base.recover_gain): s since each plane's
    # last held step
    recover_s = nav[NV_RECOVER]
    since_h = math.inf
    since_v = math.inf
    g_idx = 0
    nav_ok = True
    sat_h = False
    sat_v = False
    a_cnt = 0
    g_cnt = 0
    r_cnt = 0
    alpha = 0.0
    beta = 0.0
    theta_dot = 0.0
    psi_dot = 0.0

    status = STATUS_TIMEOUT
    reason = 0
    t_complete = math.nan
    tick_complete = -1
    n_rec = 0
    ticks_done = 0
    t_end = 0.0
    for i in range(n_ticks):
        t = i * h
        t_end = t
        # 1. measure
        u = x[0]
        v = x[1]
        w = x[2]
        p = x[3]
        q = x[4]
        r = x[5]
        if quat:
            phi, theta, psi = quat_to_euler_kernel(x[9], x[10], x[11], x[12])
        else:
            phi = x[9]
            theta = x[10]
            psi = x[11]
        U = math.sqrt(u * u + v * v + w * w)
        # tick flags from counters (no integer division per tick)
        a_tick = a_cnt == 0
        g_tick = g_cnt == 0
        r_tick = r_cnt == 0
        a_cnt += 1
        if a_cnt == a_every:
            a_cnt = 0
        g_cnt += 1
        if g_cnt == g_every:
            g_cnt = 0
        r_cnt += 1
        if r_cnt == r_every:
            r_cnt = 0
        # the true crab angles are needed by the law (supplied) and the record only
        crab_tick = r_tick or (g_tick and crab_on)
        if crab_tick or a_tick:
            cph = math.cos(phi)
            sph = math.sin(phi)
            cth = math.cos(theta)
            if crab_tick:
                alpha, beta, U_v, U_h = crab_angles_trig_kernel(u, v, w, sph, cph, math.sin(theta), cth)
            if a_tick:
                theta_dot = q * cph - r * sph
                psi_dot = (q * sph + r * cph) / cth

        if mss_order and a_tick:
            # 2./3. autopilots on the references of the previous step
            delta_r = heading_kernel(hp, psi, psi_ref, r, psi_dot, r_ref, 0.0, psi_int)
            psi_int = psi_int + dt_a * wrap_scalar(psi - psi_ref)
            delta_s = pitch_pid_kernel(pp, theta, theta_ref, q, theta_dot, q_ref, w, theta_int)

        if g_tick:
            if nav_on:
                nav_ok = nav_tick_kernel(nav, nav_noise, nav_st, g_idx, x, u, v, w, phi, theta, psi, dt_g, pos)
                g_idx += 1
            else:
                pos[0] = x[6]
                pos[1] = x[7]
                pos[2] = x[8]
            if hold_any:
                # saturation seen since the last guidance tick (GuidanceLaw.step's ``saturated``)
                sat_h = hold_sat and abs(delta_r) >= nav[NV_DR_LIM]
                sat_v = hold_sat and (abs(theta_d) >= nav[NV_THETA_LIM] or abs(delta_s) >= nav[NV_DS_LIM])
            k, pending = switch_table_kernel(swp, wpts, geo, k, pending, pos[0], pos[1], pos[2])
            if switch_ticks[k] < 0.0:
                switch_ticks[k] = i
            if k >= last and tick_complete < 0:
                tick_complete = i
                t_complete = t
            if k != seg_k:
                segment_kernel(wpts, k, seg_cache)
                seg_k = k
            for j in range(SEG_N):
                seg[j] = seg_cache[j]
            if crab_on:
                crab[0] = alpha
                crab[1] = beta
            else:
                crab[0] = math.nan
                crab[1] = math.nan
            psi_d, theta_d = law(lp, s, seg, pos, crab, dt_g, s_next, diag)
            if hold_any:
                # the fault-tolerant hold (guidance.base.apply_hold): held entries keep their value;
                # after a hold, the recovery ramp scales a plane's update by min(1, since / recover_s)
                unrel = hold_unrel and not nav_ok
                held_h = unrel or sat_h
                held_v = unrel or sat_v
                if held_h:
                    s_next[_H0] = s[_H0]
                    s_next[_H1] = s[_H1]
                elif recover_s > 0.0 and since_h + dt_g < recover_s:
                    g = max(0.0, (since_h + dt_g) / recover_s)
                    s_next[_H0] = s[_H0] + g * (s_next[_H0] - s[_H0])
                    s_next[_H1] = s[_H1] + g * (s_next[_H1] - s[_H1])
                if held_v:
                    s_next[_V0] = s[_V0]
                    s_next[_V1] = s[_V1]
                elif recover_s > 0.0 and since_v + dt_g < recover_s:
                    g = max(0.0, (since_v + dt_g) / recover_s)
                    s_next[_V0] = s[_V0] + g * (s_next[_V0] - s[_V0])
                    s_next[_V1] = s[_V1] + g * (s_next[_V1] - s[_V1])
                since_h = 0.0 if held_h else since_h + dt_g
                since_v = 0.0 if held_v else since_v + dt_g
            for j in range(s.shape[0]):
                s[j] = s_next[j]

        if a_tick:
            # observers (or pass-through) -> references, desired rates
            if obs_psi:
                psi_o, r_obs = los_observer_kernel(op_psi, psi_ref, r_obs, psi_d, dt_a)
                psi_new = psi_o
            else:
                psi_new = psi_d
            if obs_theta:
                theta_o, q_obs = los_observer_kernel(op_theta, theta_ref, q_obs, theta_d, dt_a)
                theta_new = theta_o
            else:
                theta_new = theta_d
            if rate_src == 0:
                r_new = r_obs
                q_new = q_obs
            elif rate_src == 1:
                r_new = wrap_scalar(psi_new - psi_ref_prev) / dt_a if i > 0 else 0.0
                q_new = (theta_new - theta_ref_prev) / dt_a if i > 0 else 0.0
            else:
                r_new = 0.0
                q_new = 0.0
            psi_ref_prev = psi_new
            theta_ref_prev = theta_new
            if mss_order:
                # references for the next step; record the ones used at this step
                psi_used = psi_ref
                theta_used = theta_ref
                psi_ref = psi_new
                theta_ref = theta_new
                r_ref = r_new
                q_ref = q_new
            else:
                psi_ref = psi_new
                theta_ref = theta_new
                r_ref = r_new
                q_ref = q_new
                psi_used = psi_ref
                theta_used = theta_ref
                delta_r = heading_kernel(hp, psi, psi_ref, r, psi_dot, r_ref, 0.0, psi_int)
                psi_int = psi_int + dt_a * wrap_scalar(psi - psi_ref)
                delta_s = pitch_pid_kernel(pp, theta, theta_ref, q, theta_dot, q_ref, w, theta_int)
                theta_int = theta_int + dt_a * wrap_scalar(theta - theta_ref)
            n_rpm, n_int = propeller_kernel(prp, n_rpm, n_int, u, U, dt_a)
        else:
            psi_used = psi_ref
            theta_used = theta_ref

        # record
        if r_tick and n_rec < rec.shape[1]:
            rec[R_T, n_rec] = t
            for j in range(6):
                rec[R_U + j, n_rec] = x[j]
            rec[R_X, n_rec] = x[6]
            rec[R_X + 1, n_rec] = x[7]
            rec[R_X + 2, n_rec] = x[8]
            rec[R_PHI, n_rec] = phi
            rec[R_PHI + 1, n_rec] = theta
            rec[R_PHI + 2, n_rec] = psi
            rec[R_SPEED, n_rec] = U
            rec[R_DR, n_rec] = delta_r
            rec[R_DR + 1, n_rec] = delta_s
            rec[R_DR + 2, n_rec] = n_rpm
            rec[R_PSI_D, n_rec] = psi_d
            rec[R_PSI_D + 1, n_rec] = theta_d
            rec[R_PSI_REF, n_rec] = psi_used
            rec[R_PSI_REF + 1, n_rec] = theta_used
            for j in range(DIAG_N):
                rec[R_DIAG + j, n_rec] = diag[j]
            rec[R_K, n_rec] = k
            rec[R_ALPHA, n_rec] = alpha
            rec[R_ALPHA + 1, n_rec] = beta
            rec[R_VC, n_rec] = Vc[i]
            rec[R_VC + 1, n_rec] = betaVc[i]
            rec[R_VC + 2, n_rec] = w_c[i]
            if nav_on:
                nav_record_kernel(nav_st, nav_rec, n_rec)
                # the true track errors from the segment the guidance flies (NAV_CHANNELS' last three)
                xe_t, ye_t, ze_t = track_errors_kernel(seg, x[6], x[7], x[8])
                nav_rec[_NAV_XE_TRUE, n_rec] = xe_t
                nav_rec[_NAV_XE_TRUE + 1, n_rec] = ye_t
                nav_rec[_NAV_XE_TRUE + 2, n_rec] = ze_t
            n_rec += 1

        # stop after the run-on time (the tick that reaches it is recorded, not integrated)
        if tick_complete >= 0 and run_on >= 0 and i >= tick_complete + run_on:
            status = STATUS_COMPLETED
            break

        # 4. plant step
        ui[0] = delta_r
        ui[1] = -s_in * delta_s
        ui[2] = n_rpm
        if method == METHOD_RK4:
            if cur_k < 0 or Vc_bits[i] != Vc_bits[cur_k] or beta_bits[i] != beta_bits[cur_k]:
                cur_k = i
                V_n = Vc[i] * math.cos(betaVc[i])
                V_e = Vc[i] * math.sin(betaVc[i])
            rk4_step_ned_kernel(x, ui, V_n, V_e, w_c[i], P, h, x_next, work)
        else:
            step_kernel(method, x, ui, Vc[i], betaVc[i], w_c[i], P, h, x_next, work)
        ticks_done += 1
        if mss_order and a_tick:
            theta_int = theta_int + dt_a * wrap_scalar(theta - theta_ref)

        # 5. divergence
        bad = 0
        for j in range(nx):
            if not math.isfinite(x_next[j]):
                bad = 1
        if bad == 0:
            if math.sqrt(x_next[0] ** 2 + x_next[1] ** 2 + x_next[2] ** 2) > div_speed:
                bad = 2
            else:
                if quat:
                    _, th_n, _ = quat_to_euler_kernel(x_next[9], x_next[10], x_next[11], x_next[12])
                else:
                    th_n = x_next[10]
                if abs(th_n) > div_pitch:
                    bad = 3
                elif abs(diag[1]) > div_track or abs(diag[2]) > div_track:
                    bad = 4
        if bad != 0:
            status = STATUS_DIVERGED
            reason = bad
            for j in range(nx):
                x_end[j] = x_next[j]
            break
        for j in range(nx):
            x[j] = x_next[j]

    if status == STATUS_TIMEOUT and tick_complete >= 0:
        status = STATUS_COMPLETED
    if status != STATUS_DIVERGED:
        for j in range(nx):
            x_end[j] = x[j]
    info[INFO_STATUS] = status
    info[INFO_T_COMPLETE] = t_complete
    info[INFO_TICKS] = ticks_done
    info[INFO_T_END] = t_end
    info[INFO_K] = k
    info[INFO_N_REC] = n_rec
    info[INFO_DIVERGE_REASON] = reason
    return n_rec


# ----------------------------------------------------------------------------------------------
# Compilation: one cached machine-code loop for every law.
#
# Passed as a plain dispatcher, a law makes numba specialise the loop on the *dispatcher type*, whose
# cache key contains a per-process UUID: every process would recompile (~5-8 s) and append a new
# entry to the on-disk cache (numba issue #6264). Compiling the loop once for an explicit signature in
# which the law is a first-class ``FunctionType`` of the guidance-kernel signature gives one cached
# loop that calls any law through a function pointer; the law kernels themselves compile (and cache)
# for that signature on first use.

_LOOP_READY = False


def loop_signature():
    """The numba signature of :func:`closed_loop_kernel` (law as a first-class FunctionType)."""
    from numba import types

    a1 = types.float64[::1]
    a2 = types.float64[:, ::1]
    law_t = types.FunctionType(types.UniTuple(types.float64, 2)(a1, a1, a1, a1, a1, types.float64, a1, a1))
    return types.int64(law_t, a1, a1, a2, a1, a1, a1, a1, a1, a1, a1, a1, a1, a1, a2, a1, a2,
                       a1, a1, a1, a2, a1, a1, a1)


class _LawPointer:
    """A law kernel as the loop's first-class function argument, its machine-code address looked
    up once. Passing the dispatcher itself makes numba resolve its compile result on every call
    (typing and unboxing the argument, ~0.2 ms a run); this object carries the FunctionType
    (``_numba_type_``) and the address (the ``__wrapper_address__`` protocol) instead."""

    __slots__ = ("_numba_type_", "_address", "kernel")

    def __init__(self, kernel, law_type):
        from numba.experimental.function_type import _get_wrapper_address

        self.kernel = kernel  # keeps the compiled library alive
        self._numba_type_ = law_type
        self._address = _get_wrapper_address(kernel, law_type.signature)

    def __wrapper_address__(self):
        return self._address


_LAW_POINTERS: dict[int, "_LawPointer"] = {}


def law_argument(kernel):
    """What the compiled loop is given for a law kernel: a :class:`_LawPointer` (made once per
    kernel), or the kernel itself without numba."""
    if not HAVE_NUMBA or not hasattr(kernel, "get_compile_result"):
        return kernel
    ptr = _LAW_POINTERS.get(id(kernel))
    if ptr is None or ptr.kernel is not kernel:
        ptr = _LAW_POINTERS[id(kernel)] = _LawPointer(kernel, loop_signature().args[0])
    return ptr


def compiled_loop():
    """The closed-loop kernel ready to call: compiled (or loaded from the cache) for
    :func:`loop_signature` on first use; the plain Python function under ``AUVGUIDE_NO_JIT=1``."""
    global _LOOP_READY
    if HAVE_NUMBA and not _LOOP_READY:
        closed_loop_kernel.compile(loop_signature())
        closed_loop_kernel.disable_compile()
        _LOOP_READY = True
    return closed_loop_kernel


# ----------------------------------------------------------------------------------------------
# Python driver

INITIAL_HEADINGS = ("path", "zero")


def _ticks(field_name: str, period: float, h: float) -> int:
    try:
        pv = float(period)
    except (TypeError, ValueError):
        raise ConfigError(field_name, f"must be a number (s), got {period!r}") from None
    if not math.isfinite(pv) or pv <= 0:
        raise ConfigError(field_name, f"must be finite and > 0 (s), got {period!r}")
    n = pv / h
    nr = round(n)
    if nr < 1 or abs(n - nr) > 1e-9 * max(1.0, n):
        raise ConfigError(field_name, f"{pv:g} s is not an integer multiple of the base step h = {h:g} s")
    return int(nr)


@dataclass(frozen=True)
class SimConfig:
    """Loop settings (SI units).

    * ``h`` (s): base step (MSS 0.05). ``t_max`` (s): hard stop.
    * ``integrator``: ``"rk4"`` (MSS Euler-angle runs), ``"euler"`` or ``"quat"`` (MSS unit-quaternion
      step; the state then has 13 entries).
    * ``guidance_period`` / ``autopilot_period`` (s): integer multiples of ``h`` (paper 0.1 s = 10 Hz;
      MSS: every step, ``h``). ``record_every``: record every n-th tick (int >= 1).
    * ``order``: ``"sampled"`` or ``"mss"`` (module docstring).
    * ``run_on`` (s, >= 0): time simulated after the path is completed; ``None`` = do not stop at
      completion (run to ``t_max``).
    * ``initial_heading``: ``"path"`` (along the first segment, MSS), ``"zero"`` or a number (rad);
      ``initial_speed`` (m/s, surge ``u``); ``initial_position`` (NED, m; ``None`` = first waypoint).
    * ``supply_crab``: pass the true crab angles to every law (``fxtlos`` needs them; others ignore them).
    * divergence limits: ``max_speed`` (m/s), ``max_pitch`` (rad), ``max_track_error`` (m, |y_e| or |z_e|).
    """

    h: float = 0.05
    t_max: float = 600.0
    integrator: str = "rk4"
    guidance_period: float = 0.1
    autopilot_period: float = 0.1
    record_every: int = 2
    order: str = "sampled"
    run_on: float | None = 0.0
    initial_heading: Any = "path"
    initial_speed: float = 0.0
    initial_position: tuple | None = None
    supply_crab: bool = True
    max_speed: float = 10.0
    max_pitch: float = math.radians(80.0)
    max_track_error: float = 1000.0

    def __post_init__(self):
        try:
            h = float(self.h)
        except (TypeError, ValueError):
            raise ConfigError("h", f"must be a number (s), got {self.h!r}") from None
        if not math.isfinite(h) or h <= 0:
            raise ConfigError("h", f"must be finite and > 0 (s), got {self.h!r}")
        object.__setattr__(self, "h", h)
        try:
            tm = float(self.t_max)
        except (TypeError, ValueError):
            raise ConfigError("t_max", f"must be a number (s), got {self.t_max!r}") from None
        if not math.isfinite(tm) or tm <= 0:
            raise ConfigError("t_max", f"must be finite and > 0 (s), got {self.t_max!r}")
        object.__setattr__(self, "t_max", tm)
        if self.integrator not in METHODS:
            raise ConfigError("integrator", f"must be one of {', '.join(sorted(METHODS))}, got {self.integrator!r}")
        _ticks("guidance_period", self.guidance_period, h)
        _ticks("autopilot_period", self.autopilot_period, h)
        if isinstance(self.record_every, bool) or not isinstance(self.record_every, (int, np.integer)) or self.record_every < 1:
            raise ConfigError("record_every", f"must be an integer >= 1, got {self.record_every!r}")
        if self.order not in ORDERS:
            raise ConfigError("order", f"must be one of {', '.join(ORDERS)}, got {self.order!r}")
        if self.run_on is not None:
            try:
                ro = float(self.run_on)
            except (TypeError, ValueError):
                raise ConfigError("run_on", f"must be a number (s) or None, got {self.run_on!r}") from None
            if not math.isfinite(ro) or ro < 0:
                raise ConfigError("run_on", f"must be finite and >= 0 (s), got {self.run_on!r}")
        ih = self.initial_heading
        if isinstance(ih, str):
            if ih not in INITIAL_HEADINGS:
                raise ConfigError("initial_heading", f"must be 'path', 'zero' or an angle (rad), got {ih!r}")
        else:
            try:
                ihv = float(ih)
            except (TypeError, ValueError):
                raise ConfigError("initial_heading", f"must be 'path', 'zero' or an angle (rad), got {ih!r}") from None
            if not math.isfinite(ihv):
                raise ConfigError("initial_heading", f"must be finite, got {ih!r}")
        for name in ("initial_speed",):
            v = getattr(self, name)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ConfigError(name, f"must be a number (m/s), got {v!r}") from None
            if not math.isfinite(fv) or fv < 0:
                raise ConfigError(name, f"must be finite and >= 0 (m/s), got {v!r}")
        if self.initial_position is not None:
            p0 = np.asarray(self.initial_position, dtype=float).reshape(-1)
            if p0.shape != (3,) or not np.all(np.isfinite(p0)):
                raise ConfigError("initial_position", f"must be a finite NED 3-vector (m), got {self.initial_position!r}")
        for name in ("max_speed", "max_pitch", "max_track_error"):
            v = getattr(self, name)
            try:
                fv = float(v)
            except (TypeError, ValueError):
                raise ConfigError(name, f"must be a number, got {v!r}") from None
            if math.isnan(fv) or fv <= 0:
                raise ConfigError(name, f"must be > 0 (inf allowed), got {v!r}")
        if not self.max_pitch < 0.5 * math.pi:
            raise ConfigError("max_pitch", f"must be < pi/2 rad (Euler singularity), got {self.max_pitch!r}")

    @property
    def n_ticks(self) -> int:
        return int(round(self.t_max / self.h)) + 1

    @property
    def guidance_every(self) -> int:
        return _ticks("guidance_period", self.guidance_period, self.h)

    @property
    def autopilot_every(self) -> int:
        return _ticks("autopilot_period", self.autopilot_period, self.h)

    @classmethod
    def mss_demo(cls, **kw) -> "SimConfig":
        """MSS ``SIMremus100`` method 4: h = 0.05 s, 1400 s, RK4, everything every step, MSS order,
        psi_0 along the first segment, u_0 = 1 m/s, record every 20th step (1 Hz, as the reference CSV)."""
        base = dict(h=0.05, t_max=1400.0, integrator="rk4", guidance_period=0.05, autopilot_period=0.05,
                    record_every=20, order="mss", run_on=None, initial_heading="path", initial_speed=1.0)
        base.update(kw)
        return cls(**base)


def _resolve_law(law) -> GuidanceLaw:
    if isinstance(law, GuidanceLaw):
        return law
    if isinstance(law, str):
        return get_law(law)
    raise ConfigError("law", f"must be a GuidanceLaw or a registered law name, got {law!r}")


@dataclass(frozen=True)
class LoopPlan:
    """A validated closed-loop setup, ready to run for many disturbance draws.

    Built by :func:`prepare_loop` (all validation, the kernel's parameter vectors and the run's
    metadata); :func:`run_plan` then only samples the current, runs the compiled loop and wraps the
    record. :func:`simulate` is ``run_plan(prepare_loop(...), rng)``. Repeated runs of one plan
    (Monte-Carlo seeds) skip the per-run validation and conversion.
    """

    law: GuidanceLaw
    current: Any
    h: float
    n_ticks: int
    n_rec_max: int
    n_waypoints: int
    #: kernel arguments after the law (templates: never written; copied per run where the kernel writes)
    args: tuple
    meta: dict
    #: the navigation mode (:class:`~auvguide.navigation.simnav.NavSimConfig`) or None (true position)
    navigation: Any = None
    #: guidance period (s) and initial position (m) (for the navigation mode's per-run arrays)
    dt_g: float = 0.0
    p0: tuple = (0.0, 0.0, 0.0)


def prepare_loop(
    waypoints,
    law,
    law_params=None,
    *,
    config: SimConfig | None = None,
    autopilot: AutopilotConfig | None = None,
    switching: SwitchingPolicy | None = None,
    current=None,
    vehicle: Remus100Params | None = None,
    navigation: NavSimConfig | None = None,
) -> LoopPlan:
    """Validate a closed-loop setup into a :class:`LoopPlan` (arguments as :func:`simulate`)."""
    from auvguide.environment.currents import NoCurrent
    from auvguide.paths.switching import AcceptanceSphere

    cfg = config if config is not None else SimConfig()
    if not isinstance(cfg, SimConfig):
        raise ConfigError("config", f"must be a SimConfig, got {type(cfg).__name__}")
    ap = autopilot if autopilot is not None else AutopilotConfig.paper()
    if not isinstance(ap, AutopilotConfig):
        raise ConfigError("autopilot", f"must be an AutopilotConfig, got {type(ap).__name__}")
    gl = _resolve_law(law)
    params = law_params if law_params is not None else gl.default_params()
    if not isinstance(params, gl.params_type):
        raise ConfigError("law_params", f"{gl.name} expects {gl.params_type.__name__}, got {type(params).__name__}")
    wp = waypoints if isinstance(waypoints, Waypoints) else Waypoints(waypoints)
    if switching is None:
        switching = MssAcceptanceSphere() if cfg.order == "mss" else AcceptanceSphere(R=4.0)
    if not isinstance(switching, SwitchingPolicy):
        raise ConfigError("switching", f"must be a SwitchingPolicy, got {type(switching).__name__}")
    switching.validate_for(wp)
    veh = vehicle if vehicle is not None else Remus100Params()
    if not isinstance(veh, Remus100Params):
        raise ConfigError("vehicle", f"must be Remus100Params, got {type(veh).__name__}")
    cur = current if current is not None else NoCurrent()
    if not hasattr(cur, "sample"):
        raise ConfigError("current", f"must be a current model with sample(n, h, rng), got {type(cur).__name__}")
    if navigation is not None and not isinstance(navigation, NavSimConfig):
        raise ConfigError("navigation", f"must be a NavSimConfig or None, got {type(navigation).__name__}")

    n_ticks = cfg.n_ticks
    pts = wp.points
    if cfg.initial_position is None:
        p0 = pts[0].copy()
    else:
        p0 = np.asarray(cfg.initial_position, dtype=float).reshape(3)
    if cfg.initial_heading == "path":
        psi0 = float(math.atan2(pts[1, 1] - pts[0, 1], pts[1, 0] - pts[0, 0]))
    elif cfg.initial_heading == "zero":
        psi0 = 0.0
    else:
        psi0 = float(cfg.initial_heading)
    x0 = np.zeros(13 if cfg.integrator == "quat" else 12)
    x0[0] = float(cfg.initial_speed)
    x0[6:9] = p0
    if cfg.integrator == "quat":
        x0[9:13] = euler_to_quat_kernel(0.0, 0.0, psi0)
    else:
        x0[11] = psi0

    kcfg = np.zeros(CFG_N)
    kcfg[CFG_H] = cfg.h
    kcfg[CFG_N_TICKS] = n_ticks
    kcfg[CFG_G_EVERY] = cfg.guidance_every
    kcfg[CFG_A_EVERY] = cfg.autopilot_every
    kcfg[CFG_REC_EVERY] = cfg.record_every
    kcfg[CFG_METHOD] = METHODS[cfg.integrator]
    kcfg[CFG_ORDER] = ORDERS[cfg.order]
    kcfg[CFG_RUN_ON] = -1 if cfg.run_on is None else int(round(float(cfg.run_on) / cfg.h))
    kcfg[CFG_OBS_PSI] = 1.0 if ap.psi_observer is not None else 0.0
    kcfg[CFG_OBS_THETA] = 1.0 if ap.theta_observer is not None else 0.0
    kcfg[CFG_RATE_SRC] = RATE_SOURCES[ap.desired_rate]
    kcfg[CFG_CRAB] = 1.0 if cfg.supply_crab else 0.0
    kcfg[CFG_DIV_SPEED] = cfg.max_speed
    kcfg[CFG_DIV_PITCH] = cfg.max_pitch
    kcfg[CFG_DIV_TRACK] = cfg.max_track_error
    kcfg[CFG_PSI0] = psi0
    kcfg[CFG_THETA0] = 0.0
    kcfg[CFG_N0] = ap.propeller.n0

    dummy_obs = np.array([1.0, 1.0, 0.0, math.inf])
    op_psi = ap.psi_observer.to_kernel() if ap.psi_observer is not None else dummy_obs
    op_theta = ap.theta_observer.to_kernel() if ap.theta_observer is not None else dummy_obs
    s0 = gl.initial_state(params).to_kernel()
    # the law's fault-tolerant hold (limits with the driver's round-off margin) and the navigation mode
    nav_v = _nav.hold_vector(params, ap.heading.delta_max * (1.0 - 1e-9), ap.pitch.delta_max * (1.0 - 1e-9),
                             THETA_D_MAX * (1.0 - 1e-9))
    dt_g = cfg.guidance_every * cfg.h
    n_rec_max = (n_ticks - 1) // cfg.record_every + 1
    if navigation is not None:
        # valid arrays of the plan's own seed (run_plan makes them per run; the template keeps the shapes)
        nav_tail = _nav.run_arrays(navigation, _nav.plan_vector(navigation, nav_v, dt_g), navigation.seed,
                                   _nav.n_guidance_ticks(n_ticks, cfg.guidance_every), dt_g, p0, n_rec_max)
    else:
        nav_tail = (nav_v, np.zeros((0, _nav.NOISE_N)), np.zeros(1), np.zeros((_nav.NAV_CH, 0)))
    args = tuple(_arr(a) for a in (
        params.to_kernel(), s0, pts, switching.to_kernel(), veh.to_kernel(), kcfg, ap.heading.to_kernel(),
        ap.pitch.to_kernel(), ap.propeller.to_kernel(), op_psi, op_theta, x0) + nav_tail)
    meta = {
        "law": gl.name,
        "law_params": _params_dict(params),
        "switching": {"policy": getattr(switching, "name", type(switching).__name__), **_params_dict(switching)},
        "sim": _params_dict(cfg),
        "autopilot": _autopilot_dict(ap),
        "current": {"type": type(cur).__name__, **_params_dict(cur, skip_arrays=True)},
        "waypoints": pts.tolist(),
        "psi0": psi0,
    }
    if navigation is not None:
        meta["navigation"] = _params_dict(navigation)
    return LoopPlan(law=gl, current=cur, h=cfg.h, n_ticks=n_ticks, n_rec_max=n_rec_max, n_waypoints=wp.n,
                    args=args, meta=meta, navigation=navigation, dt_g=dt_g, p0=tuple(float(c) for c in p0))


# kernel arguments the loop writes into (copied per run): the guidance state s0 (index 1) and x0 (11);
# the navigation arguments (12-15) are made per run by run_plan (never written without navigation)
_WRITTEN_ARGS = (1, 11)
_NAV_ARG = 12


@njit
def _all_finite_kernel(a):
    """True when every entry of the 1-D float64 ``a`` is finite (one pass, no temporary)."""
    for v in a:
        if not math.isfinite(v):
            return False
    return True


@njit
def _all_finite3_kernel(a, b, c):
    """:func:`_all_finite_kernel` of three arrays in one call."""
    return _all_finite_kernel(a) and _all_finite_kernel(b) and _all_finite_kernel(c)


def sample_current(plan: LoopPlan, rng: np.random.Generator | None = None) -> tuple[np.ndarray, ...]:
    """The current of one run of ``plan`` drawn with ``rng``: ``(Vc, betaVc, w_c)`` on the plan's
    ``n_ticks`` base steps, checked finite, C-contiguous float64 (what :func:`run_plan` passes to
    the loop, which only reads them)."""
    n_ticks = plan.n_ticks
    series = plan.current.sample(n_ticks, plan.h, rng)
    if len(series) == 3 and all(type(a) is np.ndarray and a.dtype == np.float64 and a.shape == (n_ticks,)
                                and a.flags.c_contiguous and a.flags.writeable for a in series):
        if _all_finite3_kernel(series[0], series[1], series[2]):  # what the built-in models return
            return tuple(series)
    cur = []
    for name, a in zip(("current.Vc", "current.betaVc", "current.w_c"), series):
        a = np.ascontiguousarray(a, dtype=np.float64)
        if a.shape != (n_ticks,) or not _all_finite_kernel(a):
            raise ConfigError(name, f"must be {n_ticks} finite values, got shape {a.shape}")
        if not a.flags.writeable:
            a = a.copy()
        cur.append(a)
    return tuple(cur)


def _run_compiled(plan: LoopPlan, args: list, cur) -> tuple:
    """The compiled loop on ``args`` (the plan's, written ones copied) and the current ``cur``:
    ``(rec, n_rec, switch_ticks, x_end, info)``."""
    rec = np.empty((N_CH, plan.n_rec_max))
    switch_ticks = np.empty(plan.n_waypoints)
    x_end = np.empty_like(args[11])
    info = np.zeros(INFO_N)
    n_rec = int(compiled_loop()(law_argument(plan.law.kernel), *args, *cur, rec, switch_ticks, x_end, info))
    return rec, n_rec, switch_ticks, x_end, info


def run_plan_block(plan: LoopPlan, current: tuple[np.ndarray, ...]) -> tuple[np.ndarray, int, str]:
    """The record of one run of ``plan`` (without the navigation mode) on ``current``, a series
    :func:`sample_current` returned for it (not checked again): ``(rec, n_rec, status)``, ``rec``
    the read-only ``(N_CH, n_rec_max)`` block whose first ``n_rec`` samples are the channels of
    ``run_plan(plan, current=current)``. What a Monte-Carlo task that keeps only metrics needs."""
    if plan.navigation is not None:
        raise ConfigError("plan", "run_plan_block runs plans without the navigation mode; use run_plan")
    args = list(plan.args)
    for j in _WRITTEN_ARGS:
        args[j] = args[j].copy()
    rec, n_rec, _, _, info = _run_compiled(plan, args, current)
    rec.flags.writeable = False
    return rec, n_rec, STATUS_NAMES[int(info[INFO_STATUS])]


def run_plan(plan: LoopPlan, rng: np.random.Generator | None = None, meta: dict | None = None, *,
             current: tuple[np.ndarray, ...] | None = None, nav_seed: int | None = None) -> SimulationResult:
    """Run ``plan`` once: sample the current with ``rng``, run the compiled loop, wrap the record.
    ``current``: a series :func:`sample_current` returned for this plan's current model and grid,
    used instead of drawing one (``rng`` is then unused); the loop does not write it.

    With the navigation mode, the sensor seed is ``nav_seed`` if given, else drawn from ``rng``
    (after the current), else the plan's ``NavSimConfig.seed``; the result then has the extra
    channels ``navigation.simnav.NAV_CHANNELS`` and ``meta["navigation"]`` the per-run sensor
    constants and fix counts."""
    if current is None:
        cur = sample_current(plan, rng)
    else:
        cur = tuple(current)
        if len(cur) != 3 or any(not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.shape != (plan.n_ticks,)
                                or not a.flags.c_contiguous or not a.flags.writeable for a in cur):
            raise ConfigError("current", f"must be sample_current's three float64 arrays of {plan.n_ticks} values")
    args = list(plan.args)
    for j in _WRITTEN_ARGS:
        args[j] = args[j].copy()
    nav = plan.navigation
    if nav is not None:
        if nav_seed is not None:
            if isinstance(nav_seed, bool) or not isinstance(nav_seed, (int, np.integer)) or nav_seed < 0:
                raise ConfigError("nav_seed", f"must be an integer >= 0, got {nav_seed!r}")
            seed = int(nav_seed)
        elif rng is not None and current is None:
            seed = int(rng.integers(0, 2 ** 63 - 1))
        else:
            seed = nav.seed
        args[_NAV_ARG:_NAV_ARG + 4] = _nav.run_arrays(nav, plan.args[_NAV_ARG], seed, plan.args[_NAV_ARG + 1].shape[0],
                                                      plan.dt_g, plan.p0, plan.n_rec_max)
    rec, n_rec, switch_ticks, x_end, info = _run_compiled(plan, args, cur)
    h = plan.h
    m = dict(plan.meta)
    m.update({
        "t_segment_start": [float(k) * h if k >= 0 else math.nan for k in switch_ticks],
        "t_end": float(info[INFO_T_END]),
        "steps": int(info[INFO_TICKS]),
        "k_final": int(info[INFO_K]),
        "diverge_reason": DIVERGE_REASONS[int(info[INFO_DIVERGE_REASON])],
        "x_end": x_end.tolist(),
    })
    if nav is not None:
        nv, st = args[_NAV_ARG], args[_NAV_ARG + 2]
        m["navigation"] = dict(m.get("navigation", {}), sensor_seed=seed, dvl_scale=float(nv[_nav.NV_SCALE]),
                               dvl_offset=nv[_nav.NV_OFFSET:_nav.NV_OFFSET + 3].tolist(),
                               heading_bias=float(nv[_nav.NV_BIAS]), fixes_accepted=int(st[_nav.D_N_ACC]),
                               fixes_rejected=int(st[_nav.D_N_REJ]))
    if meta:
        m.update(meta)
    # channel j is row j of the record: contiguous views, no copies
    res = SimulationResult.from_record(rec, n_rec, meta=m, status=STATUS_NAMES[int(info[INFO_STATUS])],
                                       t_complete=float(info[INFO_T_COMPLETE]))
    if nav is None:
        return res
    chans = {name: res[name] for name in res.channels}
    chans.update(zip(_nav.NAV_CHANNELS, args[_NAV_ARG + 3][:, :n_rec]))
    return SimulationResult(chans, meta=res.meta, status=res.status, t_complete=res.t_complete)


def simulate(
    waypoints,
    law,
    law_params=None,
    *,
    config: SimConfig | None = None,
    autopilot: AutopilotConfig | None = None,
    switching: SwitchingPolicy | None = None,
    current=None,
    rng: np.random.Generator | None = None,
    vehicle: Remus100Params | None = None,
    meta: dict | None = None,
    navigation: NavSimConfig | None = None,
) -> SimulationResult:
    """Run the REMUS 100 closed loop along ``waypoints`` (N x 3, NED, m) with guidance ``law``.

    ``law``: a :class:`GuidanceLaw` or its registered name; ``law_params``: its params (default: the
    law's defaults). ``config``: :class:`SimConfig`; ``autopilot``: :class:`AutopilotConfig` (default
    the paper's PIDs and speed PI); ``switching``: a policy (default MSS's 5 m sphere when
    ``config.order == "mss"``, else the paper's ``AcceptanceSphere(R=4)``); ``current``: a model from
    :mod:`auvguide.environment` (default none), sampled on the grid before the run with ``rng``;
    ``vehicle``: REMUS parameters (default MSS HEAD). ``meta`` is merged into the result's meta.
    ``navigation``: a :class:`~auvguide.navigation.simnav.NavSimConfig` to fly the guidance on
    simulated sensors and the navigation filter instead of the true position (default None; see
    ``docs/simulation.md``). Equal to ``run_plan(prepare_loop(...), rng, meta)``.
    """
    plan = prepare_loop(waypoints, law, law_params, config=config, autopilot=autopilot, switching=switching,
                        current=current, vehicle=vehicle, navigation=navigation)
    return run_plan(plan, rng, meta)


def _arr(a) -> np.ndarray:
    """A fresh, writeable, C-contiguous float64 copy (the compiled signature wants exactly that)."""
    return np.array(a, dtype=np.float64, order="C", copy=True)


def _jsonable(v):
    if isinstance(v, (bool, int, str)) or v is None:
        return v
    if isinstance(v, float):
        return v if math.isfinite(v) else str(v)
    if isinstance(v, (np.floating, np.integer)):
        return _jsonable(v.item())
    if isinstance(v, (tuple, list)):
        return [_jsonable(e) for e in v]
    if isinstance(v, np.ndarray):
        return _jsonable(v.tolist())
    if hasattr(v, "__dataclass_fields__"):
        return {"type": type(v).__name__, **_params_dict(v)}
    return str(v)


def _params_dict(obj, skip_arrays: bool = False) -> dict:
    out = {}
    for name in getattr(obj, "__dataclass_fields__", {}):
        v = getattr(obj, name)
        if skip_arrays and isinstance(v, np.ndarray) and v.size > 16:
            out[name] = f"<array of {v.size}>"
            continue
        out[name] = _jsonable(v)
    return out


def _autopilot_dict(ap: AutopilotConfig) -> dict:
    return {name: _jsonable(getattr(ap, name)) for name in ap.__dataclass_fields__}


__all__ = [
    "SimConfig",
    "NavSimConfig",
    "simulate",
    "LoopPlan",
    "prepare_loop",
    "run_plan",
    "run_plan_block",
    "closed_loop_kernel",
    "quat_to_euler_kernel",
    "euler_to_quat_kernel",
    "STATUS_NAMES",
    "ORDERS",
    "RATE_SOURCES",
]
