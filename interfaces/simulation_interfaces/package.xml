<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>simulation_interfaces</name>
  <version>1.5.1</version>
  <description>
    The part of ros-simulation's simulation_interfaces (Jazzy, 1.5.1) that flexarm_ros serves, written field for
    field from the published definitions so that the type hashes are the official ones. Built by
    scripts/build_interfaces.py only where no ROS install provides simulation_interfaces; never installed over it.
  </description>
  <maintainer email="flexarm_ros@example.com">flexarm_ros</maintainer>
  <license>Apache-2.0</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>action_msgs</depend>
  <depend>builtin_interfaces</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export>
    <build_type>ament_cmake</build_type>
  </export>
</package>
