cmake_minimum_required(VERSION 3.8)
project(tactex_interfaces)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(sensor_msgs REQUIRED)
find_package(shape_msgs REQUIRED)
find_package(visualization_msgs REQUIRED)

# Every interface file in msg/, srv/ and action/ is generated (sorted, so the build is reproducible).
file(GLOB interface_files RELATIVE ${CMAKE_CURRENT_SOURCE_DIR}
  CONFIGURE_DEPENDS msg/*.msg srv/*.srv action/*.action)
list(SORT interface_files)
rosidl_generate_interfaces(${PROJECT_NAME}
  ${interface_files}
  DEPENDENCIES std_msgs geometry_msgs sensor_msgs shape_msgs visualization_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
