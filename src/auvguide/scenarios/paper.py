"""The numbers the paper reports for its simulation study (section "Simulation"), for side-by-side tables.

Straight path: RMSE of cross-/vertical-track error (m) and of the horizontal (beta) / vertical (alpha)
crab-angle estimates (deg). Curved path: the same; ALOS "fails ... under the original waypoint switching
condition" (R = 4 m) and the quoted ALOS numbers are read here as its R = 8 m run. Relative reductions as
quoted in the paper's text (TVLD-AFxTLOS vs ALOS on the curved path).
"""

from __future__ import annotations

PAPER_RESULTS: dict[str, dict[str, dict[str, float]]] = {
    "straight": {
        "alos": {"rmse_cross_track_m": 0.81, "rmse_vertical_track_m": 0.99, "rmse_beta_deg": 5.44, "rmse_alpha_deg": 4.72},
        "afxtlos": {"rmse_cross_track_m": 0.47, "rmse_vertical_track_m": 0.79, "rmse_beta_deg": 3.46, "rmse_alpha_deg": 3.78},
        "tvld-afxtlos": {"rmse_cross_track_m": 0.44, "rmse_vertical_track_m": 0.43, "rmse_beta_deg": 3.15, "rmse_alpha_deg": 3.63},
    },
    "curved": {
        "alos-R8": {"rmse_cross_track_m": 3.40, "rmse_vertical_track_m": 1.72, "rmse_beta_deg": 8.46, "rmse_alpha_deg": 20.74},
        "afxtlos": {"rmse_cross_track_m": 1.67, "rmse_vertical_track_m": 1.08, "rmse_beta_deg": 6.21, "rmse_alpha_deg": 13.87},
        "tvld-afxtlos": {"rmse_cross_track_m": 1.04, "rmse_vertical_track_m": 0.56, "rmse_beta_deg": 5.85, "rmse_alpha_deg": 11.95},
    },
}

#: Relative reductions quoted in the paper's text: (experiment, law, baseline, metric) -> percent.
PAPER_REDUCTIONS: dict[tuple[str, str, str, str], float] = {
    ("curved", "tvld-afxtlos", "alos-R8", "rmse_cross_track_m"): 69.37,
    ("curved", "tvld-afxtlos", "alos-R8", "rmse_vertical_track_m"): 67.46,
    ("curved", "tvld-afxtlos", "alos-R8", "rmse_beta_deg"): 32.27,
    ("curved", "tvld-afxtlos", "alos-R8", "rmse_alpha_deg"): 42.40,
}

#: Qualitative claims whose truth `reproduce` reports (checked on our numbers).
PAPER_ORDERINGS = (
    "fixed-time laws below ALOS in cross-track RMSE",
    "fixed-time laws below ALOS in vertical-track RMSE",
    "fixed-time laws below ALOS in crab-angle RMSE (both angles)",
    "TVLD-AFxTLOS best on the curved path",
    "ALOS fails to complete the curve at R = 4 m",
)
