"""Figures of ``auvguide analyze`` (several runs against one plan): tracks on the plan, depth
profiles, estimated vs measured crab angles; surfacing and switching periods shaded."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from auvguide.plotting.figures import style_for


def _plt():
    import matplotlib

    matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    return plt


def _shade(ax, surf, sw, first: bool):
    for i, (a, b) in enumerate(surf):
        ax.axvspan(a, max(b, a + 0.2), color="tab:cyan", alpha=0.15, zorder=0,
                   label="surfacing" if first and i == 0 else None)
    for i, (a, b) in enumerate(sw):
        ax.axvspan(a, b, color="0.6", alpha=0.2, zorder=0, label="switching" if first and i == 0 else None)


def analysis_figures(out: Path, wp, runs: dict, errs: dict, shading: dict) -> list[str]:
    """Write ``analyze_tracks.png``, ``analyze_depth.png``, ``analyze_crab.png``; return their names."""
    plt = _plt()
    wp = np.asarray(wp, dtype=float)
    files = []
    fig, ax = plt.subplots(figsize=(6.5, 6.0), constrained_layout=True)
    ax.plot(wp[:, 1], wp[:, 0], "k--", lw=1.0, label="plan")
    ax.scatter(wp[:, 1], wp[:, 0], c="k", s=14, zorder=3)
    for i, (name, e) in enumerate(errs.items()):
        law = runs[name].meta.get("law") or name
        ax.plot(e["y"], e["x"], lw=1.2, label=name, **style_for(str(law), i))
    ax.set_xlabel("East (m)")
    ax.set_ylabel("North (m)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    ax.set_title("Horizontal tracks on the plan", fontsize=9)
    fig.savefig(out / "analyze_tracks.png", dpi=110)
    plt.close(fig)
    files.append("analyze_tracks.png")

    n = len(errs)
    fig, axes = plt.subplots(n, 1, figsize=(8.0, 2.0 * n + 0.8), sharex=True, squeeze=False, constrained_layout=True)
    for j, (ax, (name, e)) in enumerate(zip(axes[:, 0], errs.items())):
        surf, sw = shading[name]
        _shade(ax, surf, sw, j == 0)
        ax.plot(e["t"], e["z"], lw=1.1, label="depth")
        ax.plot(e["t"], e["z"] - e["z_e"], "k--", lw=0.8, label="plan depth")
        ax.invert_yaxis()
        ax.set_ylabel(f"{name}\ndepth (m)", fontsize=7)
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize=7, ncol=4)
    axes[-1, 0].set_xlabel("t (s)")
    axes[0, 0].set_title("Depth profiles (shaded: surfacing, switching)", fontsize=9)
    fig.savefig(out / "analyze_depth.png", dpi=110)
    plt.close(fig)
    files.append("analyze_depth.png")

    fig, axes = plt.subplots(n, 2, figsize=(10.0, 2.0 * n + 0.8), sharex=True, squeeze=False, constrained_layout=True)
    for j, (name, r) in enumerate(runs.items()):
        a = r.active
        surf, sw = shading[name]
        for col, ang in enumerate(("alpha", "beta")):
            ax = axes[j, col]
            _shade(ax, surf, sw, j == 0 and col == 0)
            if ang in a:
                ax.plot(a["t"], np.degrees(a[ang]), color="0.6", lw=0.6, label=f"{ang} (measured)")
            if f"{ang}_hat" in a:
                ax.plot(a["t"], np.degrees(a[f"{ang}_hat"]), color="tab:blue", lw=1.2, label=f"{ang}_hat")
            ax.set_ylabel(f"{name}\n(deg)", fontsize=7)
            ax.grid(alpha=0.3)
            if j == 0:
                ax.legend(fontsize=7)
    for col in range(2):
        axes[-1, col].set_xlabel("t (s)")
    axes[0, 0].set_title("Vertical crab angle: estimate vs measured", fontsize=9)
    axes[0, 1].set_title("Horizontal crab angle: estimate vs measured", fontsize=9)
    fig.savefig(out / "analyze_crab.png", dpi=110)
    plt.close(fig)
    files.append("analyze_crab.png")
    return files
