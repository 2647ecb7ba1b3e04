"""Shared fixtures. Every ROS process a test starts keeps DDS on loopback (config/fastdds_loopback.xml)
and gets a ROS_DOMAIN_ID of its own test session, so parallel runs do not cross-talk."""
import os
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

PROFILE = str(ROOT / "config" / "fastdds_loopback.xml")
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = PROFILE
os.environ["FASTDDS_DEFAULT_PROFILES_FILE"] = PROFILE
os.environ["RMW_IMPLEMENTATION"] = "rmw_fastrtps_cpp"
# a domain per test session (1..200), derived from the pid
os.environ["ROS_DOMAIN_ID"] = str(int(os.environ.get("FLEXARM_TEST_DOMAIN", (os.getpid() % 200) + 1)))


def thin_links(**kw):
    from flexarm_ros.core.config import LinkParams

    return (LinkParams(length=8.0, area=3.84e-4, inertia=1.5e-7, **kw),
            LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9, **kw))


def thick_links(**kw):
    from flexarm_ros.core.config import LinkParams

    return (LinkParams(length=0.25, area=3.84e-4, inertia=1.5e-7, **kw),
            LinkParams(length=0.25, area=7.3e-5, inertia=8.218e-9, **kw))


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
