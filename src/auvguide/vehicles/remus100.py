"""REMUS 100 6-DOF model, equal to MSS ``CRAFT/AUV/models/remus100.m`` at HEAD (commit 736a3d1).

Three ways in, one model:

* :func:`remus100_xdot_kernel` ``(x, ui, Vc, betaVc, w_c, P, xdot) -> U`` -- the compiled,
  scalar-style kernel (numba; interpreted under ``AUVGUIDE_NO_JIT=1``). ``P`` is
  ``Remus100Params(...).to_kernel()``, a flat float64 vector whose layout is given by the ``P_*``
  index constants below (``P_N`` entries). It writes ``xdot`` (same length as ``x``: 12 Euler or 13
  quaternion states) and returns the speed over ground ``U = |[u v w]|``. It never raises.
* :func:`mss_derivatives` ``(x, ui, Vc=0, betaVc=0, w_c=0) -> (xdot, U)`` -- MSS calling
  conventions with numpy arrays, validated (:class:`~auvguide.core.errors.ConfigError`).
* :class:`Remus100` -- small object API: ``Remus100(params).derivatives(x, ui, current)``.

A readable 6x6-matrix implementation written like MSS (``M``, ``C_RB``, ``C_A`` with the zeroed
entries, ``D``, ``g``) is in :mod:`auvguide.vehicles._remus100_matrix` and serves as the cross-check.

State ``x = [u v w p q r x y z phi theta psi]`` (or ``... eta eps1 eps2 eps3``), inputs
``ui = [delta_r, delta_s, n_rpm]`` in MSS's sign convention: positive ``delta_s`` pitches the nose
**down** (the MSS demo therefore sends ``-delta_s`` from its pitch PID). Saturation
``|delta| <= 20 deg``, ``|n| <= 1525 rpm`` happens inside the model. The current is
``(Vc, betaVc, w_c)``: horizontal speed (m/s), direction it flows towards in NED (rad) and a
body-frame heave component (m/s), rotated by ``psi`` only, as MSS.

MSS quirks (reproduced by default, each with a flag for the corrected variant; see
``docs/remus100.md``):

1. ``fix_surge_damping_speed``: MSS fades ``D11`` by ``exp(-3 U_g)`` with ``U_g = sqrt(u^1 + v^2)``
   (exponent typo). Corrected: ``U_g = sqrt(u^2 + v^2)``. MSS goes complex when ``u + v^2 < 0``;
   here ``U_g = sqrt(max(u + v^2, 0))`` (full low-speed damping, continuous at the boundary).
2. ``uniform_density``: MSS uses rho = 1025 in the rigid-body mass (``spheroid``) and in the
   cross-flow drag, 1026 elsewhere. Corrected: ``rho`` everywhere (the vehicle mass changes).
3. ``stern_plane_nose_up_positive``: MSS's pitch moment is ``-x_s Z_s`` with ``Z_s`` proportional
   to ``-delta_s``, so a positive ``delta_s`` pitches the nose down and the demo sends ``-delta_s``.
   The moment itself is physically consistent (r x F); the flag flips the *input* convention so
   that a positive ``delta_s`` pitches the nose up and a pitch PID output goes in unchanged.
   ``stern_plane_moment_pre2024`` reproduces the older (pre 2024-06-23, paper-demo era)
   ``+x_s Z_s`` moment, which disagrees with the heave force.
4. ``propeller_relative_speed``: MSS computes the advance speed ``Va = 0.944 U`` from the speed
   over ground. Corrected: from the speed through water ``U_r``.

Further options: ``munk_moments`` (keep the 8 ``C_A`` entries MSS zeroes), ``crossflow_midpoints``
(20 strips at their midpoints instead of MSS's 21 points each weighted by L/20).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from functools import cached_property
from typing import NamedTuple

import numpy as np

from auvguide.core.errors import ConfigError
from auvguide.core.jit import njit
from auvguide.vehicles.hydro import RE_CRITICAL, cylinder_cd_kernel, kappa_factor, strip_sums_kernel

# ----------------------------------------------------------------------------------------------
# Kernel parameter layout (indices into P = Remus100Params().to_kernel())
# ----------------------------------------------------------------------------------------------
P_MINV = 0  # 36 entries: M^-1, row-major
P_MA = 36  # 6 entries: diagonal of M_A (A11..A66), for C_A = m2c(M_A, nu_r)
P_M = 42  # rigid-body mass m (kg) used in C_RB
P_IX = 43  # principal inertias at the CG (kg m^2)
P_IY = 44
P_IZ = 45
P_XG = 46  # r_bG (m)
P_YG = 47
P_ZG = 48
P_XB = 49  # r_bB (m)
P_YB = 50
P_ZB = 51
P_W = 52  # weight (N)
P_B = 53  # buoyancy (N)
P_D = 54  # 6 entries: diagonal linear damping D (before the surge fade)
P_KUG = 60  # surge-damping fade rate (s/m): D11 * exp(-P_KUG * U_g)
P_UG_FIX = 61  # 0: MSS U_g = sqrt(u + v^2); 1: sqrt(u^2 + v^2)
P_RHO = 62  # water density for lift/drag, fins, propeller (kg/m^3)
P_RHO_CF = 63  # water density in the cross-flow drag (kg/m^3)
P_L = 64  # hull length (m)
P_T_CF = 65  # draft T in the cross-flow drag (m)
P_INV_NU = 66  # 1 / kinematic viscosity (s/m^2)
P_KAPPA_SUB = 67  # aspect-ratio factor, sub-critical
P_KAPPA_SUP = 68  # aspect-ratio factor, super-critical
P_RE_CRIT = 69  # Reynolds number switching the kappa tables
P_CF_X0 = 70  # first strip position (m)
P_CF_DX = 71  # strip spacing = weight (m)
P_CF_N = 72  # number of strip points
P_S = 73  # planform area S (m^2)
P_CD0 = 74  # parasitic drag coefficient C_D0
P_CLA = 75  # lift slope C_L_alpha (1/rad)
P_PIEAR = 76  # pi * e * AR
P_DP4 = 77  # D_prop^4 (m^4)
P_DP5 = 78  # D_prop^5 (m^5)
P_DP = 79  # D_prop (m)
P_TPROP = 80  # thrust deduction t
P_WAKE = 81  # Va = P_WAKE * speed
P_JAMAX = 82
P_KT0 = 83
P_KTMAX = 84
P_KQ0 = 85
P_KQMAX = 86
P_KDIV = 87  # tau_4 = K_prop / P_KDIV
P_NMAX = 88  # propeller saturation (rpm)
P_VA_REL = 89  # 0: Va from ground speed U (MSS); 1: from U_r
P_AR = 90  # rudder area A_r (m^2)
P_CLDR = 91
P_XR = 92  # rudder x position (m)
P_AS = 93  # stern-plane area A_s (m^2)
P_CLDS = 94
P_XS = 95  # stern-plane x position (m)
P_DMAX = 96  # fin saturation (rad)
P_S_IN = 97  # stern-plane input sign (+1 MSS)
P_S_M = 98  # stern-plane moment sign (+1: -x_s Z_s as MSS HEAD; -1: +x_s Z_s pre 2024-06)
P_MUNK = 99  # 1: keep the C_A entries MSS zeroes; 0: MSS
P_N = 100  #: length of the kernel parameter vector

#: ``mss_derivatives`` rejects 12-state x with |cos(theta)| below this (the kernel returns huge rates).
COS_THETA_MIN = 1e-12
#: State lengths accepted by the model.
NX_EULER = 12
NX_QUAT = 13


def _f(default, unit: str, source: str, symbol: str = ""):
    return field(default=default, metadata={"unit": unit, "source": source, "symbol": symbol})


@dataclass(frozen=True)
class Remus100Params:
    """Every physical parameter of the REMUS 100 model; defaults = MSS HEAD (736a3d1).

    Each field's metadata gives ``unit``, ``source`` and ``symbol``
    (``Remus100Params.describe()`` lists them). Derived matrices (``M``, ``M_inv``, ``M_RB``,
    ``M_A``, ``D``) and the kernel vector are computed once and cached.
    """

    L: float = _f(1.6, "m", "remus100.m L_auv", "L")
    D_hull: float = _f(0.19, "m", "remus100.m D_auv (hull diameter)", "D")
    spheroid_scale: float = _f(1.0096, "-", "remus100.m: a = 1.0096 L/2, b = 1.0096 D/2 (m = 31.9 kg)")
    r44: float = _f(0.3, "-", "remus100.m: A44 = r44 Ix", "r44")
    r_bG: tuple = _f((0.0, 0.0, 0.02), "m", "remus100.m: CG w.r.t. the CO", "r_bG")
    r_bB: tuple = _f((0.0, 0.0, 0.0), "m", "remus100.m: CB w.r.t. the CO", "r_bB")
    Cd_parasitic: float = _f(0.42, "-", "Allen et al. (2000); C_D0 = Cd pi b^2 / S", "C_d")
    planform_ratio: float = _f(0.7, "-", "remus100.m: S = 0.7 L D", "")
    oswald_e: float = _f(0.3, "-", "coeffLiftDrag.m Oswald efficiency", "e")
    # propeller (Allen et al. 2000; Wageningen B-series 3 blades, A_E/A_0 = 0.718, P/D = 1)
    D_prop: float = _f(0.14, "m", "remus100.m (5.5 in)", "D_prop")
    t_prop: float = _f(0.1, "-", "remus100.m thrust deduction", "t")
    wake_factor: float = _f(0.944, "-", "remus100.m: Va = 0.944 U (1 - w)", "1-w")
    Ja_max: float = _f(0.6632, "-", "remus100.m literal (not 0.944*2.5/(0.14*1525/60))", "J_max")
    KT_0: float = _f(0.4566, "-", "wageningen(0,1,0.718,3)", "K_T0")
    KQ_0: float = _f(0.0700, "-", "wageningen(0,1,0.718,3)", "K_Q0")
    KT_max: float = _f(0.1798, "-", "wageningen(0.6632,1,0.718,3)", "K_Tmax")
    KQ_max: float = _f(0.0312, "-", "wageningen(0.6632,1,0.718,3)", "K_Qmax")
    K_prop_divisor: float = _f(10.0, "-", "remus100.m: tau_4 = K_prop/10 ('to match experiments')")
    n_max_rpm: float = _f(1525.0, "rpm", "remus100.m propeller saturation", "n_max")
    # control surfaces
    S_fin: float = _f(0.00665, "m^2", "remus100.m fin area; A_r = A_s = 2 S_fin", "S_fin")
    CL_delta_r: float = _f(0.5, "-", "remus100.m rudder lift coefficient", "C_L_delta_r")
    CL_delta_s: float = _f(0.7, "-", "remus100.m stern-plane lift coefficient", "C_L_delta_s")
    delta_max: float = _f(math.radians(20.0), "rad", "remus100.m deg2rad(20)", "delta_max")
    # low-speed linear damping (Dmtrx, submerged)
    T1: float = _f(20.0, "s", "remus100.m surge time constant", "T1")
    T2: float = _f(20.0, "s", "remus100.m sway time constant", "T2")
    T3: float = _f(20.0, "s", "Dmtrx.m: T3 = T2 for AUVs", "T3")
    zeta4: float = _f(0.3, "-", "remus100.m roll damping ratio", "zeta4")
    zeta5: float = _f(0.8, "-", "remus100.m pitch damping ratio", "zeta5")
    T6: float = _f(1.0, "s", "remus100.m yaw time constant", "T6")
    surge_fade_rate: float = _f(3.0, "s/m", "remus100.m: D11 exp(-3 U_g)", "")
    # environment
    latitude: float = _f(math.radians(63.446827), "rad", "remus100.m mu (Trondheim)", "mu")
    rho: float = _f(1026.0, "kg/m^3", "remus100.m, imlay61.m, forceLiftDrag.m", "rho")
    rho_rigid_body: float = _f(1025.0, "kg/m^3", "spheroid.m (mass, inertia, W = B)", "rho")
    rho_crossflow: float = _f(1025.0, "kg/m^3", "crossFlowDrag.m", "rho")
    nu_water: float = _f(1e-6, "m^2/s", "cylinderDrag.m: Re = U_cf L 1e6", "nu")
    crossflow_strips: int = _f(20, "-", "crossFlowDrag.m: dx = L/20", "")
    # quirk switches (False = MSS)
    fix_surge_damping_speed: bool = _f(False, "-", "quirk: U_g = sqrt(u^1 + v^2) in MSS")
    uniform_density: bool = _f(False, "-", "quirk: 1025 in spheroid/crossFlowDrag, 1026 elsewhere")
    stern_plane_nose_up_positive: bool = _f(False, "-", "quirk: MSS delta_s > 0 pitches nose down")
    stern_plane_moment_pre2024: bool = _f(False, "-", "MSS before 2024-06-23: tau_5 = +x_s Z_s")
    propeller_relative_speed: bool = _f(False, "-", "quirk: MSS Va from ground speed U")
    munk_moments: bool = _f(False, "-", "MSS zeroes 8 entries of C_A")
    crossflow_midpoints: bool = _f(False, "-", "MSS: 21 points -L/2..L/2, each weighted dx")

    def __post_init__(self):
        positive = [
            "L", "D_hull", "spheroid_scale", "Cd_parasitic", "planform_ratio", "oswald_e", "D_prop",
            "wake_factor", "Ja_max", "K_prop_divisor", "n_max_rpm", "S_fin", "CL_delta_r",
            "CL_delta_s", "delta_max", "T1", "T2", "T3", "T6", "rho", "rho_rigid_body",
            "rho_crossflow", "nu_water",
        ]
        for name in positive:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
                raise ConfigError(name, f"must be a finite number > 0, got {v!r}")
        nonneg = ["r44", "t_prop", "zeta4", "zeta5", "surge_fade_rate", "KT_0", "KQ_0", "KT_max", "KQ_max"]
        for name in nonneg:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0:
                raise ConfigError(name, f"must be a finite number >= 0, got {v!r}")
        if not (isinstance(self.latitude, (int, float)) and abs(self.latitude) <= math.pi / 2):
            raise ConfigError("latitude", f"must be in [-pi/2, pi/2] rad, got {self.latitude!r}")
        if self.delta_max > math.pi / 2:
            raise ConfigError("delta_max", f"must be <= pi/2 rad, got {self.delta_max!r}")
        if self.t_prop >= 1:
            raise ConfigError("t_prop", f"must be < 1, got {self.t_prop!r}")
        if self.D_hull >= self.L:
            raise ConfigError("D_hull", f"must be smaller than L = {self.L} (prolate spheroid a > b)")
        if isinstance(self.crossflow_strips, bool) or not isinstance(self.crossflow_strips, int) \
                or self.crossflow_strips < 1:
            raise ConfigError("crossflow_strips", f"must be an int >= 1, got {self.crossflow_strips!r}")
        for name in ("r_bG", "r_bB"):
            v = getattr(self, name)
            arr = np.asarray(v, dtype=float) if not isinstance(v, (str, bytes)) else np.zeros(0)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ConfigError(name, f"must be 3 finite numbers (m), got {v!r}")
            object.__setattr__(self, name, tuple(float(c) for c in arr))
        if self.r_bG[2] < self.r_bB[2]:
            raise ConfigError("r_bG", "z_G must be >= z_B (metacentric stability; D44, D55 need sqrt >= 0)")
        for f in fields(self):
            if f.type in ("bool", bool) and not isinstance(getattr(self, f.name), bool):
                raise ConfigError(f.name, f"must be True or False, got {getattr(self, f.name)!r}")

    # ------------------------------------------------------------------ derived quantities
    @classmethod
    def describe(cls) -> list[tuple[str, object, str, str, str]]:
        """``[(name, default, unit, symbol, source), ...]`` for every field."""
        return [(f.name, f.default, f.metadata.get("unit", ""), f.metadata.get("symbol", ""),
                 f.metadata.get("source", "")) for f in fields(cls)]

    @property
    def a(self) -> float:
        """Spheroid semi-axis along x (m): ``1.0096 L / 2``."""
        return self.spheroid_scale * self.L / 2

    @property
    def b(self) -> float:
        """Spheroid semi-axis across (m): ``1.0096 D / 2``."""
        return self.spheroid_scale * self.D_hull / 2

    @property
    def rho_rb(self) -> float:
        """Density used for the rigid-body mass (1025 in MSS; ``rho`` with ``uniform_density``)."""
        return self.rho if self.uniform_density else self.rho_rigid_body

    @property
    def rho_cf(self) -> float:
        """Density used in the cross-flow drag (1025 in MSS; ``rho`` with ``uniform_density``)."""
        return self.rho if self.uniform_density else self.rho_crossflow

    @property
    def g_mu(self) -> float:
        """WGS-84 gravity at ``latitude`` (m/s^2), MSS ``gravity.m``."""
        s2 = math.sin(self.latitude) ** 2
        return 9.7803253359 * (1 + 0.0019318504 * s2) / math.sqrt(1 - 0.006694384442 * s2)

    @cached_property
    def _derived(self) -> dict:
        a, b = self.a, self.b
        rg = np.array(self.r_bG)
        rb = np.array(self.r_bB)
        # rigid body (MSS spheroid.m), at the CG then moved to the CO with H(r_bG)
        m = 4 / 3 * math.pi * self.rho_rb * a * b**2
        Ix = (2 / 5) * m * b**2
        Iy = (1 / 5) * m * (a**2 + b**2)
        Iz = Iy
        MRB_CG = np.diag([m, m, m, Ix, Iy, Iz])
        H = hmtrx(rg)
        MRB = H.T @ MRB_CG @ H
        # added mass (MSS imlay61.m, rho = 1026)
        mA = 4 / 3 * math.pi * self.rho * a * b**2
        IxA = (2 / 5) * mA * b**2
        IyA = (1 / 5) * mA * (a**2 + b**2)
        e = math.sqrt(1 - (b / a) ** 2)
        alpha_0 = (2 * (1 - e**2) / e**3) * (0.5 * math.log((1 + e) / (1 - e)) - e)
        beta_0 = 1 / e**2 - (1 - e**2) / (2 * e**3) * math.log((1 + e) / (1 - e))
        k1 = alpha_0 / (2 - alpha_0)
        k2 = beta_0 / (2 - beta_0)
        k_prime = e**4 * (beta_0 - alpha_0) / ((2 - e**2) * (2 * e**2 - (2 - e**2) * (beta_0 - alpha_0)))
        MA = np.diag([mA * k1, mA * k2, mA * k2, self.r44 * IxA, k_prime * IyA, k_prime * IyA])
        M = MRB + MA
        W = m * self.g_mu
        B = W
        # Dmtrx.m (submerged): omega_4,5 = sqrt(W (z_g - z_b) / M_ii)
        w4 = math.sqrt(W * (rg[2] - rb[2]) / M[3, 3])
        w5 = math.sqrt(W * (rg[2] - rb[2]) / M[4, 4])
        Dd = np.diag([M[0, 0] / self.T1, M[1, 1] / self.T2, M[2, 2] / self.T3,
                      M[3, 3] * 2 * self.zeta4 * w4, M[4, 4] * 2 * self.zeta5 * w5, M[5, 5] / self.T6])
        S = self.planform_ratio * self.L * self.D_hull
        CD_0 = self.Cd_parasitic * math.pi * b**2 / S
        AR = self.D_hull**2 / S
        CL_alpha = math.pi * AR / (1 + math.sqrt(1 + (AR / 2) ** 2))
        return dict(m=m, Ix=Ix, Iy=Iy, Iz=Iz, MRB=MRB, MA=MA, M=M, M_inv=np.linalg.inv(M), W=W, B=B,
                    D=Dd, S=S, CD_0=CD_0, AR=AR, CL_alpha=CL_alpha, e=e, k1=k1, k2=k2, k_prime=k_prime)

    def _ro(self, key: str) -> np.ndarray:
        arr = np.array(self._derived[key])
        arr.setflags(write=False)
        return arr

    @property
    def m(self) -> float:
        """Vehicle mass (kg): spheroid at ``rho_rb`` (31.9005 kg in MSS)."""
        return self._derived["m"]

    @property
    def W(self) -> float:
        """Weight = buoyancy (N)."""
        return self._derived["W"]

    @property
    def M(self) -> np.ndarray:
        """6x6 mass matrix M = M_RB + M_A at the CO (MSS ``[~,~,M] = remus100()``)."""
        return self._ro("M")

    @property
    def M_inv(self) -> np.ndarray:
        """Inverse of :attr:`M`."""
        return self._ro("M_inv")

    @property
    def M_RB(self) -> np.ndarray:
        """Rigid-body mass matrix at the CO."""
        return self._ro("MRB")

    @property
    def M_A(self) -> np.ndarray:
        """Added-mass matrix (diagonal, Imlay/Lamb k-factors)."""
        return self._ro("MA")

    @property
    def D(self) -> np.ndarray:
        """Linear damping matrix before the speed fade of D11."""
        return self._ro("D")

    @property
    def S(self) -> float:
        """Planform area (m^2)."""
        return self._derived["S"]

    @property
    def CD_0(self) -> float:
        """Parasitic drag coefficient."""
        return self._derived["CD_0"]

    @property
    def CL_alpha(self) -> float:
        """Hull lift slope (1/rad)."""
        return self._derived["CL_alpha"]

    @property
    def kappa(self) -> tuple[float, float]:
        """Cross-flow aspect-ratio factors (sub-critical, super-critical) at ``L / D_hull``."""
        ar = self.L / self.D_hull
        return kappa_factor(ar, 0.0), kappa_factor(ar, RE_CRITICAL)

    @cached_property
    def _kernel(self) -> np.ndarray:
        d = self._derived
        P = np.zeros(P_N)
        P[P_MINV:P_MINV + 36] = d["M_inv"].ravel()
        P[P_MA:P_MA + 6] = np.diag(d["MA"])
        P[P_M], P[P_IX], P[P_IY], P[P_IZ] = d["m"], d["Ix"], d["Iy"], d["Iz"]
        P[P_XG:P_XG + 3] = self.r_bG
        P[P_XB:P_XB + 3] = self.r_bB
        P[P_W], P[P_B] = d["W"], d["B"]
        P[P_D:P_D + 6] = np.diag(d["D"])
        P[P_KUG] = self.surge_fade_rate
        P[P_UG_FIX] = 1.0 if self.fix_surge_damping_speed else 0.0
        P[P_RHO] = self.rho
        P[P_RHO_CF] = self.rho_cf
        P[P_L] = self.L
        P[P_T_CF] = self.D_hull
        P[P_INV_NU] = 1.0 / self.nu_water
        P[P_KAPPA_SUB], P[P_KAPPA_SUP] = self.kappa
        P[P_RE_CRIT] = RE_CRITICAL
        n = self.crossflow_strips
        dx = self.L / n
        if self.crossflow_midpoints:
            P[P_CF_X0], P[P_CF_N] = -self.L / 2 + 0.5 * dx, n
        else:
            P[P_CF_X0], P[P_CF_N] = -self.L / 2, n + 1
        P[P_CF_DX] = dx
        P[P_S], P[P_CD0], P[P_CLA] = d["S"], d["CD_0"], d["CL_alpha"]
        P[P_PIEAR] = math.pi * self.oswald_e * d["AR"]
        P[P_DP4], P[P_DP5], P[P_DP] = self.D_prop**4, self.D_prop**5, self.D_prop
        P[P_TPROP], P[P_WAKE], P[P_JAMAX] = self.t_prop, self.wake_factor, self.Ja_max
        P[P_KT0], P[P_KTMAX], P[P_KQ0], P[P_KQMAX] = self.KT_0, self.KT_max, self.KQ_0, self.KQ_max
        P[P_KDIV], P[P_NMAX] = self.K_prop_divisor, self.n_max_rpm
        P[P_VA_REL] = 1.0 if self.propeller_relative_speed else 0.0
        P[P_AR], P[P_CLDR], P[P_XR] = 2 * self.S_fin, self.CL_delta_r, -self.a
        P[P_AS], P[P_CLDS], P[P_XS] = 2 * self.S_fin, self.CL_delta_s, -self.a
        P[P_DMAX] = self.delta_max
        P[P_S_IN] = -1.0 if self.stern_plane_nose_up_positive else 1.0
        P[P_S_M] = -1.0 if self.stern_plane_moment_pre2024 else 1.0
        P[P_MUNK] = 1.0 if self.munk_moments else 0.0
        P.setflags(write=False)
        return P

    def to_kernel(self) -> np.ndarray:
        """Flat float64 vector (length ``P_N``) for :func:`remus100_xdot_kernel` (a fresh copy)."""
        return self._kernel.copy()


def hmtrx(r) -> np.ndarray:
    """MSS ``Hmtrx``: H(r) = [[I, S(r)^T], [0, I]] (moves matrices from the CG to the CO)."""
    H = np.eye(6)
    S = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    H[0:3, 3:6] = S.T
    return H


# ----------------------------------------------------------------------------------------------
# The kernel
# ----------------------------------------------------------------------------------------------
#: Below this norm (m/s, -) sines and cosines come from the angle, not from ratios of components whose
#: squares would be subnormal.
_RATIO_MIN = 1e-150


@njit
def remus100_xdot_kernel(x, ui, Vc, betaVc, w_c, P, xdot):
    """REMUS 100 state derivative (MSS ``remus100.m``); writes ``xdot``, returns ground speed U.

    ``x``: 12 (Euler) or 13 (unit quaternion) float64 states; ``ui = [delta_r, delta_s, n_rpm]``;
    ``Vc`` (m/s), ``betaVc`` (rad), ``w_c`` (m/s, body heave); ``P`` from ``to_kernel()``;
    ``xdot``: output array, same length as ``x``. Never raises; a 12-state ``x`` with
    ``cos(theta) = 0`` gives inf/nan Euler rates (MSS errors there).
    """
    return remus100_xdot_ned_kernel(x, ui, Vc * math.cos(betaVc), Vc * math.sin(betaVc), w_c, P, xdot)


@njit
def remus100_xdot_ned_kernel(x, ui, V_n, V_e, w_c, P, xdot):
    """:func:`remus100_xdot_kernel` with the horizontal current as its NED components
    ``V_n = Vc cos(betaVc)``, ``V_e = Vc sin(betaVc)`` (m/s): what an integrator that holds the
    current over a step computes once per step instead of once per stage.

    Evaluated with fewer transcendental calls than the formulas read (same quantities, equal to
    round-off): ``cos(betaVc - psi) = cos(betaVc) cos(psi) + sin(betaVc) sin(psi)`` with the yaw's
    sine and cosine that the kinematics need anyway (from the quaternion without an ``atan2``);
    ``cos(alpha) = u_r / U_rv``, ``sin(alpha) = w_r / U_rv`` for ``alpha = atan2(w_r, u_r)``;
    the cross-flow strip sums in closed form (:func:`~auvguide.vehicles.hydro.strip_sums_kernel`).
    """
    nx = x.shape[0]
    u = x[0]
    v = x[1]
    w = x[2]
    p = x[3]
    q = x[4]
    r = x[5]
    quat = nx == 13
    eta = 0.0
    e1 = 0.0
    e2 = 0.0
    e3 = 0.0
    phi = 0.0
    theta = 0.0
    if quat:
        eta = x[9]
        e1 = x[10]
        e2 = x[11]
        e3 = x[12]
        # psi = atan2(ny, nx): its cosine and sine straight from the two arguments
        ny = 2.0 * (eta * e3 + e1 * e2)
        nx_ = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
        nn = math.sqrt(nx_ * nx_ + ny * ny)
        if nn > _RATIO_MIN:
            cps = nx_ / nn
            sps = ny / nn
        else:
            psi = math.atan2(ny, nx_)
            cps = math.cos(psi)
            sps = math.sin(psi)
    else:
        phi = x[9]
        theta = x[10]
        psi = x[11]
        sps = math.sin(psi)
        cps = math.cos(psi)
    sph = math.sin(phi)
    cph = math.cos(phi)
    sth = math.sin(theta)
    cth = math.cos(theta)

    # amplitude saturation (MSS sat)
    dmax = P[P_DMAX]
    delta_r = min(max(ui[0], -dmax), dmax)
    delta_s = P[P_S_IN] * min(max(ui[1], -dmax), dmax)
    nmax = P[P_NMAX]
    n_p = min(max(ui[2], -nmax), nmax) / 60.0

    # current in BODY (yaw rotation only) and its derivative for a constant NED current
    u_c = V_n * cps + V_e * sps
    v_c = V_e * cps - V_n * sps
    u_r = u - u_c
    v_r = v - v_c
    w_r = w - w_c
    alpha = math.atan2(w_r, u_r)
    U_r = math.sqrt(u_r * u_r + v_r * v_r + w_r * w_r)
    U = math.sqrt(u * u + v * v + w * w)
    rho = P[P_RHO]

    # propeller (linear K_T(J), K_Q(J); Allen et al. 2000)
    if P[P_VA_REL] != 0.0:
        Va = P[P_WAKE] * U_r
    else:
        Va = P[P_WAKE] * U
    KT0 = P[P_KT0]
    KQ0 = P[P_KQ0]
    if n_p > 0.0:
        X_prop = rho * P[P_DP4] * (KT0 * abs(n_p) * n_p
                                   + (P[P_KTMAX] - KT0) / P[P_JAMAX] * (Va / P[P_DP]) * abs(n_p))
        K_prop = rho * P[P_DP5] * (KQ0 * abs(n_p) * n_p
                                   + (P[P_KQMAX] - KQ0) / P[P_JAMAX] * (Va / P[P_DP]) * abs(n_p))
    else:
        X_prop = rho * P[P_DP4] * KT0 * abs(n_p) * n_p
        K_prop = rho * P[P_DP5] * KQ0 * abs(n_p) * n_p

    # control surfaces
    U_rh = math.sqrt(u_r * u_r + v_r * v_r)
    U_rv = math.sqrt(u_r * u_r + w_r * w_r)
    kr = 0.5 * rho * (U_rh * U_rh) * P[P_AR] * P[P_CLDR]
    ks = 0.5 * rho * (U_rv * U_rv) * P[P_AS] * P[P_CLDS]
    X_r = -kr * (delta_r * delta_r)
    X_s = -ks * (delta_s * delta_s)
    Y_r = -kr * delta_r
    Z_s = -ks * delta_s
    tau1 = (1.0 - P[P_TPROP]) * X_prop + X_r + X_s
    tau2 = Y_r
    tau3 = Z_s
    tau4 = K_prop / P[P_KDIV]
    tau5 = P[P_S_M] * (-P[P_XS] * Z_s)
    tau6 = P[P_XR] * Y_r

    # hull lift and drag (Beard & McLain; linear lift, sigma = 0)
    CL = P[P_CLA] * alpha
    CD = P[P_CD0] + CL * CL / P[P_PIEAR]
    qS = 0.5 * rho * (U_r * U_r) * P[P_S]
    F_drag = qS * CD
    F_lift = qS * CL
    if U_rv > _RATIO_MIN:
        ca = u_r / U_rv
        sa = w_r / U_rv
    else:  # squares near or below the subnormal range: the ratios would lose precision
        ca = math.cos(alpha)
        sa = math.sin(alpha)
    tau1 += ca * (-F_drag) - sa * (-F_lift)
    tau3 += sa * (-F_drag) + ca * (-F_lift)

    # cross-flow drag (strip theory, cylinder Cd(Re) * kappa)
    U_cf = math.sqrt(v_r * v_r + w_r * w_r)
    Re = U_cf * P[P_L] * P[P_INV_NU]
    if Re < P[P_RE_CRIT]:
        kappa = P[P_KAPPA_SUB]
    else:
        kappa = P[P_KAPPA_SUP]
    c_cf = 0.5 * P[P_RHO_CF] * P[P_T_CF] * (cylinder_cd_kernel(Re) * kappa)
    dx = P[P_CF_DX]
    x0 = P[P_CF_X0]
    # strip sums of |v_h| v_h and |v_v| v_v, v_h = v_r + x r, v_v = w_r + x q (closed form)
    n_cf = int(P[P_CF_N])
    Yh, Nh = strip_sums_kernel(v_r, r, x0, dx, n_cf)
    Zh, Mh = strip_sums_kernel(w_r, q, x0, dx, n_cf)
    k_cf = c_cf * dx
    tau2 -= k_cf * Yh
    tau3 -= k_cf * Zh
    tau5 -= k_cf * Mh
    tau6 -= k_cf * Nh

    # Coriolis: C_RB(omega) nu_r (spheroid, moved to the CO) + C_A(nu_r) nu_r (m2c, zeroed entries)
    m = P[P_M]
    xg = P[P_XG]
    yg = P[P_YG]
    zg = P[P_ZG]
    # v_G = v_r + omega x r_G
    vg1 = u_r + (q * zg - r * yg)
    vg2 = v_r + (r * xg - p * zg)
    vg3 = w_r + (p * yg - q * xg)
    f1 = m * (q * vg3 - r * vg2)
    f2 = m * (r * vg1 - p * vg3)
    f3 = m * (p * vg2 - q * vg1)
    hx = P[P_IX] * p
    hy = P[P_IY] * q
    hz = P[P_IZ] * r
    # moment at the CO: r_G x f + omega x (I_g omega)
    c4 = (yg * f3 - zg * f2) + (q * hz - r * hy)
    c5 = (zg * f1 - xg * f3) + (r * hx - p * hz)
    c6 = (xg * f2 - yg * f1) + (p * hy - q * hx)
    a1 = P[P_MA] * u_r
    a2 = P[P_MA + 1] * v_r
    a3 = P[P_MA + 2] * w_r
    b1 = P[P_MA + 3] * p
    b2 = P[P_MA + 4] * q
    b3 = P[P_MA + 5] * r
    munk = P[P_MUNK]
    ca1 = munk * (a3 * q - a2 * r)
    ca2 = -a3 * p + munk * (a1 * r)
    ca3 = a2 * p - munk * (a1 * q)
    ca4 = a3 * v_r - a2 * w_r + b3 * q - b2 * r
    ca5 = munk * (a1 * w_r - a3 * u_r) - b3 * p + b1 * r
    ca6 = munk * (a2 * u_r - a1 * v_r) + b2 * p - b1 * q

    # damping, with the surge fade (MSS: U_g = sqrt(u^1 + v^2); real-valued: clamp at 0)
    if P[P_UG_FIX] != 0.0:
        U_g = math.sqrt(u * u + v * v)
    else:
        U_g = math.sqrt(max(u + v * v, 0.0))
    D11 = P[P_D] * math.exp(-P[P_KUG] * U_g)

    # kinematics' rotation row 3 for the restoring forces
    if quat:
        R31 = 2.0 * (e1 * e3 - eta * e2)
        R32 = 2.0 * (e2 * e3 + eta * e1)
        R33 = 1.0 - 2.0 * (e1 * e1 + e2 * e2)
    else:
        R31 = -sth
        R32 = cth * sph
        R33 = cth * cph
    W = P[P_W]
    B = P[P_B]
    WB = W - B
    gx = xg * W - P[P_XB] * B
    gy = yg * W - P[P_YB] * B
    gz = zg * W - P[P_ZB] * B
    g1 = -WB * R31
    g2 = -WB * R32
    g3 = -WB * R33
    g4 = -gy * R33 + gz * R32
    g5 = -gz * R31 + gx * R33
    g6 = -gx * R32 + gy * R31

    F0 = tau1 - (f1 + ca1) - D11 * u_r - g1
    F1 = tau2 - (f2 + ca2) - P[P_D + 1] * v_r - g2
    F2 = tau3 - (f3 + ca3) - P[P_D + 2] * w_r - g3
    F3 = tau4 - (c4 + ca4) - P[P_D + 3] * p - g4
    F4 = tau5 - (c5 + ca5) - P[P_D + 4] * q - g5
    F5 = tau6 - (c6 + ca6) - P[P_D + 5] * r - g6
    for i in range(6):
        k = P_MINV + 6 * i
        xdot[i] = (P[k] * F0 + P[k + 1] * F1 + P[k + 2] * F2
                   + P[k + 3] * F3 + P[k + 4] * F4 + P[k + 5] * F5)
    xdot[0] += r * v_c
    xdot[1] -= r * u_c

    # kinematics with the ground velocity nu
    if quat:
        R11 = 1.0 - 2.0 * (e2 * e2 + e3 * e3)
        R12 = 2.0 * (e1 * e2 - eta * e3)
        R13 = 2.0 * (e1 * e3 + eta * e2)
        R21 = 2.0 * (e1 * e2 + eta * e3)
        R22 = 1.0 - 2.0 * (e1 * e1 + e3 * e3)
        R23 = 2.0 * (e2 * e3 - eta * e1)
        xdot[6] = R11 * u + R12 * v + R13 * w
        xdot[7] = R21 * u + R22 * v + R23 * w
        xdot[8] = R31 * u + R32 * v + R33 * w
        xdot[9] = 0.5 * (-e1 * p - e2 * q - e3 * r)
        xdot[10] = 0.5 * (eta * p - e3 * q + e2 * r)
        xdot[11] = 0.5 * (e3 * p + eta * q - e1 * r)
        xdot[12] = 0.5 * (-e2 * p + e1 * q + eta * r)
    else:
        xdot[6] = cps * cth * u + (-sps * cph + cps * sth * sph) * v + (sps * sph + cps * cph * sth) * w
        xdot[7] = sps * cth * u + (cps * cph + sph * sth * sps) * v + (-cps * sph + sth * sps * cph) * w
        xdot[8] = R31 * u + R32 * v + R33 * w
        tth = sth / cth
        xdot[9] = p + sph * tth * q + cph * tth * r
        xdot[10] = cph * q - sph * r
        xdot[11] = (sph / cth) * q + (cph / cth) * r
    return U


# ----------------------------------------------------------------------------------------------
# Python entry points
# ----------------------------------------------------------------------------------------------
_DEFAULT_PARAMS: Remus100Params | None = None


def default_params() -> Remus100Params:
    """The MSS HEAD parameter set (cached)."""
    global _DEFAULT_PARAMS
    if _DEFAULT_PARAMS is None:
        _DEFAULT_PARAMS = Remus100Params()
    return _DEFAULT_PARAMS


def _scalar(field_name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ConfigError(field_name, f"must be a real number, got {value!r}") from None
    if not math.isfinite(v):
        raise ConfigError(field_name, f"must be finite, got {value!r}")
    return v


def _vector(field_name: str, value, what: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ConfigError(field_name, f"must be numeric {what}, got {value!r}") from None
    if arr.ndim != 1:
        if arr.ndim == 2 and 1 in arr.shape:
            arr = arr.reshape(-1)
        else:
            raise ConfigError(field_name, f"must be a vector {what}, got shape {arr.shape}")
    return arr


def _all_finite(arr: np.ndarray) -> bool:
    # fast path (a Python sum is cheaper than isfinite().all() on short vectors); the exact test
    # only when the fast one fails (NaN/inf present, or overflow of huge finite entries)
    return math.isfinite(sum(arr.tolist())) or bool(np.isfinite(arr).all())


def validate_state(x) -> np.ndarray:
    """``x`` as a float64 vector of 12 or 13 finite entries, or :class:`ConfigError` naming ``x``."""
    arr = _vector("x", x, "with 12 or 13 entries")
    n = arr.shape[0]
    if n != NX_EULER and n != NX_QUAT:
        raise ConfigError("x", f"state must have 12 or 13 entries, got {n}")
    if not _all_finite(arr):
        raise ConfigError("x", "must be finite (no NaN/inf)")
    if n == NX_EULER:
        if abs(math.cos(arr[10])) < COS_THETA_MIN:
            raise ConfigError("x", "theta = +-90 deg: the Euler-angle kinematics are singular")
    elif arr[9] == 0.0 and arr[10] == 0.0 and arr[11] == 0.0 and arr[12] == 0.0:
        raise ConfigError("x", "quaternion [eta eps1 eps2 eps3] must not be zero")
    return arr


def validate_input(ui) -> np.ndarray:
    """``ui`` as 3 finite float64 entries ``[delta_r, delta_s, n_rpm]``, or ConfigError naming ``ui``."""
    arr = _vector("ui", ui, "[delta_r, delta_s, n_rpm]")
    if arr.shape[0] != 3:
        raise ConfigError("ui", f"must have 3 entries [delta_r, delta_s, n_rpm], got {arr.shape[0]}")
    if not _all_finite(arr):
        raise ConfigError("ui", "must be finite (no NaN/inf)")
    return arr


def mss_derivatives(x, ui, Vc=0.0, betaVc=0.0, w_c=0.0):
    """``(xdot, U)`` of MSS ``[xdot, U] = remus100(x, ui, Vc, betaVc, w_c)`` (HEAD parameters).

    The 2- and 4-argument MSS call forms are the defaults (no current; ``w_c = 0``). ``x`` has 12
    (Euler) or 13 (quaternion) entries; ``xdot`` has the same length. Bad input raises
    :class:`ConfigError` naming the field (``x``, ``ui``, ``Vc``, ``betaVc``, ``w_c``).
    """
    xa = validate_state(x)
    ua = validate_input(ui)
    Vc_ = _scalar("Vc", Vc)
    b_ = _scalar("betaVc", betaVc)
    w_ = _scalar("w_c", w_c)
    xdot = np.empty(xa.shape[0])
    U = remus100_xdot_kernel(xa, ua, Vc_, b_, w_, default_params()._kernel, xdot)
    return xdot, float(U)


class Current(NamedTuple):
    """Ocean current as the model takes it: ``Vc`` (m/s), ``betaVc`` (rad, NED direction it flows
    towards), ``w_c`` (m/s, body-frame heave component, as MSS)."""

    Vc: float = 0.0
    betaVc: float = 0.0
    w_c: float = 0.0


NO_CURRENT = Current()


class Remus100:
    """REMUS 100 vehicle model (stateless): frozen params + pure derivative.

    Contract:

    1. ``derivatives(x, ui, current=NO_CURRENT) -> (xdot, U)``: ``x`` 12 or 13 states (MSS order),
       ``ui = [delta_r, delta_s, n_rpm]`` (MSS signs), ``current`` a :class:`Current`
       (or a 3-sequence); returns a new array ``xdot`` of the same length and the ground speed.
    2. Inputs are validated (``ConfigError`` naming ``x``, ``ui`` or ``current``); nothing is stored.
    3. ``kernel_params`` is the flat vector for the compiled kernels
       (:func:`remus100_xdot_kernel`, :mod:`auvguide.sim.integrators`).
    """

    n_inputs = 3
    state_sizes = (NX_EULER, NX_QUAT)

    def __init__(self, params: Remus100Params | None = None):
        if params is None:
            params = default_params()
        if not isinstance(params, Remus100Params):
            raise ConfigError("params", f"must be a Remus100Params, got {type(params).__name__}")
        self.params = params
        self._P = params._kernel

    @property
    def kernel_params(self) -> np.ndarray:
        return self._P

    def derivatives(self, x, ui, current=NO_CURRENT):
        xa = validate_state(x)
        ua = validate_input(ui)
        try:
            Vc, betaVc, w_c = current
        except (TypeError, ValueError):
            raise ConfigError("current", f"must be (Vc, betaVc, w_c), got {current!r}") from None
        Vc = _scalar("current.Vc", Vc)
        betaVc = _scalar("current.betaVc", betaVc)
        w_c = _scalar("current.w_c", w_c)
        xdot = np.empty_like(xa)
        U = remus100_xdot_kernel(xa, ua, Vc, betaVc, w_c, self._P, xdot)
        return xdot, float(U)

    @property
    def M(self) -> np.ndarray:
        """6x6 mass matrix."""
        return self.params.M
