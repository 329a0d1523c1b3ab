"""Dubins paths in 2-D (all six words, analytic) and 3-D (bounded flight-path angle, helical turns).

Frames and signs follow the rest of the library: NED, ``x`` north, ``y`` east, heading ``psi`` (rad)
from north towards east, so **R** is a starboard turn (``psi`` increasing, clockwise seen from above)
and **L** a port turn (``psi`` decreasing). **S** is a straight segment.

2-D (Dubins 1957; normalised formulation of Shkel & Lumelsky 2001, as in LaValle's *Planning
Algorithms* section 15.3.1): the distance between the poses is scaled by the turning radius ``r``,
``d = D / r``, the headings are taken relative to the line joining the positions (``alpha``,
``beta``), and each word has a closed form for its three normalised segment lengths ``(t, p, q)``
(``t, q`` in ``[0, 2 pi)`` rad of turn, ``p`` rad for a turn or ``p = straight length / r``).
:func:`dubins_words` returns every word (``None`` when infeasible), :func:`dubins_shortest` the
shortest among a chosen, ordered set of words. Ties within ``tie_rtol`` go to the word listed first,
so the choice is deterministic and selectable: the paper's curved case (0, 0, 0) -> (0, 0, pi) at
r = 20 m has RLR = LRL = 7 pi r / 3 = 146.6 m exactly.

3-D (Dubins airplane, Chitsaz & LaValle 2007; Owen, Beard & McLain 2014): the horizontal projection
is a 2-D Dubins path and the depth changes linearly with horizontal arc length, i.e. at a constant
flight-path angle ``gamma`` (rad, > 0 climbing, the sign convention of the path elevation ``pi_v``),
with ``|gamma| <= gamma_max``.

* *Low altitude* (``|dz| <= L_h tan(gamma_max)``): the 2-D path as is, ``gamma = atan2(-dz, L_h)``.
* *High altitude*: the depth change needs more horizontal length than the 2-D path has. Either
  ``helix_mode="turns"``: add ``k = ceil((|dz| / tan(gamma_max) - L_h) / (2 pi r))`` full circles of
  radius ``r`` to the arc chosen by ``helix_on`` (``"first"``, ``"middle"`` (CCC words only) or
  ``"last"``), and fly the whole path at the shallower constant ``gamma``; or
  ``helix_mode="radius"`` (Owen et al.'s high-altitude case): ``k = floor(...)`` full circles and the
  turning radius enlarged to ``R >= r`` (same word) so that the path flies exactly at ``gamma_max``.

No compiled kernels here: paths are planned once, before a run, and handed to the simulator as a
waypoint array (N x 3, NED).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np

from auvguide.core.errors import ConfigError, require_finite, require_positive

TWO_PI = 2.0 * math.pi

WORDS: tuple[str, ...] = ("LSL", "RSR", "LSR", "RSL", "RLR", "LRL")
"""The six Dubins words, in the canonical order (also the default tie-break preference)."""

HELIX_ARCS = {"first": 0, "middle": 1, "last": 2}
HELIX_MODES = ("turns", "radius")

_SNAP = 1e-10  # normalised angles closer than this to 0 or 2 pi are snapped to 0 (round-off, not a turn)


def _mod2pi(a: float) -> float:
    """``a`` modulo 2 pi in ``[0, 2 pi)``; values within round-off of 0 or of 2 pi become 0.

    Snapping near 0 too keeps a sub-round-off arc (for example 5e-324 rad between two equal headings)
    from making a path of positive but meaningless length, which no spacing can sample."""
    m = a % TWO_PI
    if m < _SNAP or TWO_PI - m < _SNAP:
        return 0.0
    return m


# --------------------------------------------------------------------------------------------------
# normalised word solutions (standard right-handed frame: L = counter-clockwise = angle increasing)
# --------------------------------------------------------------------------------------------------


def _lsl(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    # p^2 = 2 + d^2 - 2 cos(alpha - beta) + 2 d (sa - sb), written as a sum of squares (never < 0)
    p_sq = (d + sa - sb) ** 2 + (ca - cb) ** 2
    tmp = math.atan2(cb - ca, d + sa - sb)
    return _mod2pi(tmp - alpha), math.sqrt(p_sq), _mod2pi(beta - tmp)


def _rsr(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    p_sq = (d - sa + sb) ** 2 + (ca - cb) ** 2  # = 2 + d^2 - 2 cos(alpha - beta) + 2 d (sb - sa)
    tmp = math.atan2(ca - cb, d - sa + sb)
    return _mod2pi(alpha - tmp), math.sqrt(p_sq), _mod2pi(tmp - beta)


def _lsr(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    p_sq = (d + sa + sb) ** 2 + (ca + cb) ** 2 - 4.0  # = -2 + d^2 + 2 cos(alpha - beta) + 2 d (sa + sb)
    if p_sq < 0.0:
        return None
    p = math.sqrt(p_sq)
    tmp = math.atan2(-ca - cb, d + sa + sb) - math.atan2(-2.0, p)
    return _mod2pi(tmp - alpha), p, _mod2pi(tmp - beta)


def _rsl(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    p_sq = (d - sa - sb) ** 2 + (ca + cb) ** 2 - 4.0  # = -2 + d^2 + 2 cos(alpha - beta) - 2 d (sa + sb)
    if p_sq < 0.0:
        return None
    p = math.sqrt(p_sq)
    tmp = math.atan2(ca + cb, d - sa - sb) - math.atan2(2.0, p)
    return _mod2pi(alpha - tmp), p, _mod2pi(beta - tmp)


def _rlr(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    c = (6.0 - d * d + 2.0 * math.cos(alpha - beta) + 2.0 * d * (sa - sb)) / 8.0
    if abs(c) > 1.0:
        return None
    p = TWO_PI - math.acos(c)  # middle arc in [pi, 2 pi]
    t = _mod2pi(alpha - math.atan2(ca - cb, d - sa + sb) + 0.5 * p)
    q = _mod2pi(alpha - beta - t + p)
    return t, p, q


def _lrl(alpha, beta, d):
    sa, sb, ca, cb = math.sin(alpha), math.sin(beta), math.cos(alpha), math.cos(beta)
    c = (6.0 - d * d + 2.0 * math.cos(alpha - beta) + 2.0 * d * (sb - sa)) / 8.0
    if abs(c) > 1.0:
        return None
    p = TWO_PI - math.acos(c)
    t = _mod2pi(-alpha - math.atan2(ca - cb, d + sa - sb) + 0.5 * p)
    q = _mod2pi(beta - alpha - t + p)
    return t, p, q


_SOLVERS = {"LSL": _lsl, "RSR": _rsr, "LSR": _lsr, "RSL": _rsl, "RLR": _rlr, "LRL": _lrl}


# --------------------------------------------------------------------------------------------------
# validation helpers
# --------------------------------------------------------------------------------------------------


def _pose(field_name: str, pose, n: int) -> tuple[float, ...]:
    arr = np.asarray(pose, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise ConfigError(field_name, f"must have {n} entries, got shape {np.shape(pose)}")
    require_finite(field_name, arr)
    return tuple(float(v) for v in arr)


def _word(field_name: str, word) -> str:
    if not isinstance(word, str) or word.upper() not in _SOLVERS:
        raise ConfigError(field_name, f"must be one of {WORDS}, got {word!r}")
    return word.upper()


def _words(field_name: str, words) -> tuple[str, ...]:
    if isinstance(words, str):
        raise ConfigError(field_name, "must be a sequence of words, not a single string")
    out = tuple(_word(field_name, w) for w in words)
    if not out:
        raise ConfigError(field_name, "must name at least one word")
    if len(set(out)) != len(out):
        raise ConfigError(field_name, f"must not repeat a word, got {out}")
    return out


# --------------------------------------------------------------------------------------------------
# 2-D paths
# --------------------------------------------------------------------------------------------------


def _advance(x: float, y: float, psi: float, kind: str, s: float, r: float):
    """Pose after ``s`` metres of segment ``kind`` (``"L"``, ``"S"``, ``"R"``) at radius ``r``."""
    if kind == "S":
        return x + s * math.cos(psi), y + s * math.sin(psi), psi
    sigma = 1.0 if kind == "R" else -1.0
    psi1 = psi + sigma * s / r
    return (
        x + sigma * r * (math.sin(psi1) - math.sin(psi)),
        y + sigma * r * (math.cos(psi) - math.cos(psi1)),
        psi1,
    )


@dataclass(frozen=True)
class DubinsPath:
    """A horizontal path of three segments: ``word`` letters, ``seg_lengths`` in metres.

    ``start = (x, y, psi)`` (m, m, rad). ``radius`` (m) is the turning radius of the arcs. An arc may
    be longer than ``2 pi radius`` (helical turns of a 3-D path are stored this way). Headings along
    the path are continuous (not wrapped); :meth:`end_pose` and :meth:`sample` return them unwrapped
    too, wrap them with :func:`auvguide.core.angles.wrap` when needed.
    """

    start: tuple[float, float, float]
    word: str
    radius: float
    seg_lengths: tuple[float, float, float]

    def __post_init__(self):
        object.__setattr__(self, "start", _pose("start", self.start, 3))
        object.__setattr__(self, "word", _word("word", self.word))
        require_positive("radius", self.radius)
        lengths = _pose("seg_lengths", self.seg_lengths, 3)
        if min(lengths) < 0.0:
            raise ConfigError("seg_lengths", f"must be >= 0, got {lengths}")
        object.__setattr__(self, "seg_lengths", lengths)
        object.__setattr__(self, "radius", float(self.radius))

    @property
    def length(self) -> float:
        """Total length (m)."""
        return float(sum(self.seg_lengths))

    @property
    def normalised(self) -> tuple[float, float, float]:
        """``(t, p, q)``: segment lengths divided by the radius (rad of turn for arcs)."""
        return tuple(s / self.radius for s in self.seg_lengths)

    def _knots(self):
        """Pose at the start of each segment and the cumulative arc length there."""
        poses = [self.start]
        s_cum = [0.0]
        x, y, psi = self.start
        for kind, s in zip(self.word, self.seg_lengths):
            x, y, psi = _advance(x, y, psi, kind, s, self.radius)
            poses.append((x, y, psi))
            s_cum.append(s_cum[-1] + s)
        return poses, s_cum

    def end_pose(self) -> tuple[float, float, float]:
        """``(x, y, psi)`` at the end of the path (psi unwrapped)."""
        return self._knots()[0][-1]

    def pose_at(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, psi)`` arrays at arc lengths ``s`` (m, clipped to ``[0, length]``)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        poses, s_cum = self._knots()
        x = np.empty_like(s)
        y = np.empty_like(s)
        psi = np.empty_like(s)
        # segment index of each sample: the last segment whose start is <= s (zero-length ones skipped)
        idx = np.searchsorted(np.asarray(s_cum[1:3]), s, side="right")
        for i, kind in enumerate(self.word):
            m = idx == i
            if not np.any(m):
                continue
            x0, y0, p0 = poses[i]
            ds = s[m] - s_cum[i]
            if kind == "S":
                x[m] = x0 + ds * math.cos(p0)
                y[m] = y0 + ds * math.sin(p0)
                psi[m] = p0
            else:
                sigma = 1.0 if kind == "R" else -1.0
                r = self.radius
                p1 = p0 + sigma * ds / r
                x[m] = x0 + sigma * r * (np.sin(p1) - math.sin(p0))
                y[m] = y0 + sigma * r * (math.cos(p0) - np.cos(p1))
                psi[m] = p1
        return x, y, psi

    def sample(self, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """Equally spaced samples along the path: ``(xy, psi)``, ``xy`` N x 2 (m), ``psi`` N (rad).

        The path is cut into ``n = max(1, floor(length / spacing))`` equal pieces, so the arc length
        between consecutive samples is ``length / n``, in ``[spacing, 2 spacing)`` (exactly
        ``spacing`` when it divides the length). The first sample is the start, the last the end.
        A zero-length path gives one sample.
        """
        spacing = require_positive("spacing", spacing)
        s = _equal_arclengths(self.length, spacing)
        x, y, psi = self.pose_at(s)
        return np.column_stack([x, y]), psi


def _equal_arclengths(length: float, spacing: float) -> np.ndarray:
    if length <= 0.0:
        return np.zeros(1)
    n = max(1, int(math.floor(length / spacing * (1.0 + 1e-12))))
    s = np.linspace(0.0, length, n + 1)
    s[-1] = length
    return s


def _normalised_problem(start, goal, radius):
    x0, y0, psi0 = start
    x1, y1, psi1 = goal
    # Mirror NED (x, y, psi) -> (x, -y, -psi): the standard formulas are written for L = angle
    # increasing in a right-handed plane; mirroring makes that a port turn, as our L is.
    dx, dy = x1 - x0, -(y1 - y0)
    d = math.hypot(dx, dy) / radius
    phi = math.atan2(dy, dx) if d > 0.0 else 0.0
    alpha = _mod2pi(-psi0 - phi)
    beta = _mod2pi(-psi1 - phi)
    return alpha, beta, d


def dubins_word(start, goal, radius: float, word: str) -> DubinsPath | None:
    """The path of one word from ``start = (x, y, psi)`` to ``goal`` (m, rad), or ``None`` if infeasible."""
    start = _pose("start", start, 3)
    goal = _pose("goal", goal, 3)
    radius = require_positive("radius", radius)
    word = _word("word", word)
    alpha, beta, d = _normalised_problem(start, goal, radius)
    sol = _SOLVERS[word](alpha, beta, d)
    if sol is None:
        return None
    return DubinsPath(start=start, word=word, radius=radius, seg_lengths=tuple(v * radius for v in sol))


def dubins_words(start, goal, radius: float) -> dict[str, DubinsPath | None]:
    """Every word's path (``None`` when the word is infeasible), keyed in :data:`WORDS` order."""
    return {w: dubins_word(start, goal, radius, w) for w in WORDS}


