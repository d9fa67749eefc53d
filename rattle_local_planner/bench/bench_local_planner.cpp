// Benchmark of the local planner on the ISS scenario (N = 40, dt = 0.3 s, information weighting
// from CovarWeight at the estimator's prior). Writes results/bench/local_planner.json.
//   local_planner/n40       warm-started replans, each one step (dt) after the previous plan
//   local_planner/n40_cold  cold starts at several points along the global plan
#include <cstdio>
#include <vector>

#include "../test/iss_segment.h"
#include "rattle/model/bench_json.h"

using namespace rattle;
using namespace rattle::local_planner;

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : std::string(RATTLE_SOURCE_DIR);
  auto settings = LocalPlannerSettings::load(root + "/config/local_planner.yaml");
  // Time to convergence is what is measured: the node's wall-clock budget would cut it off.
  settings.wall_time_budget_s = 30.0;
  const auto sc = model::Scenario::load(root + "/config/scenarios/iss_two_walls.yaml");
  const ReferenceTrajectory ref = iss::issReference(sc);
  LocalPlanner planner(settings, iss::issMeasurementModel(sc));
  std::printf("%s\n", settings.summary().c_str());

  model::BenchEntries entries;
  auto summarise = [&](const std::string& name, const std::vector<double>& ms, const std::vector<double>& it,
                       const std::vector<double>& kkt, int converged, int runs) {
    entries[name]["median_ms"] = model::percentile(ms, 50);
    entries[name]["p95_ms"] = model::percentile(ms, 95);
    entries[name]["median_iterations"] = model::percentile(it, 50);
    entries[name]["median_kkt_error"] = model::percentile(kkt, 50);
    entries[name]["max_kkt_error"] = model::percentile(kkt, 100);
    entries[name]["converged_fraction"] = static_cast<double>(converged) / runs;
    entries[name]["runs"] = runs;
    entries[name]["budget_s"] = settings.wall_time_budget_s;
    std::printf("%-24s median %.1f ms  p95 %.1f ms  iterations %.0f  KKT median %.2e max %.2e  converged %d/%d\n",
                name.c_str(), model::percentile(ms, 50), model::percentile(ms, 95), model::percentile(it, 50),
                model::percentile(kkt, 50), model::percentile(kkt, 100), converged, runs);
  };

  // Cold starts along the plan.
  {
    std::vector<double> ms, it, kkt;
    int ok = 0, runs = 0;
    for (double t0 = 0.0; t0 < ref.endTime() - 1.0; t0 += 4.5) {
      planner.resetWarmStart();
      const LocalPlan p = planner.plan(iss::issRequest(sc, ref, t0));
      ms.push_back(1e3 * p.solve_time_s);
      it.push_back(p.iterations);
      kkt.push_back(p.kkt_error);
      ok += p.status == PlanStatus::kSolved ? 1 : 0;
      ++runs;
      if (p.status != PlanStatus::kSolved) std::printf("  cold t0=%.1f: %s (%s)\n", t0, toString(p.status), p.message.c_str());
    }
    summarise("local_planner/n40_cold", ms, it, kkt, ok, runs);
  }
  // Warm chains: replan every dt from the previous plan's next state (plus a small offset).
  {
    std::vector<double> ms, it, kkt;
    int ok = 0, runs = 0;
    for (double t_chain = 0.0; t_chain < ref.endTime() - 1.0; t_chain += 12.0) {
      planner.resetWarmStart();
      PlanRequest req = iss::issRequest(sc, ref, t_chain);
      LocalPlan prev = planner.plan(req);
      for (int step = 1; step <= 8 && hasPlan(prev.status); ++step) {
        req.t0_s = t_chain + step * settings.dt_s;
        req.x0 = prev.x[1];
        req.x0.segment<3>(model::kVel) += Vec3(2e-4, -1e-4, 1e-4);  // the tracked state is never exactly the plan
        const LocalPlan p = planner.plan(req);
        ms.push_back(1e3 * p.solve_time_s);
        it.push_back(p.iterations);
        kkt.push_back(p.kkt_error);
        ok += p.status == PlanStatus::kSolved ? 1 : 0;
        ++runs;
        if (p.status != PlanStatus::kSolved) std::printf("  warm t0=%.1f: %s (%s)\n", req.t0_s, toString(p.status), p.message.c_str());
        prev = p;
      }
    }
    summarise("local_planner/n40", ms, it, kkt, ok, runs);
  }
  if (!model::writeBenchJson(entries, "local_planner")) {
    std::fprintf(stderr, "cannot write results/bench/local_planner.json\n");
    return 1;
  }
  return 0;
}
