<?xml version="1.0"?>
<!--
  flexarm_ros: the simulator, the robot description of the bent arm (robot_state_publisher → TF),
  and optionally RViz and the PD example controller.

    ros2 launch flexarm_ros sim.launch.xml
    ros2 launch flexarm_ros sim.launch.xml config:=$(ros2 pkg prefix flexarm_ros)/share/flexarm_ros/config/thick_arm.yaml rviz:=true
    ros2 launch flexarm_ros sim.launch.xml config:=<thick_arm.yaml> controller:=pd
    ros2 launch flexarm_ros sim.launch.xml config:=<thick_arm.yaml> controller:=pd lockstep:=true

  robot_state_publisher reads the sim's ~/deflection_joint_states (actuated + passive segment joints,
  remapped from its joint_states input), so TF carries the deformed arm and every link's tip frame;
  /joint_states stays the actuated joints only, for controllers.
-->
<launch>
  <arg name="config" default="$(find-pkg-share flexarm_ros)/config/thin_arm.yaml"
       description="parameter file of the arm and the simulator (config/*.yaml)"/>
  <arg name="rviz" default="false" description="start rviz2 with the shipped view (rviz/flexarm.rviz)"/>
  <arg name="controller" default="none" description="none | pd (the pd_controller example)"/>
  <arg name="lockstep" default="false"
       description="the sim waits for the controller's answer to every state instead of the wall clock (docs/lockstep.md)"/>
  <arg name="use_sim_time" default="false" description="robot_state_publisher, rviz2 and the controller run on /clock"/>
  <arg name="pd_target" default="[0.6, -0.8]" description="pd_controller target, rad"/>
  <arg name="pd_kp" default="[5.0, 0.5]" description="pd_controller kp, N m/rad (the README's thick-arm recipe)"/>
  <arg name="pd_kd" default="[0.2, 0.02]" description="pd_controller kd, N m s/rad"/>

  <node pkg="flexarm_ros" exec="sim" name="flexarm_sim" output="screen">
    <param from="$(var config)"/>
    <param name="lockstep" value="$(var lockstep)"/>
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
    <param name="target" value="$(var pd_target)"/>
    <param name="kp" value="$(var pd_kp)"/>
    <param name="kd" value="$(var pd_kd)"/>
    <param name="use_sim_time" value="$(var use_sim_time)"/>
  </node>
</launch>
