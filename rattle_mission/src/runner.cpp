// runMission (runner.h): the loop by job is MissionLoop (mission_loop.h); the command line's parsers.
#include "rattle/mission/runner.h"

#include <chrono>
#include <ctime>
#include <sstream>
#include <stdexcept>

#include "mission_loop.h"

namespace rattle {
namespace mission {

model::InformationWeighting::Mode parseWeighting(const std::string& t) {
  const auto& names = model::InformationWeighting::modeNames();
  if (const auto* mode = names.find(t)) return *mode;
  throw std::invalid_argument("unknown weighting '" + t + "' (expected one of " + names.list() + ")");
}

std::vector<unsigned int> parseSeeds(const std::string& text) {
  auto bad = [&](const std::string& why) {
    return std::invalid_argument("bad seed range '" + text + "': " + why + " (expected e.g. 1-20, 3 or 1,4,7)");
  };
  auto number = [&](const std::string& s) -> unsigned int {
    if (s.empty() || s.find_first_not_of("0123456789") != std::string::npos) throw bad("'" + s + "' is not a number");
    if (s.size() > 9) throw bad("'" + s + "' is too large");
    return static_cast<unsigned int>(std::stoul(s));
  };
  std::vector<unsigned int> seeds;
  std::stringstream ss(text);
  std::string part;
  if (text.empty()) throw bad("empty");
  while (std::getline(ss, part, ',')) {
    const size_t dash = part.find('-');
    if (dash == std::string::npos) {
      seeds.push_back(number(part));
    } else {
      const unsigned int a = number(part.substr(0, dash)), b = number(part.substr(dash + 1));
      if (b < a) throw bad("range end before its start");
      if (b - a > 100000) throw bad("range too long");
      for (unsigned int s = a; s <= b; ++s) seeds.push_back(s);
    }
  }
  if (seeds.empty()) throw bad("no seed");
  return seeds;
}

RunSummary runMission(const RunnerOptions& opt, const std::function<void(const std::string&)>& progress) {
  const auto wall0 = std::chrono::steady_clock::now();
  const std::clock_t cpu0 = std::clock();
  detail::MissionLoop loop(opt, progress);
  for (long k = 0; loop.step(k); ++k) {
  }
  RunSummary out = loop.finish();
  out.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  out.cpu_time_s = static_cast<double>(std::clock() - cpu0) / CLOCKS_PER_SEC;
  return out;
}

}  // namespace mission
}  // namespace rattle
