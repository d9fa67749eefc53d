# rattle_tube_mpc: robust tube MPC with a certified, online-updated mRPI, and the attitude controller.
rattle_add_core(rattle_tube_mpc
  SOURCES src/settings.cpp src/lqr.cpp src/mrpi.cpp src/box_qp.cpp src/tube_mpc.cpp src/plan.cpp
          src/attitude_control.cpp
  DEPS rattle_model)

rattle_add_gtest(rattle_tube_mpc_test
  SOURCES test/test_lqr_mrpi.cpp test/test_box_qp.cpp test/test_tube_mpc.cpp
          test/test_plan.cpp test/test_attitude_control.cpp
  DEPS rattle_tube_mpc)

# The benchmark compares the active-set QP solver with Ipopt on the same QPs when Ipopt is present.
rattle_add_benchmark(rattle_bench_tube_mpc SOURCES bench/bench_tube_mpc.cpp DEPS rattle_tube_mpc)
find_package(PkgConfig QUIET)
if(PkgConfig_FOUND)
  pkg_check_modules(RATTLE_TUBE_IPOPT QUIET ipopt)
endif()
if(RATTLE_TUBE_IPOPT_FOUND)
  target_compile_definitions(rattle_bench_tube_mpc PRIVATE RATTLE_HAVE_IPOPT HAVE_CSTDDEF)
  target_include_directories(rattle_bench_tube_mpc PRIVATE ${RATTLE_TUBE_IPOPT_INCLUDE_DIRS})
  target_link_libraries(rattle_bench_tube_mpc ${RATTLE_TUBE_IPOPT_LINK_LIBRARIES})
endif()

# The node calls the flight loop's glue (rattle_mission, defined after the components).
rattle_add_node(rattle_tube_mpc_node
  SOURCES node/tube_mpc_node.cpp node/tube_mpc_conversions.cpp
  DEPS rattle_tube_mpc rattle_mission)

# Separate binary: it replaces the global operator new to count heap allocations.
rattle_add_gtest(rattle_tube_mpc_alloc_test SOURCES test/test_no_alloc.cpp DEPS rattle_tube_mpc)

# Node-side conversions (ROS message types, no roscore): only in the catkin build.
if(NOT RATTLE_CORES_ONLY)
  rattle_add_gtest(rattle_tube_mpc_conversions_test
    SOURCES test/test_node_conversions.cpp node/tube_mpc_conversions.cpp
    DEPS rattle_tube_mpc rattle_node_common)
  if(TARGET rattle_tube_mpc_conversions_test)
    add_dependencies(rattle_tube_mpc_conversions_test ${PROJECT_NAME}_generate_messages_cpp)
  endif()
endif()
