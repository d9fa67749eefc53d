# rattle_mission: the flight loop's glue (called by the nodes) and the in-process mission runner.
rattle_add_core(rattle_mission
  SOURCES src/glue.cpp src/replan.cpp src/runner.cpp src/mission_loop.cpp src/plan_log.cpp src/flight_trace.cpp src/run_json.cpp
  DEPS rattle_sim rattle_estimator rattle_global_planner rattle_local_planner rattle_tube_mpc)

# The runner as a program: make mission SCENARIO=... SEEDS=... WEIGHTING=... OUT=...
# (target rattle_mission_app: the library target has the component's name, as every core).
add_executable(rattle_mission_app app/rattle_mission.cpp)
target_link_libraries(rattle_mission_app rattle_mission)
set_target_properties(rattle_mission_app PROPERTIES OUTPUT_NAME rattle_mission)
if(NOT RATTLE_CORES_ONLY)
  install(TARGETS rattle_mission_app RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
endif()

rattle_add_gtest(rattle_mission_test
  SOURCES test/test_glue.cpp test/test_runner_io.cpp test/test_replan_switch.cpp
  DEPS rattle_mission)

rattle_add_benchmark(rattle_bench_mission SOURCES bench/bench_mission.cpp DEPS rattle_mission)