def dubins_lengths(start, goal, radius: float) -> dict[str, float]:
    """Every word's total length (m), ``math.inf`` for an infeasible word, keyed in :data:`WORDS` order."""
    return {w: (math.inf if p is None else p.length) for w, p in dubins_words(start, goal, radius).items()}


def dubins_shortest(
    start, goal, radius: float, *, words: Sequence[str] = WORDS, tie_rtol: float = 1e-9
) -> DubinsPath:
    """The shortest feasible path among ``words``; ties go to the word listed first in ``words``.

    Two words tie when their lengths differ by at most ``tie_rtol`` times the shortest length
    (plus 1e-12 m). Raises :class:`ConfigError` (field ``words``) if none of ``words`` is feasible.
    LSL and RSR are always feasible, so the default word set always has a solution.
    """
    words = _words("words", words)
    tie_rtol = require_positive("tie_rtol", tie_rtol, allow_zero=True)
    cands = [(w, dubins_word(start, goal, radius, w)) for w in words]
    feas = [(w, p) for w, p in cands if p is not None]
    if not feas:
        raise ConfigError("words", f"no feasible word among {words} for this start and goal")
    best = min(p.length for _, p in feas)
    tol = tie_rtol * best + 1e-12
    for _, p in feas:  # first in preference order among the tied
        if p.length <= best + tol:
            return p
    raise AssertionError("unreachable")  # pragma: no cover


