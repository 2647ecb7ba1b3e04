"""Build the ROS interface packages flexarm_ros serves (control_msgs, simulation_interfaces) from interfaces/.

    python scripts/build_interfaces.py            # build if needed; print the install prefix
    python scripts/build_interfaces.py --force    # rebuild
    python scripts/build_interfaces.py --source DIR --prefix DIR   # build other sources (scratch checks)

Neither package is a wheel. On a ROS 2 install the system's packages are used and nothing is built
(never shadow them); here the PyPI rosidl toolchain (requirements-interfaces.txt) builds our field-for-
field copies with the system compiler (gcc, cmake, ninja), once: the install goes to a cache keyed by
the definitions, the toolchain's pins and the Python version
(``$FLEXARM_INTERFACES_CACHE``, default ``~/.cache/flexarm_ros/interfaces/<key>``), so every later
run, and every fresh clone on the machine, reuses it. scripts/setup.sh calls this and puts the
prefix on PYTHONPATH and LD_LIBRARY_PATH.

Two fixes the PyPI toolchain needs (../shared/ROS_ON_THIS_MACHINE.md): the generator_py CMake exports
of the wheels carry the wheel builder's Python and numpy include paths (rewritten to this venv's,
idempotently), and the generators find their typesupports through AMENT_PREFIX_PATH (set to the venv).
"""
from __future__ import annotations

import argparse
import hashlib
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("control_msgs", "simulation_interfaces")
BUILDER_PATHS = ("/opt/python/cp311-cp311/include/python3.11",
                 "/opt/python/cp311-cp311/lib/python3.11/site-packages/numpy/_core/include")


def system_has_them() -> bool:
    """Does a ROS install (not our cache) provide both packages? Then nothing is built."""
    cache = str(cache_root())
    for pkg in PACKAGES:
        try:
            mod = __import__(pkg)
        except ImportError:
            return False
        if cache in str(getattr(mod, "__file__", "") or ""):
            return False
    return "AMENT_PREFIX_PATH" in os.environ and Path("/opt/ros").exists()


def cache_root() -> Path:
    return Path(os.environ.get("FLEXARM_INTERFACES_CACHE", Path.home() / ".cache" / "flexarm_ros" / "interfaces"))


def key(source: Path) -> str:
    h = hashlib.sha256()
    for f in sorted(p for p in source.rglob("*") if p.is_file() and p.name != "COLCON_IGNORE"):
        h.update(str(f.relative_to(source)).encode())
        h.update(f.read_bytes())
    h.update((ROOT / "requirements-interfaces.txt").read_bytes())
    h.update(sys.version.encode())
    return h.hexdigest()[:16]


def fix_toolchain(venv: Path) -> int:
    """Rewrite the wheel builder's include paths in the generator_py exports; the number of files changed."""
    import numpy

    ours = (sysconfig.get_paths()["include"], numpy.get_include())
    changed = 0
    for f in (venv / "share").glob("*/cmake/*__rosidl_generator_pyExport.cmake"):
        text = f.read_text()
        new = text
        for theirs, mine in zip(BUILDER_PATHS, ours):
            new = new.replace(theirs, mine)
        if new != text:
            f.write_text(new)
            changed += 1
    return changed


def build(source: Path, prefix: Path, log) -> float:
    """colcon-build every package under source into prefix (merged); seconds taken."""
    venv = Path(sys.prefix)
    fix_toolchain(venv)
    for tool in ("cmake", "ninja", "gcc", "g++"):
        if shutil.which(tool) is None:
            raise SystemExit(f"build_interfaces: {tool} not found (needed to build {', '.join(PACKAGES)}: "
                             "install it, e.g. apt install cmake ninja-build g++)")
    env = {**os.environ, "AMENT_PREFIX_PATH": str(venv), "CMAKE_PREFIX_PATH": str(venv),
           "PATH": f"{venv / 'bin'}{os.pathsep}{os.environ.get('PATH', '')}"}
    work = Path(tempfile.mkdtemp(prefix="flexarm_interfaces_"))
    t0 = time.monotonic()
    try:
        # each package directory as a base path: interfaces/ itself carries a COLCON_IGNORE, so that a ROS
        # workspace holding this repository never builds them over the system's packages
        packages = sorted(str(p.parent) for p in source.glob("*/package.xml"))
        cmd = [str(venv / "bin" / "colcon"), "--log-base", str(work / "log"), "build", "--base-paths", *packages,
               "--build-base", str(work / "build"), "--install-base", str(prefix), "--merge-install",
               "--event-handlers", "console_direct-", "--cmake-args", "-G", "Ninja", "-DBUILD_TESTING=OFF",
               "-DCMAKE_BUILD_TYPE=Release", f"-DPython3_EXECUTABLE={sys.executable}"]
        res = subprocess.run(cmd, env=env, cwd=work, stdout=log, stderr=subprocess.STDOUT)
        if res.returncode:
            raise SystemExit(f"build_interfaces: colcon build failed ({res.returncode}); log: {log.name}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return time.monotonic() - t0


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--force", action="store_true", help="rebuild even if the cache has this build")
    p.add_argument("--source", type=Path, default=ROOT / "interfaces", help="packages to build (default interfaces/)")
    p.add_argument("--prefix", type=Path, default=None, help="install here instead of the cache")
    a = p.parse_args()
    if a.prefix is None and a.source == ROOT / "interfaces" and system_has_them():
        print("", end="")  # a ROS install has them: nothing to put on the paths
        return 0
    prefix = a.prefix or cache_root() / key(a.source) / "install"
    done = prefix / ".flexarm_complete"
    if done.exists() and not a.force:
        print(prefix)
        return 0
    tmp = prefix.with_name(prefix.name + f".tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.parent.mkdir(parents=True, exist_ok=True)
    log_path = tmp.parent / "build.log"
    print(f"building the interface packages {', '.join(PACKAGES)} (first set-up only, ~1-3 min) ...",
          file=sys.stderr)
    with open(log_path, "w") as log:
        seconds = build(a.source, tmp, log)
    (tmp / ".flexarm_complete").write_text(f"built in {seconds:.1f} s\n")
    if prefix.exists():
        shutil.rmtree(prefix)
    tmp.rename(prefix)  # atomic: a concurrent set-up sees no half-built prefix
    print(f"interface packages built in {seconds:.1f} s into {prefix}", file=sys.stderr)
    print(prefix)
    return 0


if __name__ == "__main__":
    sys.exit(main())
