# rattle_global_planner: kinodynamic RRT on OMPL's control framework with Bullet collision queries.
find_package(ompl REQUIRED)     # /usr/share/ompl/cmake/omplConfig.cmake: OMPL_INCLUDE_DIRS, OMPL_LIBRARIES
find_package(Bullet REQUIRED)   # CMake's FindBullet: BULLET_INCLUDE_DIRS, BULLET_COLLISION_LIBRARY, BULLET_MATH_LIBRARY

rattle_add_core(rattle_global_planner
  SOURCES src/settings.cpp src/collision.cpp src/plan.cpp src/ompl_problem.cpp src/rattle_rrt.cpp
          src/planner.cpp src/replan_manager.cpp
  DEPS rattle_model ${OMPL_LIBRARIES} ${BULLET_COLLISION_LIBRARY} ${BULLET_MATH_LIBRARY})
target_include_directories(rattle_global_planner SYSTEM PUBLIC ${OMPL_INCLUDE_DIRS})
target_include_directories(rattle_global_planner SYSTEM PRIVATE ${BULLET_INCLUDE_DIRS})
target_link_directories(rattle_global_planner PUBLIC ${OMPL_LIBRARY_DIRS})


rattle_add_benchmark(rattle_bench_global_planner
  SOURCES bench/bench_global_planner.cpp
  DEPS rattle_global_planner)

rattle_add_gtest(rattle_global_planner_test
  SOURCES test/test_collision.cpp test/test_planner.cpp test/test_replan_manager.cpp
  DEPS rattle_global_planner)

# The node calls the flight loop's glue (rattle_mission, defined after the components).
rattle_add_node(rattle_global_planner_node
  SOURCES node/global_planner_node.cpp
  DEPS rattle_global_planner rattle_mission)
