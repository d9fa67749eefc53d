#pragma once
/// \file
/// The global plan as the local planner's reference: time-stamped states, sampled along the horizon.
#include <vector>

#include "rattle/model/trajectory.h"
#include "rattle/model/types.h"

namespace rattle {
namespace local_planner {

using model::State;

/// A plan with absolute times t (s, the same clock as PlanRequest::t0_s) as states, sampled by the
/// flight loop's one interpolation rule (model::sampleTrajectory: Hermite position, slerp attitude;
/// before the first row the first row, after the last row the last pose at rest).
class ReferenceTrajectory {
 public:
  /// Appends a row; false (and nothing added) if t is not after the previous row or x not finite.
  bool add(double t_s, const State& x);
  void clear() {
    t_.clear();
    x_.clear();
    traj_.points.clear();
  }
  bool empty() const { return t_.empty(); }
  size_t size() const { return t_.size(); }
  double startTime() const { return t_.front(); }
  double endTime() const { return t_.back(); }
  const std::vector<double>& times() const { return t_; }
  const std::vector<State>& states() const { return x_; }
  /// The same rows as the flight loop's trajectory type (no inputs).
  const model::Trajectory& trajectory() const { return traj_; }
  /// Interpolated state at t (requires !empty()).
  State sample(double t_s) const;

 private:
  std::vector<double> t_;
  std::vector<State> x_;
  model::Trajectory traj_;
};

}  // namespace local_planner
}  // namespace rattle
