cmake_minimum_required(VERSION 3.10)
project(hopf_wheelset_msgs C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(builtin_interfaces REQUIRED)
find_package(std_msgs REQUIRED)

# The Rust node (src/ros/messages.rs) mirrors these field for field; tests/msg_layout.rs checks it.
rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/Complex.msg"
  "msg/ResultStatus.msg"
  "msg/Sample.msg"
  "msg/HopfPoint.msg"
  "msg/BranchPoint.msg"
  "msg/Orbit.msg"
  "msg/ContinuationPoint.msg"
  "msg/SpecialPoint.msg"
  "msg/ContinuedBranch.msg"
  "msg/Branch.msg"
  "msg/TimeSeries.msg"
  "msg/LocatedPoint.msg"
  "msg/CriticalSpeeds.msg"
  "msg/HuntingState.msg"
  "srv/GetOrbit.srv"
  DEPENDENCIES builtin_interfaces std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
