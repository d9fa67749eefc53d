# rattle_local_planner: information-aware receding-horizon NMPC (paper section III-B).
find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)

rattle_add_core(rattle_local_planner
  SOURCES src/settings.cpp src/covar_weight.cpp src/information.cpp src/reference.cpp src/planner_nlp.cpp
          src/planner_nlp_derivatives.cpp src/start_aware.cpp src/nlp_builder.cpp src/initial_guess.cpp
          src/ipopt_session.cpp src/fork_join.cpp src/stage_kkt.cpp src/structured_solver.cpp src/local_planner.cpp
  DEPS rattle_model PkgConfig::IPOPT Threads::Threads)

rattle_add_benchmark(rattle_bench_local_planner SOURCES bench/bench_local_planner.cpp DEPS rattle_local_planner)

rattle_add_gtest(rattle_local_planner_test
  SOURCES test/test_covar_weight.cpp test/test_derivatives.cpp test/test_fork_join.cpp test/test_planner.cpp test/test_structured.cpp
  DEPS rattle_local_planner)

# The node calls the flight loop's glue (rattle_mission) and reads the estimator's settings for its
# measurement model (nodes may use any component).
rattle_add_node(rattle_local_planner_node SOURCES node/local_planner_node.cpp node/local_planner_tuning.cpp
  node/local_plan_messages.cpp node/local_planner_inputs.cpp
  DEPS rattle_local_planner rattle_estimator rattle_mission)

# The node's settings and live tuning (node/local_planner_tuning.cpp), without a roscore.
if(NOT RATTLE_CORES_ONLY)
  rattle_add_gtest(rattle_local_planner_node_tuning_test
    SOURCES test/test_node_tuning.cpp node/local_planner_tuning.cpp
    DEPS rattle_local_planner rattle_node_common rattle_mission)
  # The node's output messages (node/local_plan_messages.cpp), without a roscore.
  rattle_add_gtest(rattle_local_planner_node_messages_test
    SOURCES test/test_plan_messages.cpp node/local_plan_messages.cpp
    DEPS rattle_local_planner rattle_node_common rattle_mission)
  # The node's input checks and solve request (node/local_planner_inputs.cpp), without a roscore.
  rattle_add_gtest(rattle_local_planner_node_inputs_test
    SOURCES test/test_node_inputs.cpp node/local_planner_inputs.cpp
    DEPS rattle_local_planner rattle_node_common rattle_mission)
endif()
