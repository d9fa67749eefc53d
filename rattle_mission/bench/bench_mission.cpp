// Benchmark of the in-process mission runner: whole missions (both shipped ISS scenarios, CovarWeight,
// seeds 1-3) in simulated time, against real time, one run at a time and two processes at once (the
// runner's --jobs 2). Writes results/bench/mission.json.
//   mission/<scenario>  real_time_factor = simulated s / wall s (median, min), the same per CPU s, wall_s per run
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <vector>

#include "rattle/mission/runner.h"
#include "rattle/test_support/bench_json.h"

using namespace rattle;

int main(int argc, char** argv) {
  const std::string root = argc > 1 ? argv[1] : std::string(RATTLE_SOURCE_DIR);
  rattle::test_support::BenchEntries entries;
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
    entries[key]["real_time_factor_median"] = rattle::test_support::percentile(rtf, 50);
    entries[key]["real_time_factor_min"] = rattle::test_support::percentile(rtf, 0);
    // Simulated seconds per second of processor time: the same figure without other load on the machine.
    entries[key]["cpu_real_time_factor_median"] = rattle::test_support::percentile(rtf_cpu, 50);
    entries[key]["wall_s_median"] = rattle::test_support::percentile(wall, 50);
    entries[key]["simulated_s_median"] = rattle::test_support::percentile(sim, 50);
    entries[key]["runs"] = static_cast<double>(rtf.size());
    entries[key]["target_real_time_factor"] = 50.0;
  }
  // Throughput of the runner's --jobs 2 on this 2-core machine: two processes, each flying seeds
  // 1-3 of iss_two_walls; simulated seconds of both over the wall time of both.
  {
    const auto w0 = std::chrono::steady_clock::now();
    int fds[2][2];
    pid_t pids[2];
    for (int j = 0; j < 2; ++j) {
      if (pipe(fds[j]) != 0) return 1;
      std::fflush(stdout);
      pids[j] = fork();
      if (pids[j] == 0) {
        double simulated = 0.0;
        for (unsigned int seed = 1; seed <= 3; ++seed) {
          mission::RunnerOptions o;
          o.scenario_file = root + "/config/scenarios/iss_two_walls.yaml";
          o.config_dir = root + "/config";
          o.seed = seed + 3 * static_cast<unsigned int>(j);
          simulated += mission::runMission(o).mission_time_s;
        }
        const ssize_t w = write(fds[j][1], &simulated, sizeof(simulated));
        std::_Exit(w == sizeof(simulated) ? 0 : 1);
      }
    }
    double simulated = 0.0;
    for (int j = 0; j < 2; ++j) {
      double v = 0.0;
      if (read(fds[j][0], &v, sizeof(v)) != sizeof(v)) return 1;
      simulated += v;
      int st = 0;
      waitpid(pids[j], &st, 0);
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - w0).count();
    std::printf("mission/parallel2: %.0f s simulated by 2 processes in %.1f s wall (%.0fx real time)\n", simulated,
                wall, simulated / wall);
    entries["mission/parallel2"]["real_time_factor"] = simulated / wall;
    entries["mission/parallel2"]["simulated_s"] = simulated;
    entries["mission/parallel2"]["wall_s"] = wall;
    entries["mission/parallel2"]["runs"] = 6;
    entries["mission/parallel2"]["target_real_time_factor"] = 50.0;
  }
  return rattle::test_support::writeBenchJson(entries, "mission") ? 0 : 1;
}
