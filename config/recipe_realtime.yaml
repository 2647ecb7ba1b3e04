# The README's real-time recipe on top of config/thick_arm.yaml: 1 % modal damping and geared motors at the
# joints (a rotor inertia reflected through its gear sits at the hub); pd_controller kp [1.0, 0.1],
# kd [0.3, 0.03]; tolerates 133 ms of loop delay.
#   python -m flexarm_ros.sim --ros-args --params-file config/thick_arm.yaml --params-file config/recipe_realtime.yaml
#   ros2 launch flexarm_ros sim.launch.xml config:=<share>/config/thick_arm.yaml overrides:=<share>/config/recipe_realtime.yaml controller:=pd pd_kp:="[1.0, 0.1]" pd_kd:="[0.3, 0.03]"
# test_recipes.py holds it to the README's command line.
/**:
  ros__parameters:
    link1:
      damping_ratio: 0.01        # modal damping ratio of every mode of link 1
      hub_inertia: 0.05          # kg m², the geared motor's rotor inertia at joint 1
    link2:
      damping_ratio: 0.01        # and of link 2
      hub_inertia: 0.005         # kg m², at joint 2
