"""A pytest plugin (loaded by conftest.py): every test is marked `physics` or `ros`, and a skip is allowed
only for a declared optional dependency — a missing required one fails the run, whatever else passed.

    pytest -m physics test      # the physics core and the offline tools, no ROS process (minutes)
    pytest -m "ros and not slow" test
"""
import pytest

#: the only reasons a test may be skipped for: the optional dependencies (bench/requirements-bench.txt)
OPTIONAL_SKIPS = ("optional dependency:",)


def pytest_configure(config):
    config.addinivalue_line("markers", "physics: no ROS process runs (the core, the offline tools, the CLIs' checks)")
    config.addinivalue_line("markers", "ros: real rclpy nodes or the sim's processes over loopback DDS")
    config.addinivalue_line("markers", "slow: over ~28 s on a fresh clone of the 2-core machine (docs/benchmarks.md)")


def pytest_collection_modifyitems(config, items):
    """A test without an explicit physics / ros mark is `ros` when it uses the ROS fixtures or lives in a
    test_ros_* module, else `physics`."""
    for item in items:
        if {m.name for m in item.iter_markers()} & {"physics", "ros"}:
            continue
        ros = item.module.__name__.startswith("test_ros_") or {"ros_context", "probe"} & set(item.fixturenames)
        item.add_marker(pytest.mark.ros if ros else pytest.mark.physics)


@pytest.hookimpl(trylast=True)
def pytest_sessionfinish(session, exitstatus):
    reporter = session.config.pluginmanager.get_plugin("terminalreporter")
    if reporter is None:
        return
    skipped = reporter.stats.get("skipped", [])

    def reason(report) -> str:
        r = report.longrepr
        return r[2] if isinstance(r, tuple) and len(r) == 3 else str(r)

    undeclared = [r for r in skipped if not any(o in reason(r) for o in OPTIONAL_SKIPS)]
    reporter.write_sep("-", f"skipped: {len(skipped)}, of them declared optional: {len(skipped) - len(undeclared)}")
    for r in skipped:
        reporter.write_line(f"{'UNDECLARED ' if r in undeclared else ''}{r.nodeid}: {reason(r)}")
    if undeclared:
        reporter.write_line(f"FAILED: {len(undeclared)} test(s) skipped for a reason not declared optional "
                            f"(test/skipcheck.py OPTIONAL_SKIPS): a required dependency is missing", red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
