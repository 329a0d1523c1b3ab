"""The six panels of the paper's simulation figures, all laws overlaid and labelled.

Every function takes ``runs``: a mapping ``label -> result`` where a result is anything that returns the
channel arrays of docs/architecture.md by ``result["name"]`` (a SimulationResult or a dict), plus the
waypoints (N x 3 NED). Functions take ``ax=None`` (or ``fig=None``) and return the Figure.
Angles are shown in degrees, depth positive down as in NED.
"""

from __future__ import annotations

from typing import Mapping

import matplotlib

matplotlib.use("Agg", force=False)
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

PANELS = ("path3d", "planes", "errors", "crab", "commands", "lookahead")

_STYLE = {
    "alos": dict(color="tab:blue"),
    "alos-R8": dict(color="tab:cyan", linestyle="--"),
    "afxtlos": dict(color="tab:green"),
    "tvld-afxtlos": dict(color="tab:red"),
    "fxtlos": dict(color="tab:olive"),
    "los": dict(color="tab:gray"),
    "ilos": dict(color="tab:brown"),
}
_EXTRA = ["tab:purple", "tab:pink", "tab:orange", "black"]


def style_for(label: str, i: int = 0) -> dict:
    """Line style for a law label (stable colours across figures)."""
    if label in _STYLE:
        return dict(_STYLE[label])
    base = label.split("@")[0].split(" ")[0]
    if base in _STYLE:
        return dict(_STYLE[base], linestyle=":")
    return dict(color=_EXTRA[i % len(_EXTRA)])


def _new(fig, nrows=1, ncols=1, figsize=(7.0, 4.5), **kw):
    if fig is None:
        fig = plt.figure(figsize=figsize, constrained_layout=True)
    axes = fig.subplots(nrows, ncols, squeeze=False, **kw)
    return fig, axes


def _equal_3d(ax, point_sets) -> None:
    """One metre is the same length on the three axes (East, North, Down): limits span each axis's data,
    and the box's sides are in proportion to those spans."""
    pts = np.concatenate([np.asarray(p, dtype=float).reshape(-1, 3) for p in point_sets if len(p)])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = np.maximum(hi - lo, 1e-3 * max(float(np.max(hi - lo)), 1.0))
    pad = 0.02 * span
    ax.set_xlim(lo[1] - pad[1], hi[1] + pad[1])
    ax.set_ylim(lo[0] - pad[0], hi[0] + pad[0])
    ax.set_zlim(lo[2] - pad[2], hi[2] + pad[2])
    ax.set_box_aspect((span[1], span[0], span[2]))


def fig_path3d(runs: Mapping, waypoints, fig: Figure | None = None, title: str = "") -> Figure:
    """(a) 3-D path: North, East, Down (depth axis inverted), waypoints marked."""
    if fig is None:
        fig = plt.figure(figsize=(7.0, 5.5), constrained_layout=True)
    ax = fig.add_subplot(1, 1, 1, projection="3d")
    wp = np.asarray(waypoints, dtype=float)
    ax.plot(wp[:, 1], wp[:, 0], wp[:, 2], "k--", lw=1.0, label="path")
    ax.scatter(wp[:, 1], wp[:, 0], wp[:, 2], c="k", s=8)
    for i, (label, r) in enumerate(runs.items()):
        ax.plot(r["y"], r["x"], r["z"], lw=1.3, label=label, **style_for(label, i))
    ax.set_xlabel("East (m)")
    ax.set_ylabel("North (m)")
    ax.set_zlabel("Down (m)")
    _equal_3d(ax, [wp] + [np.column_stack([np.asarray(r["x"]), np.asarray(r["y"]), np.asarray(r["z"])]) for r in runs.values()])
    ax.invert_zaxis()
    ax.view_init(elev=25, azim=-60)
    ax.legend(loc="upper left", fontsize=8)
    ax.set_title(title or "3-D path tracking")
    return fig


def fig_planes(runs: Mapping, waypoints, fig: Figure | None = None, title: str = "") -> Figure:
    """(b) horizontal (North-East) and vertical (depth along path distance) planes."""
    fig, axes = _new(fig, 1, 2, figsize=(11.0, 4.5))
    axh, axv = axes[0]
    wp = np.asarray(waypoints, dtype=float)
    axh.plot(wp[:, 1], wp[:, 0], "k--", lw=1.0, label="path")
    axh.scatter(wp[:, 1], wp[:, 0], c="k", s=8)
    s_wp = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(wp[:, :2], axis=0), axis=1))])
    axv.plot(s_wp, wp[:, 2], "k--", lw=1.0, label="path")
    for i, (label, r) in enumerate(runs.items()):
        st = style_for(label, i)
        x, y, z = np.asarray(r["x"]), np.asarray(r["y"]), np.asarray(r["z"])
        axh.plot(y, x, lw=1.3, label=label, **st)
        s = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
        axv.plot(s, z, lw=1.3, label=label, **st)
    axh.set_xlabel("East (m)")
    axh.set_ylabel("North (m)")
    axh.set_aspect("equal", adjustable="datalim")
    axh.set_title("horizontal plane")
    axv.set_xlabel("horizontal distance travelled (m)")
    axv.set_ylabel("depth (m)")
    axv.invert_yaxis()
    axv.set_title("vertical plane")
    axh.legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return fig


