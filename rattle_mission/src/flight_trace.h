#pragma once
// The runner's flight trace (RunnerOptions::trace_csv): one CSV row every 12 sensor periods with
// the true and reference states, the tube's nominal, the applied and planned wrench, and the
// estimate. Private to rattle_mission/src.
#include <fstream>
#include <string>

#include "rattle/estimator/estimator.h"
#include "rattle/model/trajectory.h"
#include "rattle/model/types.h"

namespace rattle {
namespace mission {
namespace detail {

class FlightTrace {
 public:
  /// Opens `path` and writes the header; an empty path: no trace. Throws std::runtime_error when
  /// the file cannot be written.
  explicit FlightTrace(const std::string& path);
  /// Writes the row of sensor period k (every 12th) when the trace is open.
  void add(long k, double t, int mode, const model::State& x_true, const model::Input& applied,
           const model::TrajectoryPoint& reference, const model::Vec3& nominal_world,
           const estimator::EstimateSnapshot& snap);

 private:
  std::ofstream out_;
};

}  // namespace detail
}  // namespace mission
}  // namespace rattle
