cmake_minimum_required(VERSION 3.16)
project(simulation_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(action_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Result.msg"
  "msg/SimulationState.msg"
  "msg/SimulatorFeatures.msg"
  "srv/GetSimulatorFeatures.srv"
  "srv/GetSimulationState.srv"
  "srv/SetSimulationState.srv"
  "srv/StepSimulation.srv"
  "srv/ResetSimulation.srv"
  "action/SimulateSteps.action"
  DEPENDENCIES action_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
