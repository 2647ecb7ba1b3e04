#!/usr/bin/env bash
# The README's controller recipe, recorded with `record` and drawn with `plot`:
# docs/figures/controller_run.png (the image in the README). About 15 s.
set -e
cd "$(dirname "$0")/.."
. scripts/setup.sh
export ROS_DOMAIN_ID=$(( ($$ % 100) + 1 ))  # its own domain: no cross-talk with a sim you have running
out="${1:-docs/figures/controller_run.png}"
bag="$(mktemp -d)/controller_run"
python -m flexarm_ros.sim --ros-args --params-file config/thick_arm.yaml \
    -p link1.damping_ratio:=0.01 -p link2.damping_ratio:=0.01 & sim=$!
sleep 3
python -m flexarm_ros.record -o "$bag" --duration 9 & rec=$!
sleep 4   # discovery, then the controller starts
python -m flexarm_ros.pd_controller --ros-args -p target:="[0.6, -0.8]" -p kp:="[5.0, 0.5]" -p kd:="[0.2, 0.02]" & pd=$!
wait $rec
kill -TERM $pd $sim   # (background jobs of a script ignore SIGINT; rclpy stops on SIGTERM too)
wait $pd $sim || true
python -m flexarm_ros.plot "$bag" --out "$out" --title "thick arm, PD to [0.6, -0.8] rad, recorded with record"