def _two_rows(runs: Mapping, fig, top: str, bottom: str, ylabels, title: str, *, transform=None, zero_line=False,
              figsize=(8.0, 5.5)) -> Figure:
    """Two stacked panels against time: channel ``top`` above ``bottom``, one line per run."""
    fig, axes = _new(fig, 2, 1, figsize=figsize, sharex=True)
    for i, (label, r) in enumerate(runs.items()):
        st = style_for(label, i)
        for ax, name in ((axes[0, 0], top), (axes[1, 0], bottom)):
            y = np.asarray(r[name], dtype=float)
            ax.plot(r["t"], transform(name, y) if transform else y, lw=1.0, label=label, **st)
    for ax, ylabel in zip(axes[:, 0], ylabels):
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
        if zero_line:
            ax.axhline(0.0, color="k", lw=0.5)
    axes[1, 0].set_xlabel("time (s)")
    axes[0, 0].legend(fontsize=8)
    axes[0, 0].set_title(title)
    return fig


def fig_errors(runs: Mapping, fig: Figure | None = None, title: str = "") -> Figure:
    """(c) cross-track y_e and vertical-track z_e errors against time."""
    return _two_rows(runs, fig, "y_e", "z_e", ("cross-track $y_e$ (m)", "vertical-track $z_e$ (m)"),
                     title or "tracking errors", zero_line=True)


def fig_crab(runs: Mapping, fig: Figure | None = None, title: str = "") -> Figure:
    """(d) crab-angle estimates (solid) against the true crab angles (dashed), degrees."""
    fig, axes = _new(fig, 2, 1, figsize=(8.0, 5.5), sharex=True)
    for i, (label, r) in enumerate(runs.items()):
        st = style_for(label, i)
        st_true = dict(st, linestyle="--", alpha=0.6)
        for ax, est, true, sym in ((axes[0, 0], "beta_hat", "beta", "beta"), (axes[1, 0], "alpha_hat", "alpha", "alpha")):
            ax.plot(r["t"], np.degrees(r[est]), lw=1.0, label=f"{label} $\\hat\\{sym}$", **st)
            ax.plot(r["t"], np.degrees(r[true]), lw=0.8, label=f"{label} $\\{sym}$ (true)", **st_true)
    axes[0, 0].set_ylabel("horizontal crab $\\beta$ (deg)")
    axes[1, 0].set_ylabel("vertical crab $\\alpha$ (deg)")
    axes[1, 0].set_xlabel("time (s)")
    for ax in axes[:, 0]:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    axes[0, 0].set_title(title or "crab-angle estimates vs true")
    return fig


def _command_deg(name: str, y: np.ndarray) -> np.ndarray:
    return np.degrees(np.unwrap(y) if name == "psi_d" else y)


def fig_commands(runs: Mapping, fig: Figure | None = None, title: str = "") -> Figure:
    """(e) desired pitch theta_d and yaw psi_d from the guidance laws, degrees (yaw unwrapped)."""
    return _two_rows(runs, fig, "theta_d", "psi_d", ("pitch command $\\theta_d$ (deg)", "yaw command $\\psi_d$ (deg, unwrapped)"),
                     title or "pitch and yaw commands", transform=_command_deg)


def fig_lookahead(runs: Mapping, fig: Figure | None = None, title: str = "") -> Figure:
    """(f) horizontal and vertical look-ahead distances used by each law.

    Laws with the same constant look-ahead (ALOS and AFxTLOS both use 20 m) would draw the same line:
    earlier laws are drawn wider and dashed underneath later ones, and a constant distance is written in
    the legend, so that no law hides another."""
    fig, axes = _new(fig, 2, 1, figsize=(8.0, 5.0), sharex=True)
    n = max(len(runs), 1)
    dashes = [(None, None), (6, 3), (2, 2), (8, 2, 2, 2), (1, 1)]
    for ax, name in ((axes[0, 0], "Delta_h"), (axes[1, 0], "Delta_v")):
        for i, (label, r) in enumerate(runs.items()):
            st = style_for(label, i)
            st.pop("linestyle", None)
            y = np.asarray(r[name], dtype=float)
            fin = y[np.isfinite(y)]
            text = label
            if fin.size and np.ptp(fin) < 1e-9:
                text = f"{label} (constant {fin[0]:.3g} m)"
            d = dashes[i % len(dashes)]
            line, = ax.plot(r["t"], y, lw=1.2 + 2.0 * (n - 1 - i) / max(n - 1, 1), label=text, zorder=2 + i, **st)
            if d[0] is not None:
                line.set_dashes(d)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    axes[0, 0].set_ylabel("$\\Delta_h$ (m)")
    axes[1, 0].set_ylabel("$\\Delta_v$ (m)")
    axes[1, 0].set_xlabel("time (s)")
    axes[0, 0].set_title(title or "look-ahead distances")
    return fig


def paper_figures(runs: Mapping, waypoints, title: str = "") -> dict[str, Figure]:
    """All six panels: ``{panel name: Figure}`` with names from :data:`PANELS`."""
    return {
        "path3d": fig_path3d(runs, waypoints, title=f"{title}: 3-D path" if title else ""),
        "planes": fig_planes(runs, waypoints, title=title),
        "errors": fig_errors(runs, title=f"{title}: tracking errors" if title else ""),
        "crab": fig_crab(runs, title=f"{title}: crab angles" if title else ""),
        "commands": fig_commands(runs, title=f"{title}: commands" if title else ""),
        "lookahead": fig_lookahead(runs, title=f"{title}: look-ahead" if title else ""),
    }


def save_figures(figs: Mapping[str, Figure], out_dir, prefix: str) -> list:
    """Save figures as ``out_dir/<prefix>_<panel>.png`` and close them; return the paths."""
    from pathlib import Path

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, fig in figs.items():
        p = out / f"{prefix}_{name}.png"
        fig.savefig(p, dpi=110)
        plt.close(fig)
        paths.append(p)
    return paths
