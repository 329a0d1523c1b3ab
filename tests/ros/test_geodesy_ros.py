"""The ROS path's latitude/longitude conversion is the backseat's exact local tangent plane.

Both nodes convert with the mission's :class:`~auvguide.backseat.geodesy.LocalFrame` (the
communication node's driver for ``$OSI``, the guidance node for ``gps/fix``; the node tests check
that each uses it). Here that frame, as a mission file of the node pair builds it, is checked
against an independent implementation (``pymap3d.geodetic2ned``) up to 10 km from the origin in
every direction. Pure: no rclpy needed.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from tests.ros.conftest import mission_text

pymap3d = pytest.importorskip("pymap3d")


def test_mission_frame_is_the_exact_local_tangent_plane(tmp_path):
    from auvguide.backseat.geodesy import LocalFrame
    from auvguide.backseat.mission import load_mission

    path = tmp_path / "m.toml"
    path.write_text(mission_text([(0.0, 0.0, 5.0), (600.0, 0.0, 5.0)], navigation="filter = true"))
    m = load_mission(path)
    fr = m.frame
    assert m.geodesy == "ltp" and fr.projection == "ltp"
    flat = LocalFrame(fr.lat0_deg, fr.lon0_deg, projection="flat-earth")
    worst, worst_flat = 0.0, 0.0
    for r in (10.0, 100.0, 1000.0, 5000.0, 10000.0):
        for az in np.radians(np.arange(0.0, 360.0, 15.0)):
            n0, e0 = r * math.cos(az), r * math.sin(az)
            lat, lon, _ = pymap3d.ned2geodetic(n0, e0, 0.0, fr.lat0_deg, fr.lon0_deg, 0.0)
            n, e, _ = pymap3d.geodetic2ned(lat, lon, 0.0, fr.lat0_deg, fr.lon0_deg, 0.0)  # the surface point
            x, y = fr.to_ne(lat, lon)
            worst = max(worst, math.hypot(x - n, y - e))
            xf, yf = flat.to_ne(lat, lon)
            worst_flat = max(worst_flat, math.hypot(xf - n, yf - e))
    assert worst < 1e-6, worst
    assert worst_flat > 1.0  # what the flat-earth projection would cost at 5-10 km
