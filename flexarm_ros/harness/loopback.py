"""Keep DDS on loopback: every flexarm_ros process calls ensure_loopback() before rclpy.init().

The machines this runs on may send traffic to 127.0.0.1 only, and Fast DDS
multicasts discovery by default. Variables already set by the user are kept
(a deployment on a real robot network sets its own), missing ones are filled
with the loopback profile shipped in config/.
"""
from __future__ import annotations

import os
from pathlib import Path


def loopback_profile() -> str:
    """Path of config/fastdds_loopback.xml: installed share/ first, else the source tree."""
    here = Path(__file__).resolve()
    candidates = [here.parents[2] / "config" / "fastdds_loopback.xml"]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.insert(0, Path(get_package_share_directory("flexarm_ros")) / "config" / "fastdds_loopback.xml")
    except Exception:  # ament index absent (plain venv) or package not installed
        pass
    for c in candidates:
        if c.is_file():
            return str(c)
    raise FileNotFoundError("fastdds_loopback.xml not found in share/flexarm_ros/config or the source tree")


def ensure_loopback(environ: dict | None = None) -> dict:
    """Fill the DDS environment variables for loopback-only discovery; returns the environment."""
    env = os.environ if environ is None else environ
    env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    if "FASTRTPS_DEFAULT_PROFILES_FILE" not in env or "FASTDDS_DEFAULT_PROFILES_FILE" not in env:
        profile = env.get("FASTDDS_DEFAULT_PROFILES_FILE") or env.get("FASTRTPS_DEFAULT_PROFILES_FILE") \
            or loopback_profile()
        env["FASTRTPS_DEFAULT_PROFILES_FILE"] = profile
        env["FASTDDS_DEFAULT_PROFILES_FILE"] = profile
    env.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
    return env
