"""ROS 2 nodes around the library: guidance node, communication node, bringup and bag recorder.

Needs the ``ros`` extra (``pip install "auvguide[ros]"``: rclpy and the message wheels of ROS 2
Kilted, and ``rosbags``). Only :mod:`auvguide.ros.frames` is importable without it; every other
module imports ``rclpy`` and is imported lazily by ``auvguide ros ...``. See docs/ros2.md.
"""

INSTALL_HINT = 'the ROS 2 nodes need the ros extra: pip install "auvguide[ros]"'


def rclpy_available() -> bool:
    """True when ``import rclpy`` works in this process."""
    try:
        import rclpy  # noqa: F401
    except Exception:  # noqa: BLE001 - a missing wheel or a broken bootstrap both mean "not available"
        return False
    return True
