# Builds the ROS 2 interfaces of gearbox_sim (the simulator itself is a Rust crate built by cargo).
cmake_minimum_required(VERSION 3.8)
project(gearbox_sim)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/VibrationBatch.msg"
  "msg/GearFaultFeatures.msg"
  "msg/GearFault.msg"
  "msg/GearboxState.msg"
  "msg/GearSpectrum.msg"
  DEPENDENCIES std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
