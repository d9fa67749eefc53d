#pragma once
/// \file
/// Small helpers for benchmark programs: percentiles and writing `results/bench/<file>.json`
/// (a flat map of entry name -> {metric: value}); `make bench` merges them into bench.json.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <map>
#include <string>
#include <sys/stat.h>
#include <vector>

namespace rattle {
namespace test_support {

/// Linear-interpolated percentile p in [0, 100] of the values (copied, then sorted).
inline double percentile(std::vector<double> v, double p) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const double idx = p / 100.0 * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(idx));
  const size_t hi = std::min(v.size() - 1, lo + 1);
  return v[lo] + (idx - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

using BenchEntries = std::map<std::string, std::map<std::string, double>>;

/// Writes entries to `dir/name.json`; dir defaults to $RATTLE_BENCH_DIR or results/bench.
inline bool writeBenchJson(const BenchEntries& entries, const std::string& name) {
  const char* env = std::getenv("RATTLE_BENCH_DIR");
  const std::string dir = env ? env : "results/bench";
  ::mkdir("results", 0755);
  ::mkdir(dir.c_str(), 0755);
  std::ofstream out(dir + "/" + name + ".json");
  if (!out) return false;
  out << "{\n";
  size_t i = 0;
  for (const auto& e : entries) {
    out << "  \"" << e.first << "\": {";
    size_t j = 0;
    for (const auto& m : e.second) {
      out << "\"" << m.first << "\": ";
      if (std::isfinite(m.second)) {
        out << m.second;
      } else {
        out << "null";
      }
      out << (++j < e.second.size() ? ", " : "");
    }
    out << "}" << (++i < entries.size() ? "," : "") << "\n";
  }
  out << "}\n";
  return true;
}

}  // namespace test_support
}  // namespace rattle
