<?xml version="1.0"?>
<!--
  flexarm_ros under ros2_control without a line of code: the sim, controller_manager with
  joint_state_topic_hardware_interface/JointStateTopicSystem as its hardware, the spawners, and
  robot_state_publisher (TF of the bent arm). docs/ros2_control.md.

    ros2 launch flexarm_ros ros2_control.launch.xml                          # JTC on position interfaces
    ros2 launch flexarm_ros ros2_control.launch.xml command_interface:=effort controller:=effort_trajectory_controller
    ros2 launch flexarm_ros ros2_control.launch.xml command_interface:=effort controller:=effort_controller

  Topics: the hardware interface writes sensor_msgs/JointState commands to /flexarm_sim/joint_commands
  and reads the sim's state from /flexarm_sim/joint_states (the sim's joint_states remapped there), so that
  /joint_states is joint_state_broadcaster's, as on any ros2_control robot. Real time only: the
  controller_manager keeps its own loop and the plugin falls silent once a position command is met, so it
  cannot answer a lockstep sim's every state.
-->
<launch>
  <arg name="config" default="$(find-pkg-share flexarm_ros)/config/thin_arm.yaml"
       description="parameter file of the arm and the simulator (config/*.yaml)"/>
  <arg name="command_interface" default="position"
       description="position (the sim's servo tracks it) | effort (joint torques); one for every joint"/>
  <arg name="controller" default="joint_trajectory_controller"
       description="controller to spawn beside joint_state_broadcaster (config/ros2_controllers.yaml): joint_trajectory_controller (position), effort_trajectory_controller or effort_controller (effort)"/>
  <arg name="controllers_file" default="$(find-pkg-share flexarm_ros)/config/ros2_controllers.yaml"
       description="controller_manager's parameters"/>
  <arg name="rviz" default="false" description="start rviz2 with the shipped view (rviz/flexarm.rviz)"/>

  <let name="robot_description"
       value="$(command '$(find-pkg-prefix flexarm_ros)/lib/flexarm_ros/describe --config $(var config) --ros2-control $(var command_interface)')"/>

  <node pkg="flexarm_ros" exec="sim" name="flexarm_sim" output="screen">
    <param from="$(var config)"/>
    <remap from="joint_states" to="/flexarm_sim/joint_states"/>
  </node>

  <node pkg="robot_state_publisher" exec="robot_state_publisher" name="robot_state_publisher" output="screen">
    <param name="robot_description" type="str" value="$(var robot_description)"/>
    <param name="use_sim_time" value="true"/>
    <remap from="joint_states" to="/flexarm_sim/deflection_joint_states"/>
  </node>

  <!-- Jazzy's controller_manager reads the description from robot_state_publisher's /robot_description -->
  <node pkg="controller_manager" exec="ros2_control_node" output="screen">
    <param from="$(var controllers_file)"/>
    <remap from="~/robot_description" to="/robot_description"/>
  </node>

  <node pkg="controller_manager" exec="spawner" args="joint_state_broadcaster --controller-manager /controller_manager"/>
  <node pkg="controller_manager" exec="spawner" args="$(var controller) --controller-manager /controller_manager"/>

  <node pkg="rviz2" exec="rviz2" name="rviz2" args="-d $(find-pkg-share flexarm_ros)/rviz/flexarm.rviz"
        if="$(var rviz)">
    <param name="use_sim_time" value="true"/>
  </node>
</launch>
