"""Entry point of the `controller` executable: any in-process controller (control.registry) as a ROS node."""
import sys

USAGE = """usage: controller [--help] --ros-args [-p controller:=quanser_lqr:rig] [-p config:=ARM.yaml] [-p NAME:=VALUE ...]

Hosts an in-process controller of control.registry (quanser_lqr[:rig | :C1,C2], pd:KP,KD[,PERIOD], lqg) in
the loop with `sim`: at every /joint_states sample on the controller's period it builds the measurement
from the sim's topics (joint readings, the root gauges through root_wrench, the tip deflections) and
publishes the command the law returns on <sim_node>/effort_commands (voltage laws: voltage_commands).
The same object runs in process (identify's replays, sweeps, runs.closed_loop). Parameters (-p name:=value):
"""


def main(args=None) -> int:
    from .cli.controllers import main as run

    return run(USAGE, "flexarm_ros.ros.controllers.host", args)


if __name__ == "__main__":
    sys.exit(main())
