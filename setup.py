from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

package_name = "flexarm_ros"


def requirements(name: str) -> list:
    """The pinned requirements of a requirements file beside this one (comments and -r lines dropped)."""
    path = Path(__file__).resolve().parent / name
    lines = path.read_text().splitlines() if path.is_file() else []
    return [r for r in (ln.split("#", 1)[0].strip() for ln in lines) if r and not r.startswith("-")]


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test", "bench"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*")),
        ("share/" + package_name + "/launch", glob("launch/*.launch.xml")),
        ("share/" + package_name + "/rviz", glob("rviz/*.rviz")),
    ],
    # the runtime set comes from package.xml (rosdep) on a ROS install; requirements.txt pins it for a venv
    install_requires=["setuptools"],
    # the Gymnasium environments, sweeps, tests and benches (pip install .[extras]; ./run_tests.sh)
    extras_require={"extras": requirements("requirements-extras.txt")},
    zip_safe=False,  # numba caches compiled code beside the sources (or per user when read-only)
    maintainer="flexarm_ros developers",
    maintainer_email="flexarm@example.com",
    description="Real-time flexible-link manipulator simulator for ROS 2",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim = flexarm_ros.sim:main",
            "pd_controller = flexarm_ros.pd_controller:main",
            "lqg_controller = flexarm_ros.lqg_controller:main",
            "lqr_controller = flexarm_ros.lqr_controller:main",  # the LQG's old name, kept
            "controller = flexarm_ros.controller:main",
            "offline = flexarm_ros.offline:main",
            "figures = flexarm_ros.figures:main",
            "describe = flexarm_ros.describe:main",
            "record = flexarm_ros.record:main",
            "plot = flexarm_ros.plot:main",
            "evaluate = flexarm_ros.evaluate:main",
            "linearize = flexarm_ros.linearize:main",
            "frequencies = flexarm_ros.frequencies:main",
            "identify = flexarm_ros.identify:main",
            "sweep = flexarm_ros.sweep.cli:main",
        ],
    },
)
