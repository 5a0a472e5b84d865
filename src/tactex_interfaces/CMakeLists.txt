cmake_minimum_required(VERSION 3.8)
project(tactex_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/RawContact.msg"
  "msg/RawContactArray.msg"
  "msg/TactileContact.msg"
  "msg/TactileContactArray.msg"
  "msg/RcpState.msg"
  "msg/RcpStateArray.msg"
  "msg/RcpTarget.msg"
  "msg/RcpTargetArray.msg"
  "msg/ExplorationStatus.msg"
  "action/Explore.action"
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
