#!/usr/bin/env bash
# Set up (first run only: the runtime set, requirements.txt) and start the simulator with the default
# configuration (the paper's thin arm). Extra arguments go to the node, e.g.
#   ./run_sim.sh --ros-args --params-file config/thick_arm.yaml
set -e
cd "$(dirname "$0")"
FLEXARM_SETUP=runtime . scripts/setup.sh
if [ $# -eq 0 ]; then
  set -- --ros-args --params-file config/thin_arm.yaml
  echo "run_sim.sh: the paper's thin arm in real time (Ctrl-C stops). Next, in another terminal:" \
       ". scripts/setup.sh && python -m flexarm_ros.pd_controller --ros-args -p target:=\"[0.5, 0.5]\"" \
       "(its default gains are this arm's); the README's workflow tests a controller in lockstep" >&2
fi
exec python -m flexarm_ros.sim "$@"
