<?xml version="1.0"?>
<!--
  flexarm_ros: the simulator, the robot description of the bent arm (robot_state_publisher → TF),
  and optionally RViz and the PD example controller.

    ros2 launch flexarm_ros sim.launch.xml
    ros2 launch flexarm_ros sim.launch.xml config:=$(ros2 pkg prefix flexarm_ros)/share/flexarm_ros/config/thick_arm.yaml rviz:=true
    ros2 launch flexarm_ros sim.launch.xml config:=<thick_arm.yaml> controller:=pd
    ros2 launch flexarm_ros sim.launch.xml config:=<thick_arm.yaml> overrides:=<recipe_lockstep.yaml> \
        controller:=pd lockstep:=true                                               # the README's lockstep recipe
    ros2 launch flexarm_ros sim.launch.xml config:=<spinup_beam.yaml> controller:=lqg target:="[0.5]" lockstep:=true
    ros2 launch flexarm_ros sim.launch.xml config:=<quanser_2dof_serial_flexible_link.yaml> controller:=rig \
        target:="[0.25, 0.1]" lockstep:=true lockstep_period:=0.002

  robot_state_publisher reads the sim's ~/deflection_joint_states (actuated + passive segment joints,
  remapped from its joint_states input), so TF carries the deformed arm and every link's tip frame;
  /joint_states stays the actuated joints only, for controllers.
-->
<launch>
  <arg name="config" default="$(find-pkg-share flexarm_ros)/config/thin_arm.yaml"
       description="parameter file of the arm and the simulator (config/*.yaml)"/>
  <arg name="rviz" default="false" description="start rviz2 with the shipped view (rviz/flexarm.rviz)"/>
  <arg name="controller" default="none"
       description="none | pd (pd_controller) | lqg (lqg_controller, designed on config) | rig (the controller node with the Quanser rig's LQR, quanser_lqr:rig; the Quanser 2-DOF preset)"/>
  <arg name="lockstep" default="false"
       description="the sim waits for the controller's answer to every state instead of the wall clock (docs/lockstep.md)"/>
  <arg name="use_sim_time" default="false" description="robot_state_publisher, rviz2 and the controller run on /clock"/>
  <arg name="target" default="[0.6, -0.8]" description="the controller's target (pd, lqg) or set-point (rig), rad per joint"/>
  <arg name="pd_kp" default="[5.0, 0.5]" description="pd_controller kp, N m/rad (the README's thick-arm recipe)"/>
  <arg name="pd_kd" default="[0.2, 0.02]" description="pd_controller kd, N m s/rad"/>
  <arg name="overrides" default="$(var config)"
       description="a second parameter file read after config, e.g. config/recipe_lockstep.yaml or recipe_realtime.yaml (the README's recipes: damping, hub inertia)"/>
  <arg name="lockstep_period" default="0.0"
       description="lockstep: s of simulation time between wait points (0: every joint_states sample; the rig's controller: 0.002); overrides the files' value"/>

  <node pkg="flexarm_ros" exec="sim" name="flexarm_sim" output="screen">
    <param from="$(var config)"/>
    <param from="$(var overrides)"/>
    <param name="lockstep" value="$(var lockstep)"/>
    <param name="lockstep_period" value="$(var lockstep_period)"/>
  </node>

  <node pkg="robot_state_publisher" exec="robot_state_publisher" name="robot_state_publisher" output="screen">
    <!-- type="str": the URDF is text, not YAML (its comment has a colon) -->
    <param name="robot_description" type="str"
           value="$(command '$(find-pkg-prefix flexarm_ros)/lib/flexarm_ros/describe --config $(var config)')"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
    <remap from="joint_states" to="/flexarm_sim/deflection_joint_states"/>
  </node>

  <node pkg="rviz2" exec="rviz2" name="rviz2" args="-d $(find-pkg-share flexarm_ros)/rviz/flexarm.rviz"
        if="$(var rviz)">
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>

  <node pkg="flexarm_ros" exec="pd_controller" name="pd_controller" output="screen"
        if="$(eval &quot;'$(var controller)' == 'pd'&quot;)">
    <param name="target" value="$(var target)"/>
    <param name="kp" value="$(var pd_kp)"/>
    <param name="kd" value="$(var pd_kd)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>

  <node pkg="flexarm_ros" exec="lqg_controller" name="lqr_controller" output="screen"
        if="$(eval &quot;'$(var controller)' == 'lqg'&quot;)">
    <param name="config" value="$(var config)"/>
    <param name="target" value="$(var target)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>

  <node pkg="flexarm_ros" exec="controller" name="controller" output="screen"
        if="$(eval &quot;'$(var controller)' == 'rig'&quot;)">
    <param name="controller" value="quanser_lqr:rig"/>
    <param name="config" value="$(var config)"/>
    <param name="setpoint" value="$(var target)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
</launch>
