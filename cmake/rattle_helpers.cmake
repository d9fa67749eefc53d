# Helpers shared by the component CMakeLists. Each component calls:
#   rattle_add_core(<target> SOURCES ... [DEPS ...])   ROS-free core library (checked: no ROS header)
#   rattle_add_gtest(<target> SOURCES ... [DEPS ...])  gtest of a core (no roscore); links rattle_test_support
#   rattle_add_node(<target> SOURCES ... [DEPS ...])   ROS node (skipped when RATTLE_CORES_ONLY)
#   rattle_add_benchmark(<target> SOURCES ... [DEPS ...])  benchmark program run by `make bench`; links rattle_test_support

set(RATTLE_ROS_HEADER_REGEX
  "#[ \t]*include[ \t]*[<\"](ros/|tf2_ros/|tf2_geometry_msgs/|rosbag/|std_msgs/|geometry_msgs/|nav_msgs/|sensor_msgs/|visualization_msgs/|rosgraph_msgs/|std_srvs/|rattle/[A-Z][A-Za-z]*\\.h)")

# Fails configuration if a core source or public header includes a ROS header.
function(rattle_check_no_ros dir)
  file(GLOB_RECURSE files ${dir}/include/*.h ${dir}/include/*.hpp ${dir}/src/*.cpp ${dir}/src/*.h)
  foreach(f ${files})
    file(STRINGS ${f} hits REGEX "${RATTLE_ROS_HEADER_REGEX}")
    if(hits)
      message(FATAL_ERROR "ROS header in a ROS-free core: ${f}: ${hits}\n"
                          "Only node/ may include ROS headers.")
    endif()
  endforeach()
endfunction()

function(rattle_add_core target)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  rattle_check_no_ros(${CMAKE_CURRENT_SOURCE_DIR})
  add_library(${target} ${A_SOURCES})
  target_include_directories(${target} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>)
  target_link_libraries(${target} PUBLIC Eigen3::Eigen ${A_DEPS})
  # A core must never link a ROS library: check the link interface at generate time.
  foreach(dep ${A_DEPS})
    if(dep MATCHES "roscpp|rosconsole|tf2_ros|rosbag|catkin")
      message(FATAL_ERROR "Core ${target} links a ROS library: ${dep}")
    endif()
  endforeach()
  if(NOT RATTLE_CORES_ONLY)
    install(TARGETS ${target}
      ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
      LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  endif()
endfunction()

function(rattle_add_gtest target)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  if(RATTLE_CORES_ONLY)
    find_package(GTest REQUIRED)
    add_executable(${target} ${A_SOURCES})
    target_link_libraries(${target} ${A_DEPS} GTest::gtest GTest::gtest_main Threads::Threads)
    if(CMAKE_CROSSCOMPILING)
      # Under qemu one gtest case runs 30-200x slower than natively and a whole program for tens of
      # minutes (rattle_local_planner_test: about an hour): one ctest entry per gtest case, listed
      # at test time through the emulator, so that the per-test timeout bounds one case and a slow
      # program no longer loses every result it had not written yet.
      include(GoogleTest)
      # Named <program>.<suite>.<case>: two programs may hold a case of the same name (estimator and
      # tube MPC: Settings.BadValuesNameFileAndField), whose result files would otherwise overwrite
      # each other (the count then came out one short of ctest's).
      gtest_discover_tests(${target}
        DISCOVERY_MODE PRE_TEST DISCOVERY_TIMEOUT 300 NO_PRETTY_VALUES TEST_PREFIX "${target}."
        XML_OUTPUT_DIR ${CMAKE_BINARY_DIR}/test_results
        PROPERTIES ENVIRONMENT "RATTLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    else()
      add_test(NAME ${target} COMMAND ${target} --gtest_output=xml:${CMAKE_BINARY_DIR}/test_results/${target}.xml)
      set_tests_properties(${target} PROPERTIES ENVIRONMENT "RATTLE_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
    endif()
  elseif(CATKIN_ENABLE_TESTING)
    catkin_add_gtest(${target} ${A_SOURCES})
    if(TARGET ${target})
      target_link_libraries(${target} ${A_DEPS} gtest_main Threads::Threads)
    endif()
  endif()
  if(TARGET ${target})
    target_link_libraries(${target} rattle_test_support)
    target_compile_definitions(${target} PRIVATE RATTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  endif()
endfunction()

function(rattle_add_node target)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  if(RATTLE_CORES_ONLY)
    return()
  endif()
  add_executable(${target} ${A_SOURCES})
  add_dependencies(${target} ${PROJECT_NAME}_generate_messages_cpp)
  target_include_directories(${target} PRIVATE ${catkin_INCLUDE_DIRS} ${PROJECT_SOURCE_DIR}/rattle_msgs/include)
  target_link_libraries(${target} ${A_DEPS} rattle_node_common ${catkin_LIBRARIES})
  install(TARGETS ${target} RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endfunction()

# Benchmarks are plain programs; `make bench` runs every rattle_bench_* and merges their JSON.
function(rattle_add_benchmark target)
  cmake_parse_arguments(A "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${target} ${A_SOURCES})
  target_link_libraries(${target} ${A_DEPS} rattle_test_support Threads::Threads)
  target_compile_definitions(${target} PRIVATE RATTLE_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  set_target_properties(${target} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/rattle_bench)
endfunction()
