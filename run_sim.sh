#!/usr/bin/env bash
# Set up (first run only: the runtime set, requirements.txt) and start the simulator with the default
# configuration (the paper's thin arm). Extra arguments go to the node, e.g.
#   ./run_sim.sh --ros-args --params-file config/thick_arm.yaml
set -e
cd "$(dirname "$0")"
FLEXARM_SETUP=runtime . scripts/setup.sh
if [ $# -eq 0 ]; then
  set -- --ros-args --params-file config/thin_arm.yaml
  # the hint is the README's lockstep recipe (keep the two alike): a PD in real time on this arm depends on the
  # machine (its stiff default gains, a step to the target, faulted within 4 s in a slow hour; in lockstep it held
  # but had not settled after 30 s)
  echo "run_sim.sh: the paper's thin arm in real time (Ctrl-C stops). A first controller, the same on every machine" \
       "(lockstep, the README's workflow): ./run_sim.sh --ros-args --params-file config/thick_arm.yaml" \
       "-p lockstep:=true -p link1.damping_ratio:=0.01 -p link2.damping_ratio:=0.01, then in another terminal:" \
       ". scripts/setup.sh && python -m flexarm_ros.pd_controller --ros-args -p target:=\"[0.6, -0.8]\"" \
       "-p kp:=\"[5.0, 0.5]\" -p kd:=\"[0.2, 0.02]\" (at the target at t = 1.177 s); real time: the README's" \
       "real-time recipe" >&2
fi
exec python -m flexarm_ros.sim "$@"