# --------------------------------------------------------------------------------------------------
# 3-D paths
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Dubins3DPath:
    """A 3-D Dubins-airplane path: a horizontal :class:`DubinsPath` and a linear depth profile.

    ``start``/``goal`` are ``(x, y, z, psi)`` (NED m, rad). ``horizontal`` already contains the
    ``n_turns`` helical turns (on arc ``helix_on``). ``gamma`` (rad) is the constant flight-path
    angle, > 0 climbing (``gamma = atan2(-(z_goal - z_start), horizontal.length)``).
    ``base_length`` is the 2-D Dubins length before turns were added, at radius ``r_min``.
    """

    start: tuple[float, float, float, float]
    goal: tuple[float, float, float, float]
    horizontal: DubinsPath
    n_turns: int
    helix_on: str
    helix_mode: str
    gamma: float
    gamma_max: float
    r_min: float
    base_length: float

    @property
    def word(self) -> str:
        return self.horizontal.word

    @property
    def radius(self) -> float:
        """Turning radius actually used (m): ``r_min``, or larger with ``helix_mode="radius"``."""
        return self.horizontal.radius

    @property
    def horizontal_length(self) -> float:
        return self.horizontal.length

    @property
    def dz(self) -> float:
        return self.goal[2] - self.start[2]

    @property
    def length(self) -> float:
        """3-D length (m): ``sqrt(L_h^2 + dz^2) = L_h / cos(gamma)``."""
        return math.hypot(self.horizontal.length, self.dz)

    def pose_at(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(x, y, z, psi)`` arrays at 3-D arc lengths ``s`` (m, clipped to ``[0, length]``)."""
        s = np.clip(np.atleast_1d(np.asarray(s, dtype=float)), 0.0, self.length)
        L = self.length
        frac = s / L if L > 0.0 else np.zeros_like(s)
        x, y, psi = self.horizontal.pose_at(frac * self.horizontal.length)
        z = self.start[2] + frac * self.dz
        if L > 0.0:
            z[frac == 1.0] = self.goal[2]
        return x, y, z, psi

    def sample(self, spacing: float) -> tuple[np.ndarray, np.ndarray]:
        """Equally spaced samples along the 3-D arc length: ``(p_ned, psi)``, N x 3 (m) and N (rad).

        ``n = max(1, floor(length / spacing))`` equal pieces: the 3-D arc length between consecutive
        samples is ``length / n``, in ``[spacing, 2 spacing)``. First sample = start, last = goal.
        """
        spacing = require_positive("spacing", spacing)
        s = _equal_arclengths(self.length, spacing)
        x, y, z, psi = self.pose_at(s)
        p_ned = np.column_stack([x, y, z])
        # the end of the arc propagation equals the goal up to round-off (~1e-14 m): return the goal
        # itself so the last waypoint is exact; a larger gap would be a bug and is left visible
        if np.max(np.abs(p_ned[-1] - self.goal[:3])) <= 1e-9 * (1.0 + self.length):
            p_ned[-1] = self.goal[:3]
        return p_ned, psi


def _with_turns(path: DubinsPath, arc: int, k: int, radius: float | None = None) -> DubinsPath:
    r = path.radius if radius is None else radius
    seg = list(path.seg_lengths)
    seg[arc] += k * TWO_PI * r
    return DubinsPath(start=path.start, word=path.word, radius=r, seg_lengths=tuple(seg))


def dubins_3d(
    start,
    goal,
    radius: float,
    *,
    gamma_max: float = math.radians(15.0),
    word: str | None = None,
    words: Sequence[str] = WORDS,
    helix_on: str = "first",
    helix_mode: str = "turns",
    tie_rtol: float = 1e-9,
) -> Dubins3DPath:
    """3-D Dubins-airplane path from ``start = (x, y, z, psi)`` to ``goal`` (NED m, rad).

    ``radius`` (m): minimum turning radius of the horizontal projection. ``gamma_max`` (rad, in
    ``(0, pi/2)``): bound on the flight-path angle ``|gamma|``. ``word``: force one word (ConfigError
    if infeasible); otherwise the shortest of ``words`` with ties to the first listed. ``helix_on``:
    arc that receives extra full turns when the depth change needs more horizontal length than the
    2-D path has (``"first"``, ``"middle"`` (CCC words only), ``"last"``). ``helix_mode``:
    ``"turns"`` (k = ceil(...) circles of radius ``radius``, gamma below the bound) or ``"radius"``
    (k = floor(...) circles and the radius enlarged so that |gamma| = gamma_max exactly).
    """
    start = _pose("start", start, 4)
    goal = _pose("goal", goal, 4)
    radius = require_positive("radius", radius)
    gamma_max = require_positive("gamma_max", gamma_max)
    if not gamma_max < 0.5 * math.pi:
        raise ConfigError("gamma_max", f"must be in (0, pi/2) rad, got {gamma_max!r}")
    if helix_on not in HELIX_ARCS:
        raise ConfigError("helix_on", f"must be one of {tuple(HELIX_ARCS)}, got {helix_on!r}")
    if helix_mode not in HELIX_MODES:
        raise ConfigError("helix_mode", f"must be one of {HELIX_MODES}, got {helix_mode!r}")

    s2, g2 = (start[0], start[1], start[3]), (goal[0], goal[1], goal[3])
    if word is not None:
        base = dubins_word(s2, g2, radius, word)
        if base is None:
            raise ConfigError("word", f"{word!r} is infeasible for this start and goal at radius {radius} m")
    else:
        base = dubins_shortest(s2, g2, radius, words=words, tie_rtol=tie_rtol)

    dz = goal[2] - start[2]
    L_req = abs(dz) / math.tan(gamma_max)  # horizontal length needed at the bound
    arc = HELIX_ARCS[helix_on]
    horizontal = base
    n_turns = 0
    if base.length < L_req * (1.0 - 1e-12):
        if base.word[arc] == "S":
            raise ConfigError(
                "helix_on", f"arc {helix_on!r} of word {base.word} is straight; a helix needs a turn"
            )
        turn = TWO_PI * radius
        if helix_mode == "turns":
            n_turns = max(1, int(math.ceil((L_req - base.length) / turn - 1e-12)))
            horizontal = _with_turns(base, arc, n_turns)
        else:
            n_turns = int(math.floor((L_req - base.length) / turn + 1e-12))
            horizontal = _enlarge_radius(s2, g2, base.word, radius, arc, n_turns, L_req)

    gamma = math.atan2(-dz, horizontal.length)
    return Dubins3DPath(
        start=start,
        goal=goal,
        horizontal=horizontal,
        n_turns=n_turns,
        helix_on=helix_on,
        helix_mode=helix_mode,
        gamma=gamma,
        gamma_max=gamma_max,
        r_min=radius,
        base_length=base.length,
    )


def _enlarge_radius(s2, g2, word, r_min, arc, k, L_req) -> DubinsPath:
    """Radius R >= r_min (same word, ``k`` extra turns) whose horizontal length equals ``L_req``."""

    def f(R):
        p = dubins_word(s2, g2, R, word)
        if p is None:
            return None, None
        return p.length + k * TWO_PI * R - L_req, p

    lo = r_min
    hi = r_min
    f_hi, _ = f(hi)
    for _ in range(60):
        hi *= 2.0
        f_hi, _ = f(hi)
        if f_hi is None or f_hi >= 0.0:
            break
    if f_hi is None or f_hi < 0.0:
        raise ConfigError(
            "helix_mode",
            f"enlarging the radius of word {word} cannot make the path long enough; use helix_mode='turns'",
        )
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        f_mid, _ = f(mid)
        if f_mid is None:
            raise ConfigError("helix_mode", f"word {word} becomes infeasible while enlarging the radius")
        if f_mid < 0.0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-13 * hi:
            break
    f_end, p = f(hi)
    if p is None or abs(f_end) > 1e-6 * max(1.0, L_req):
        raise ConfigError("helix_mode", f"no radius of word {word} gives the required length")
    return _with_turns(p, arc, k)


# --------------------------------------------------------------------------------------------------
# the paper's curved scenario
# --------------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class CurvedPathParams:
    """Geometry of the paper's curved scenario ("Curved path tracking"), and how it is sampled.

    * ``radius`` (m): minimum turning radius, paper 20 m.
    * ``depth`` (m): depth of the final waypoint ``[0, 0, depth]`` (NED), paper 100 m.
    * ``heading_change`` (rad): goal heading minus start heading (start heading 0 = north), paper pi.
    * ``word``: force a Dubins word, or ``None`` for the shortest among ``words``, ties going to the
      first listed (default order :data:`WORDS`, so RLR before LRL for the paper's tie).
    * ``helix_on`` / ``helix_mode``: where the extra turns of the descent go and how (:func:`dubins_3d`).
    * ``gamma_max`` (rad): bound on the flight-path angle, default 15 deg (a pitch a REMUS 100
      holds comfortably; docs/paths.md says why).
    * ``spacing`` (m): 3-D arc length between waypoints (requested; the actual value is
      ``length / floor(length / spacing)``, at least ``spacing``).
    * ``acceptance_radius`` (m): the largest waypoint acceptance radius the waypoints will be used
      with. ``spacing`` and every actual distance between consecutive waypoints must exceed it,
      otherwise a vehicle can be inside two acceptance spheres at once. Default 8 m: the paper's
      ALOS rerun (R = 4 m for the other runs).
    """

    radius: float = 20.0
    depth: float = 100.0
    heading_change: float = math.pi
    word: str | None = None
    words: tuple[str, ...] = WORDS
    helix_on: str = "first"
    helix_mode: str = "turns"
    gamma_max: float = math.radians(15.0)
    spacing: float = 10.0
    acceptance_radius: float = 8.0
    tie_rtol: float = field(default=1e-9, repr=False)

    def __post_init__(self):
        require_positive("radius", self.radius)
        require_finite("depth", self.depth)
        require_finite("heading_change", self.heading_change)
        if self.word is not None:
            object.__setattr__(self, "word", _word("word", self.word))
        object.__setattr__(self, "words", _words("words", self.words))
        if self.helix_on not in HELIX_ARCS:
            raise ConfigError("helix_on", f"must be one of {tuple(HELIX_ARCS)}, got {self.helix_on!r}")
        if self.helix_mode not in HELIX_MODES:
            raise ConfigError("helix_mode", f"must be one of {HELIX_MODES}, got {self.helix_mode!r}")
        g = require_positive("gamma_max", self.gamma_max)
        if not g < 0.5 * math.pi:
            raise ConfigError("gamma_max", f"must be in (0, pi/2) rad, got {self.gamma_max!r}")
        require_positive("spacing", self.spacing)
        R = require_positive("acceptance_radius", self.acceptance_radius)
        if not self.spacing > R:
            raise ConfigError(
                "spacing",
                f"must exceed the acceptance radius ({R} m), got {self.spacing} m",
            )
        require_positive("tie_rtol", self.tie_rtol, allow_zero=True)


def paper_curved_path(params: CurvedPathParams | None = None, **overrides) -> Dubins3DPath:
    """The 3-D Dubins path of the paper's curved scenario: (0, 0, 0, psi=0) -> (0, 0, depth, heading_change)."""
    p = _curved_params(params, overrides)
    return dubins_3d(*_paper_problem(p), **_shape_kwargs(p))


def dubins_waypoints(
    start,
    goal,
    radius: float,
    *,
    spacing: float = 10.0,
    acceptance_radius: float = 8.0,
    gamma_max: float = math.radians(15.0),
    word: str | None = None,
    words: Sequence[str] = WORDS,
    helix_on: str = "first",
    helix_mode: str = "turns",
    tie_rtol: float = 1e-9,
) -> np.ndarray:
    """Waypoints (N x 3, NED m) sampled from :func:`dubins_3d` every ``spacing`` m of 3-D arc length.

    ``start``/``goal`` = ``(x, y, z, psi)``; the other arguments as in :func:`dubins_3d`. Raises
    :class:`ConfigError` (field ``spacing``) unless ``spacing > acceptance_radius`` and every distance
    between consecutive waypoints (a chord, shorter than the arc on a turn) exceeds
    ``acceptance_radius``, and if fewer than two waypoints result.
    """
    spacing = require_positive("spacing", spacing)
    R = require_positive("acceptance_radius", acceptance_radius)
    if not spacing > R:
        raise ConfigError("spacing", f"must exceed the acceptance radius ({R} m), got {spacing} m")
    path = dubins_3d(
        start, goal, radius, gamma_max=gamma_max, word=word, words=words,
        helix_on=helix_on, helix_mode=helix_mode, tie_rtol=tie_rtol,
    )
    wpts, _ = path.sample(spacing)
    if len(wpts) < 2 or path.length <= 0.0:
        raise ConfigError("spacing", f"the path ({path.length:.3f} m) leaves fewer than two distinct waypoints")
    chords = np.linalg.norm(np.diff(wpts, axis=0), axis=1)
    if not np.all(chords > R):
        raise ConfigError(
            "spacing",
            f"consecutive waypoints {chords.min():.3f} m apart, not more than the acceptance radius "
            f"{R} m; increase spacing",
        )
    return wpts


def paper_curved_waypoints(params: CurvedPathParams | None = None, **overrides) -> np.ndarray:
    """Waypoints (N x 3, NED m) of the paper's curved scenario, sampled from :func:`paper_curved_path`.

    ``params`` (or keyword overrides of :class:`CurvedPathParams` fields, e.g. ``word="LRL"``,
    ``helix_on="last"``, ``gamma_max=math.radians(10)``, ``spacing=12.0``). The first row is the
    origin, the last ``[0, 0, depth]``. Raises :class:`ConfigError` (field ``spacing``) if any two
    consecutive waypoints are not farther apart than ``acceptance_radius``.
    """
    p = _curved_params(params, overrides)
    return dubins_waypoints(*_paper_problem(p), spacing=p.spacing, acceptance_radius=p.acceptance_radius, **_shape_kwargs(p))


def _paper_problem(p: CurvedPathParams):
    """``(start, goal, radius)`` of the paper's curved scenario."""
    return (0.0, 0.0, 0.0, 0.0), (0.0, 0.0, p.depth, p.heading_change), p.radius


def _shape_kwargs(p: CurvedPathParams) -> dict:
    """The :func:`dubins_3d` keyword arguments held by ``p``."""
    return dict(gamma_max=p.gamma_max, word=p.word, words=p.words, helix_on=p.helix_on,
                helix_mode=p.helix_mode, tie_rtol=p.tie_rtol)


def _curved_params(params, overrides) -> CurvedPathParams:
    if params is None:
        return CurvedPathParams(**overrides)
    if not isinstance(params, CurvedPathParams):
        raise ConfigError("params", f"must be a CurvedPathParams, got {type(params).__name__}")
    if overrides:
        from dataclasses import replace

        return replace(params, **overrides)
    return params


__all__ = [
    "WORDS",
    "DubinsPath",
    "Dubins3DPath",
    "CurvedPathParams",
    "dubins_word",
    "dubins_words",
    "dubins_lengths",
    "dubins_shortest",
    "dubins_3d",
    "paper_curved_path",
    "paper_curved_waypoints",
    "dubins_waypoints",
]
