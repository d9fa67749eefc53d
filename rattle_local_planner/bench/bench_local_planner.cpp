// Benchmark of the local planner on the ISS scenario (N = 40, dt = 0.3 s, information weighting
// from CovarWeight at the estimator's prior). Writes results/bench/local_planner.json.
//   local_planner/n40       warm-started replans, each one step (dt) after the previous plan
//   local_planner/n40_cold  cold starts at several points along the global plan
//   local_planner/n40_overlap  warm-started replans N dt / 4 after the previous plan
// (Ipopt), and the same three as local_planner/structured/... with the structured solver (plus its
// time per iteration by phase).
// Arguments (all optional): source root; world force constraint (world_box | ball | none, default:
// the file's); executable world force limit per axis in N (default: the robot's untightened tube
// box, as when no tube status exists). Environment: RATTLE_BENCH_SOLVER=ipopt|structured runs one
// solver only. Also reports the mass information diag(F)_m of the plans
// (proportional to sum_k |F_k|^2) and the largest world force component.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "../test/iss_segment.h"
#include "rattle/local_planner/structured_solver.h"
#include "rattle/test_support/bench_json.h"

using namespace rattle;
using namespace rattle::local_planner;

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : std::string(RATTLE_SOURCE_DIR);
  auto settings = LocalPlannerSettings::load(root + "/config/local_planner.yaml",
                                             model::RobotDescription::load(root + "/config/astrobee.yaml"));
  if (argc > 2) {
    const WorldForceConstraint* c = worldForceConstraintNames().find(argv[2]);
    if (c == nullptr) {
      std::fprintf(stderr, "world force constraint '%s': expected one of %s\n", argv[2],
                   worldForceConstraintNames().list().c_str());
      return 2;
    }
    settings.world_force_constraint = *c;
  }
  std::optional<Vec3> force_max_world;
  if (argc > 3) force_max_world = Vec3::Constant(std::atof(argv[3]));
  auto request = [&](const model::Scenario& sc, const ReferenceTrajectory& ref, double t0) {
    PlanRequest r = iss::issRequest(sc, ref, t0);
    r.force_max_world = force_max_world;
    return r;
  };
  // Time to convergence is what is measured: the node's wall-clock budget would cut it off.
  settings.wall_time_budget_s = 30.0;
  const auto sc = model::Scenario::load(root + "/config/scenarios/iss_two_walls.yaml");
  const ReferenceTrajectory ref = iss::issReference(sc);
  rattle::test_support::BenchEntries entries;
  // Both solvers on the same problems: Ipopt (the reference) under local_planner/..., the structured
  // interior-point solver under local_planner/structured/... (with its per-phase profile).
  // RATTLE_BENCH_SOLVER=ipopt or structured: that solver only (default both).
  const char* only = std::getenv("RATTLE_BENCH_SOLVER");
  for (const SolverMethod method : {SolverMethod::kIpopt, SolverMethod::kStructured}) {
    if (only != nullptr && *only != '\0' && std::string(only) != solverMethodNames().name(method)) continue;
    const std::string prefix = method == SolverMethod::kIpopt ? "local_planner/" : "local_planner/structured/";
    LocalPlannerSettings msettings = settings;
    msettings.solver = method;
    LocalPlanner planner(msettings, iss::issMeasurementModel(sc));
    std::printf("%s\n", msettings.summary().c_str());
    StructuredProfile phases;  // summed over a suite's structured solves
    auto addProfile = [&]() {
      const StructuredProfile* pr = planner.structuredProfile();
      if (pr == nullptr) return;
      phases.evaluate_s += pr->evaluate_s;
      phases.assemble_s += pr->assemble_s;
      phases.factor_s += pr->factor_s;
      phases.solve_s += pr->solve_s;
      phases.line_search_s += pr->line_search_s;
      phases.total_s += pr->total_s;
      phases.iterations += pr->iterations;
      phases.factorizations += pr->factorizations;
      phases.second_order_corrections += pr->second_order_corrections;
      phases.forced_steps += pr->forced_steps;
      phases.monotone_iterations += pr->monotone_iterations;
    };
    auto reportProfile = [&](const std::string& name) {
      if (phases.iterations == 0) return;
      const double it = phases.iterations;
      auto& e = entries[name];
      e["ms_per_iteration"] = 1e3 * phases.total_s / it;
      e["evaluate_ms_per_iteration"] = 1e3 * phases.evaluate_s / it;
      e["assemble_ms_per_iteration"] = 1e3 * phases.assemble_s / it;
      e["factor_ms_per_iteration"] = 1e3 * phases.factor_s / it;
      e["solve_ms_per_iteration"] = 1e3 * phases.solve_s / it;
      e["line_search_ms_per_iteration"] = 1e3 * phases.line_search_s / it;
      e["factorizations_per_iteration"] = phases.factorizations / it;
      e["forced_steps"] = phases.forced_steps;
      e["monotone_iteration_fraction"] = phases.monotone_iterations / it;
      const double other = phases.total_s - phases.evaluate_s - phases.assemble_s - phases.factor_s - phases.solve_s -
                           phases.line_search_s;
      std::printf("%-24s per iteration %.2f ms: evaluate %.2f, assemble %.2f, factor %.2f (%.2f factorisations), "
                  "solve %.2f, line search %.2f, other %.2f; %d second-order corrections, %d forced steps, %.0f %% monotone\n",
                  name.c_str(), 1e3 * phases.total_s / it, 1e3 * phases.evaluate_s / it, 1e3 * phases.assemble_s / it,
                  1e3 * phases.factor_s / it, phases.factorizations / it, 1e3 * phases.solve_s / it,
                  1e3 * phases.line_search_s / it, 1e3 * other / it, phases.second_order_corrections, phases.forced_steps,
                  100.0 * phases.monotone_iterations / it);
      phases = StructuredProfile();
    };
    std::vector<double> fisher_mass, world_force_max;
    auto record = [&](const LocalPlan& p) {
      if (!hasPlan(p.status)) return;
      fisher_mass.push_back(p.fisher_diag(0));
      double fw = 0.0;
      for (size_t k = 0; k < p.u.size(); ++k) {
        fw = std::max(fw, (model::quatFromState(p.x[k]).normalized() * Vec3(p.u[k].head<3>())).cwiseAbs().maxCoeff());
      }
      world_force_max.push_back(fw);
    };
    auto summarise = [&](const std::string& name, const std::vector<double>& ms, const std::vector<double>& it,
                         const std::vector<double>& kkt, int converged, int runs) {
      entries[name]["median_fisher_mass"] = rattle::test_support::percentile(fisher_mass, 50);
      entries[name]["max_world_force_N"] = rattle::test_support::percentile(world_force_max, 100);
      std::printf("%-24s Fisher mass median %.4g, largest world force component %.4f N\n", name.c_str(),
                  rattle::test_support::percentile(fisher_mass, 50), rattle::test_support::percentile(world_force_max, 100));
      fisher_mass.clear();
      world_force_max.clear();
      entries[name]["median_ms"] = rattle::test_support::percentile(ms, 50);
      entries[name]["p95_ms"] = rattle::test_support::percentile(ms, 95);
      entries[name]["median_iterations"] = rattle::test_support::percentile(it, 50);
      entries[name]["max_iterations"] = rattle::test_support::percentile(it, 100);
      entries[name]["median_kkt_error"] = rattle::test_support::percentile(kkt, 50);
      entries[name]["max_kkt_error"] = rattle::test_support::percentile(kkt, 100);
      entries[name]["converged_fraction"] = static_cast<double>(converged) / runs;
      entries[name]["runs"] = runs;
      entries[name]["budget_s"] = settings.wall_time_budget_s;
      std::printf("%-24s median %.1f ms  p95 %.1f ms  iterations %.0f (max %.0f)  KKT median %.2e max %.2e  converged %d/%d\n",
                  name.c_str(), rattle::test_support::percentile(ms, 50), rattle::test_support::percentile(ms, 95), rattle::test_support::percentile(it, 50),
                  rattle::test_support::percentile(it, 100),
                  rattle::test_support::percentile(kkt, 50), rattle::test_support::percentile(kkt, 100), converged, runs);
    };

    // Cold starts along the plan.
    {
      std::vector<double> ms, it, kkt;
      int ok = 0, runs = 0;
      for (double t0 = 0.0; t0 < ref.endTime() - 1.0; t0 += 4.5) {
        planner.resetWarmStart();
        const LocalPlan p = planner.plan(request(sc, ref, t0));
        addProfile();
        record(p);
        ms.push_back(1e3 * p.solve_time_s);
        it.push_back(p.iterations);
        kkt.push_back(p.kkt_error);
        ok += p.status == PlanStatus::kSolved ? 1 : 0;
        ++runs;
        if (p.status != PlanStatus::kSolved) std::printf("  cold t0=%.1f: %s (%s)\n", t0, toString(p.status), p.message.c_str());
      }
      summarise(prefix + "n40_cold", ms, it, kkt, ok, runs);
      reportProfile(prefix + "n40_cold");
    }
    // Warm chains: replan every `stride` steps from the previous plan's state there (plus a small
    // offset): one dt apart (n40), and N dt / 4 apart (n40_overlap: replans that overlap the
    // previous plan by three quarters, the replan period planned for the node and the runner).
    auto chains = [&](const std::string& name, int stride, int replans) {
      std::vector<double> ms, it, kkt;
      int ok = 0, runs = 0;
      for (double t_chain = 0.0; t_chain < ref.endTime() - 1.0; t_chain += 12.0) {
        planner.resetWarmStart();
        PlanRequest req = request(sc, ref, t_chain);
        LocalPlan prev = planner.plan(req);
        for (int step = 1; step <= replans && hasPlan(prev.status); ++step) {
          req.t0_s = t_chain + step * stride * settings.dt_s;
          req.x0 = prev.x[static_cast<size_t>(stride)];
          req.x0.segment<3>(model::kVel) += Vec3(2e-4, -1e-4, 1e-4);  // the tracked state is never exactly the plan
          const LocalPlan p = planner.plan(req);
          addProfile();
          record(p);
          ms.push_back(1e3 * p.solve_time_s);
          it.push_back(p.iterations);
          kkt.push_back(p.kkt_error);
          ok += p.status == PlanStatus::kSolved ? 1 : 0;
          ++runs;
          if (p.status != PlanStatus::kSolved) std::printf("  warm t0=%.1f: %s (%s)\n", req.t0_s, toString(p.status), p.message.c_str());
          prev = p;
        }
      }
      summarise(name, ms, it, kkt, ok, runs);
      reportProfile(name);
    };
    chains(prefix + "n40", 1, 8);
    chains(prefix + "n40_overlap", settings.horizon_steps / 4, 3);
  }
  if (!rattle::test_support::writeBenchJson(entries, "local_planner")) {
    std::fprintf(stderr, "cannot write results/bench/local_planner.json\n");
    return 1;
  }
  return 0;
}
