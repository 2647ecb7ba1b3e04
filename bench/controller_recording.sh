#!/usr/bin/env bash
# The README's controller recipe in lockstep, recorded and drawn by `evaluate`:
# docs/figures/controller_run.png (the image in the README). The same picture on every machine.
set -e
cd "$(dirname "$0")/.."
. scripts/setup.sh
out="${1:-docs/figures/controller_run.png}"
tmp="$(mktemp -d)"
trap 'rm -rf "$tmp"' EXIT   # the run's bag and logs: only the figure is kept
dir="$tmp/controller_run"
python -m flexarm_ros.evaluate --config config/thick_arm.yaml --target "[0.6, -0.8]" --duration "${2:-6}" \
    --set link1.damping_ratio=0.01 --set link2.damping_ratio=0.01 --out "$dir" \
    --controller "python -m flexarm_ros.pd_controller --ros-args -p target:='{target}' -p kp:='[5.0, 0.5]' -p kd:='[0.2, 0.02]'"
cp "$dir/run.png" "$out"   # evaluate's own plot: angles with the target, rates, torques, flex
