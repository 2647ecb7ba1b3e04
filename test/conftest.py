"""Shared fixtures. Every ROS process a test starts keeps DDS on loopback (config/fastdds_loopback.xml)
and gets a ROS_DOMAIN_ID of its own test session, so parallel runs do not cross-talk."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent))
pytest_plugins = ["skipcheck"]  # markers physics / ros / slow; no skip of a required dependency

PROFILE = str(ROOT / "config" / "fastdds_loopback.xml")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = PROFILE
os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = PROFILE
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
# a domain per test session, reserved on this host in the safe range 1-100 (harness.domains), unless
# FLEXARM_TEST_DOMAIN names one; the sims and controllers the tests start inherit it
if os.environ.get("FLEXARM_TEST_DOMAIN"):
    os.environ["ROS_DOMAIN_ID"] = str(int(os.environ["FLEXARM_TEST_DOMAIN"]))
else:
    from flexarm_ros.harness.domains import reserve_into_environment

    reserve_into_environment()


@pytest.fixture(scope="session", autouse=True)
def process_logs(tmp_path_factory):
    """The logs of the processes tests start without naming one go to this session's temporary dir, which
    pytest prunes (it keeps the last three sessions'), not to /tmp where they would pile up."""
    os.environ["FLEXARM_LOG_DIR"] = str(tmp_path_factory.mktemp("process_logs"))
    yield


@pytest.fixture(scope="session", autouse=True)
def ray_temp_dir():
    """Ray's session folders (logs, sockets) under a folder of this test session's, removed at its end: they piled
    up in /tmp/ray, ~2 MB a cluster. Short and under /tmp (a unix socket's path holds ~107 characters, and Ray
    reads RAY_TMPDIR before TMPDIR); every cluster a test starts is stopped by then."""
    import shutil
    import tempfile

    folder = tempfile.mkdtemp(prefix="flexarm_ray_", dir="/tmp")
    os.environ["RAY_TMPDIR"] = folder
    yield
    shutil.rmtree(folder, ignore_errors=True)


def thin_links(**kw):
    """The paper's thin arm (core.config.THIN_LINKS, the sim's per-link defaults), with `kw` on every link."""
    from dataclasses import replace

    from flexarm_ros.core.config import THIN_LINKS

    return tuple(replace(lk, **kw) for lk in THIN_LINKS)


def thick_links(**kw):
    """The paper's thick arm: the thin arm's sections on 0.25 m links (Zohoor & Kakavand 2013, Figs. 7–10)."""
    return thin_links(length=0.25, **kw)


@pytest.fixture
def root():
    return ROOT


@pytest.fixture(scope="module")
def ros_context():
    """rclpy initialised for the module's test nodes (on loopback, see above)."""
    import rclpy

    from rosutil import SimProcess

    rclpy.init()
    yield
    SimProcess.stop_all()  # whatever a failing test left running
    rclpy.shutdown()


@pytest.fixture
def probe(ros_context):
    """A Probe node (rosutil) for one test, on the module's rclpy context."""
    from rosutil import Probe

    node = Probe()
    yield node
    node.destroy_node()
