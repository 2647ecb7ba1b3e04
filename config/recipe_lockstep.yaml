# The README's lockstep recipe on top of config/thick_arm.yaml: 1 % modal damping on both links (the joints
# driven directly; pd_controller kp [5.0, 0.5], kd [0.2, 0.02]; tolerates 20 ms of loop delay).
#   python -m flexarm_ros.sim --ros-args --params-file config/thick_arm.yaml --params-file config/recipe_lockstep.yaml -p lockstep:=true
#   ros2 launch flexarm_ros sim.launch.xml config:=<share>/config/thick_arm.yaml overrides:=<share>/config/recipe_lockstep.yaml controller:=pd lockstep:=true
# test_recipes.py holds it to the README's command line.
/**:
  ros__parameters:
    link1:
      damping_ratio: 0.01        # modal damping ratio of every mode of link 1
    link2:
      damping_ratio: 0.01        # and of link 2
