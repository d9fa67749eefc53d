// Benchmark of the global planner: 100 seeded runs per scenario and planner (rattle and OMPL's
// control planners on the same problem, propagator, validity checker and budget), and the replan
// latency from an obstacle insertion to the new plan. Writes results/bench/global_planner.json.
// Run from the repository root. Usage: rattle_bench_global_planner [runs]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "rattle/global_planner/replan_manager.h"
#include "rattle/test_support/bench_json.h"
#include "rattle/model/scenario.h"
#include "../test/test_support.h"

using namespace rattle;
using namespace rattle::global_planner;

namespace {

using testing::Problem;

/// Success rate and the medians of one set of runs (kept: exact plans).
struct RunStats {
  std::vector<double> ms, dur, fuel, nodes;
  int ok{0};
  void add(const PlanResult& r) {
    ms.push_back(r.solve_time_s * 1e3);
    if (!r.exact()) return;
    ++ok;
    dur.push_back(r.plan.duration());
    fuel.push_back(r.plan.fuel());
    nodes.push_back(static_cast<double>(r.tree_nodes));
  }
  std::map<std::string, double> entry(int runs) const {
    using rattle::test_support::percentile;
    return {{"runs", static_cast<double>(runs)},
            {"success_rate", static_cast<double>(ok) / runs},
            {"median_ms", percentile(ms, 50)},
            {"p95_ms", percentile(ms, 95)},
            {"median_duration_s", percentile(dur, 50)},
            {"median_fuel_Ns", percentile(fuel, 50)}};
  }
};

}  // namespace

int main(int argc, char** argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 100;
  const GlobalPlannerSettings settings = testing::defaultSettings();  // primitives derived from the robot file
  rattle::test_support::BenchEntries entries;
  const std::vector<Problem> problems{testing::scenarioProblem("config/scenarios/iss_two_walls.yaml", false),
                                      testing::scenarioProblem("config/scenarios/iss_astronaut_replan.yaml", true)};

  for (const auto& prob : problems) {
    GlobalPlanner planner(settings);
    planner.setWorld(prob.world);
    for (Algorithm algo : allAlgorithms()) {
      RunStats stats;
      for (int k = 0; k < runs; ++k) {
        PlanRequest req = prob.request;
        req.algorithm = algo;
        req.seed = static_cast<unsigned>(1000 + k);
        stats.add(planner.plan(req));
      }
      auto& e = entries["global_planner/" + prob.name + "/" + toString(algo)];
      e = stats.entry(runs);
      if (algo == Algorithm::kRattle) e["median_tree_nodes"] = rattle::test_support::percentile(stats.nodes, 50);
      std::printf("%-28s %-13s success %5.2f  median %8.2f ms  p95 %8.2f ms  duration %6.1f s  fuel %5.2f N s\n",
                  prob.name.c_str(), toString(algo), e["success_rate"], e["median_ms"], e["p95_ms"],
                  e["median_duration_s"], e["median_fuel_Ns"]);
      std::fflush(stdout);
    }

    // Anytime improvement (seeded restarts) for 0.2 s after the first solution.
    GlobalPlannerSettings imp = settings;
    imp.improve_time_s = 0.2;
    GlobalPlanner improver(imp);
    improver.setWorld(prob.world);
    RunStats stats;
    for (int k = 0; k < runs; ++k) {
      PlanRequest req = prob.request;
      req.seed = static_cast<unsigned>(1000 + k);
      stats.add(improver.plan(req));
    }
    auto& e = entries["global_planner/" + prob.name + "/rattle_improve_0.2s"];
    e = stats.entry(runs);
    std::printf("%-28s %-13s success %5.2f  median %8.2f ms  duration %6.1f s  fuel %5.2f N s\n", prob.name.c_str(),
                "improve_0.2s", e["success_rate"], e["median_ms"], e["median_duration_s"], e["median_fuel_Ns"]);
  }

  // Replan latency: plan on the two-wall world, fly 10 s of it, then insert an obstacle that lies
  // across the rest of the plan; time from the insertion call (obstacle validation, plan re-check,
  // prediction, planning) to the new plan. Message conversion and transport are not included.
  {
    const Problem& base = problems[0];
    std::vector<double> ms;
    int replans = 0;
    for (int k = 0; k < runs; ++k) {
      GlobalPlannerSettings s = settings;
      s.seed = static_cast<unsigned>(2000 + k);
      ReplanManager mgr(s, base.world);
      mgr.setRobotState(base.request.start_world, 0.0, nullptr);
      if (mgr.setGoal(base.request.goal_position_world, 0.0).kind != ReplanEvent::Kind::kNewPlan) continue;
      const double now = mgr.planStart() + 10.0;
      mgr.setRobotState(mgr.plan().stateAt(now - mgr.planStart()), now, nullptr);
      // A small obstacle on the rest of the plan, in open space (see test_support.h).
      model::Ellipsoid blocker;
      blocker.id = "blocker";
      blocker.center_world = testing::blockerPoint(mgr.plan(), now - mgr.planStart());
      blocker.semi_axes = Vec3::Constant(0.05);
      if (!mgr.planner().goalProblem(base.request.goal_position_world).empty()) continue;
      const auto t0 = std::chrono::steady_clock::now();
      const ReplanEvent ev = mgr.insertObstacles({blocker}, now);
      const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (ev.kind == ReplanEvent::Kind::kNewPlan) {
        ++replans;
        ms.push_back(dt * 1e3);
      }
    }
    auto& e = entries["global_planner/replan_latency"];
    e["runs"] = runs;
    e["replan_success_rate"] = static_cast<double>(replans) / runs;
    e["median_ms"] = rattle::test_support::percentile(ms, 50);
    e["p95_ms"] = rattle::test_support::percentile(ms, 95);
    std::printf("replan latency: %d/%d replans, median %.2f ms, p95 %.2f ms\n", replans, runs, e["median_ms"],
                e["p95_ms"]);
  }

  if (!rattle::test_support::writeBenchJson(entries, "global_planner")) {
    std::fprintf(stderr, "cannot write results/bench/global_planner.json (run from the repository root)\n");
    return 1;
  }
  return 0;
}
