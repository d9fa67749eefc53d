cmake_minimum_required(VERSION 3.16)
project(rattle VERSION 0.1.0 LANGUAGES CXX)

# RATTLE_CORES_ONLY builds the ROS-free core libraries, their gtests and benchmarks with plain
# CMake (no catkin, no ROS): used for cross-building the cores for arm64 and for quick core builds.
option(RATTLE_CORES_ONLY "Build only the ROS-free core libraries, tests and benchmarks" OFF)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
add_compile_options(-Wall -Wextra -Wno-unused-parameter)
include(cmake/rattle_host_simd.cmake)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Threads REQUIRED)

set(RATTLE_ROS_COMPONENTS
  roscpp std_msgs std_srvs geometry_msgs nav_msgs sensor_msgs visualization_msgs rosgraph_msgs
  tf2 tf2_ros tf2_geometry_msgs message_generation diagnostic_msgs diagnostic_updater dynamic_reconfigure)

if(NOT RATTLE_CORES_ONLY)
  find_package(catkin REQUIRED COMPONENTS ${RATTLE_ROS_COMPONENTS})
  add_message_files(DIRECTORY rattle_msgs/msg)
  generate_messages(DEPENDENCIES std_msgs geometry_msgs)
  # Live tuning (dynamic_reconfigure): generates rattle/<Name>Config.h for the nodes.
  generate_dynamic_reconfigure_options(cfg/LocalPlanner.cfg cfg/TubeMpc.cfg cfg/GlobalPlanner.cfg)
  catkin_package(
    CATKIN_DEPENDS message_runtime roscpp std_msgs geometry_msgs nav_msgs sensor_msgs
                   visualization_msgs tf2 tf2_ros diagnostic_msgs diagnostic_updater dynamic_reconfigure)
else()
  enable_testing()
  set(CATKIN_PACKAGE_BIN_DESTINATION bin)
  set(CATKIN_PACKAGE_LIB_DESTINATION lib)
endif()

include(cmake/rattle_helpers.cmake)

# Test support (allocation counter, benchmark JSON): for test and benchmark programs only, never a library.
add_library(rattle_test_support INTERFACE)
target_include_directories(rattle_test_support INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/test/support/include)

# Dependencies flow one way: model <- components <- nodes <- launch.
add_subdirectory(rattle_model)
if(NOT RATTLE_CORES_ONLY)
  add_subdirectory(rattle_msgs)  # message conversions and helpers shared by the nodes (ROS side)
endif()
add_subdirectory(rattle_sim)
add_subdirectory(rattle_estimator)
add_subdirectory(rattle_tube_mpc)
add_subdirectory(rattle_global_planner)
add_subdirectory(rattle_local_planner)
add_subdirectory(rattle_mission)  # flight-loop glue and the in-process runner, above the components

if(NOT RATTLE_CORES_ONLY)
  install(DIRECTORY launch config DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
  if(CATKIN_ENABLE_TESTING)
    find_package(rostest REQUIRED)
    file(GLOB RATTLE_ROSTESTS ${CMAKE_CURRENT_SOURCE_DIR}/test/*.test)
    foreach(t ${RATTLE_ROSTESTS})
      add_rostest(${t})
    endforeach()
  endif()
endif()

# The whole loop in one process (no ROS): sim -> estimator -> planners -> controller -> sim.
rattle_add_gtest(rattle_mission_in_process_test
  SOURCES test/test_mission_in_process.cpp
  DEPS rattle_mission)

# Does the local planner's predicted information match what the estimator extracts in flight?
rattle_add_gtest(rattle_information_prediction_test
  SOURCES test/test_information_prediction.cpp
  DEPS rattle_sim rattle_estimator rattle_local_planner)

# Every layer's force limit derives from the robot file; a plan at the limits is executed unclipped.
rattle_add_gtest(rattle_limits_chain_test
  SOURCES test/test_limits_chain.cpp
  DEPS rattle_mission)
