// Benchmark of the in-process mission runner: whole missions (both shipped ISS scenarios, CovarWeight,
// seeds 1-3) in simulated time, against real time. Writes results/bench/mission.json.
//   mission/<scenario>  real_time_factor = simulated s / wall s (median, min), the same per CPU s, wall_s per run
#include <cstdio>
#include <vector>

#include "rattle/mission/runner.h"
#include "rattle/model/bench_json.h"

using namespace rattle;

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : std::string(RATTLE_SOURCE_DIR);
  model::BenchEntries entries;
  for (const char* name : {"iss_two_walls", "iss_astronaut_replan"}) {
    std::vector<double> rtf, rtf_cpu, wall, sim;
    for (unsigned int seed = 1; seed <= 3; ++seed) {
      mission::RunnerOptions o;
      o.scenario_file = root + "/config/scenarios/" + name + ".yaml";
      o.config_dir = root + "/config";
      o.seed = seed;
      const mission::RunSummary s = mission::runMission(o);
      rtf.push_back(s.mission_time_s / s.wall_time_s);
      rtf_cpu.push_back(s.mission_time_s / s.cpu_time_s);
      wall.push_back(s.wall_time_s);
      sim.push_back(s.mission_time_s);
      std::printf("mission/%s seed %u: %.1f s simulated in %.2f s wall (%.0fx real time), %.2f s CPU (%.0fx), goal %s\n",
                  name, seed, s.mission_time_s, s.wall_time_s, s.mission_time_s / s.wall_time_s, s.cpu_time_s,
                  s.mission_time_s / s.cpu_time_s, s.goal_reached ? "yes" : "no");
    }
    const std::string key = std::string("mission/") + name;
    entries[key]["real_time_factor_median"] = model::percentile(rtf, 50);
    entries[key]["real_time_factor_min"] = model::percentile(rtf, 0);
    // Simulated seconds per second of processor time: the same figure without other load on the machine.
    entries[key]["cpu_real_time_factor_median"] = model::percentile(rtf_cpu, 50);
    entries[key]["wall_s_median"] = model::percentile(wall, 50);
    entries[key]["simulated_s_median"] = model::percentile(sim, 50);
    entries[key]["runs"] = static_cast<double>(rtf.size());
    entries[key]["target_real_time_factor"] = 50.0;
  }
  return model::writeBenchJson(entries, "mission") ? 0 : 1;
}
