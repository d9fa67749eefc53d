#include "rattle/local_planner/reference.h"

#include <cmath>

#include "rattle/model/rigid_body.h"

namespace rattle {
namespace local_planner {

bool ReferenceTrajectory::add(double t_s, const State& x) {
  if (!std::isfinite(t_s) || !x.allFinite()) return false;
  if (!t_.empty() && t_s <= t_.back()) return false;
  State y = x;
  model::normalizeQuat(y);
  model::TrajectoryPoint p;
  p.t_s = t_s;
  p.r_world = y.segment<3>(model::kPos);
  p.v_world = y.segment<3>(model::kVel);
  p.q_world_body = model::quatFromState(y);
  p.omega_body = y.segment<3>(model::kOmega);
  if (!traj_.add(p)) return false;
  t_.push_back(t_s);
  x_.push_back(y);
  return true;
}

State ReferenceTrajectory::sample(double t) const {
  const model::TrajectoryPoint p = model::sampleTrajectory(traj_, t);
  return model::makeState(p.r_world, p.v_world, p.q_world_body, p.omega_body);
}

}  // namespace local_planner
}  // namespace rattle
