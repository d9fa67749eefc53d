// Benchmark of the Simbody plant: wall time per step (62.5 Hz sim step, command + step + measure)
// and the resulting maximum real-time factor of the core, at the shipped integrator accuracy and
// at a looser one. Writes results/bench/sim.json (run from the repo root).
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "rattle/test_support/bench_json.h"
#include "rattle/model/scenario.h"
#include "rattle/sim/sim_config.h"
#include "rattle/sim/simulator.h"

using rattle::model::Input;

namespace {

rattle::test_support::BenchEntries::mapped_type run(const rattle::model::Scenario& sc, const rattle::sim::SimSettings& s,
                                             double sim_seconds) {
  rattle::sim::Simulator sim(sc, s);
  const int n = static_cast<int>(std::lround(sim_seconds / sim.period()));
  std::vector<double> step_us;
  step_us.reserve(n);
  const auto t0 = std::chrono::steady_clock::now();
  for (int k = 0; k < n; ++k) {
    const double t = k * sim.period();
    Input u;
    // Zero-mean inputs keep the rates in Astrobee's range (|omega| < 0.2 rad/s) over the whole run.
    u << 0.1 * std::sin(0.3 * t), 0.1 * std::cos(0.2 * t), 0.05 * std::sin(0.7 * t + 1.0), 0.01 * std::sin(0.5 * t),
        -0.01 * std::cos(0.4 * t), 0.005 * std::sin(0.9 * t + 0.3);
    const auto a = std::chrono::steady_clock::now();
    sim.applyCommand(u);
    sim.step();
    const rattle::sim::SensorSample m = sim.measure();
    const auto b = std::chrono::steady_clock::now();
    if (!std::isfinite(m.r_world.x())) std::printf("non-finite state\n");
    step_us.push_back(std::chrono::duration<double, std::micro>(b - a).count());
  }
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return {{"step_us_p50", rattle::test_support::percentile(step_us, 50)},
          {"step_us_p99", rattle::test_support::percentile(step_us, 99)},
          {"step_us_max", rattle::test_support::percentile(step_us, 100)},
          {"max_real_time_factor", sim_seconds / wall},
          {"integrator_accuracy", s.integrator_accuracy},
          {"sim_seconds", sim_seconds}};
}

}  // namespace

int main() {
  const std::string root = RATTLE_SOURCE_DIR;
  const rattle::model::Scenario sc = rattle::model::Scenario::load(root + "/config/scenarios/iss_two_walls.yaml");
  rattle::sim::SimSettings s = rattle::sim::loadSimNodeConfig(root + "/config/sim.yaml").sim;
  s.sensor_rate_hz = sc.sensor_noise.rate_hz;
  rattle::test_support::BenchEntries entries;
  entries["sim_core_step_shipped_accuracy"] = run(sc, s, 300.0);
  s.integrator_accuracy = 1e-6;
  entries["sim_core_step_accuracy_1e-6"] = run(sc, s, 300.0);
  for (const auto& e : entries) {
    std::printf("%s: p50 %.1f us, p99 %.1f us, max RTF %.0fx\n", e.first.c_str(), e.second.at("step_us_p50"),
                e.second.at("step_us_p99"), e.second.at("max_real_time_factor"));
  }
  if (!rattle::test_support::writeBenchJson(entries, "sim")) {
    std::printf("cannot write results/bench/sim.json\n");
    return 1;
  }
  return 0;
}
