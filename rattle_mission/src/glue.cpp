#include "rattle/mission/glue.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rattle/model/rigid_body.h"

namespace rattle {
namespace mission {

model::Trajectory fromLocalPlan(const local_planner::LocalPlan& plan) {
  model::Trajectory tr;
  tr.points.reserve(plan.x.size());
  for (size_t k = 0; k < plan.x.size(); ++k) {
    model::TrajectoryPoint p;
    p.t_s = plan.t0_s + static_cast<double>(k) * plan.dt_s;
    p.r_world = plan.x[k].segment<3>(model::kPos);
    p.v_world = plan.x[k].segment<3>(model::kVel);
    p.q_world_body = model::quatFromState(plan.x[k]).normalized();
    p.omega_body = plan.x[k].segment<3>(model::kOmega);
    if (k < plan.u.size()) {
      p.force_world = p.q_world_body * Vec3(plan.u[k].head<3>());
      p.torque_body = plan.u[k].tail<3>();
    }
    tr.add(p);
  }
  if (!tr.empty() && plan.stop_duration_s > 0.0 && plan.stop_force_world.allFinite()) {
    tr.stop_duration_s = plan.stop_duration_s;
    tr.points.back().force_world = plan.stop_force_world;
  }
  return tr;
}

model::Trajectory fromGlobalPlan(const global_planner::Plan& plan, double t_start_s,
                                 const Eigen::Quaterniond& q_world_body) {
  model::Trajectory tr;
  tr.points.reserve(plan.rows.size());
  for (const auto& row : plan.rows) {
    model::TrajectoryPoint p;
    p.t_s = t_start_s + row.t_s;
    p.r_world = row.r_world;
    p.v_world = row.v_world;
    p.q_world_body = q_world_body;
    p.force_world = row.F_world;
    tr.add(p);  // a repeated time at a segment join keeps the first row
  }
  return tr;
}

local_planner::ReferenceTrajectory toReference(const model::Trajectory& global) {
  local_planner::ReferenceTrajectory ref;
  for (const auto& p : global.points) {
    ref.add(p.t_s, model::makeState(p.r_world, p.v_world, p.q_world_body, p.omega_body));
  }
  return ref;
}

model::Trajectory fallbackSegment(const model::Trajectory& global, const Vec3& r_world, double t_now_s, int N,
                                  double dt_s) {
  model::Trajectory out;
  if (global.empty()) return out;
  double t_best = global.startTime();
  double best = std::numeric_limits<double>::infinity();
  for (double tg = global.startTime(); tg <= global.endTime() + 1e-9; tg += 0.1) {
    const double d = (model::sampleTrajectory(global, tg).r_world - r_world).norm();
    if (d < best) {
      best = d;
      t_best = tg;
    }
  }
  for (int k = 0; k <= N; ++k) {
    model::TrajectoryPoint p = model::sampleTrajectory(global, t_best + k * dt_s);
    p.t_s = t_now_s + k * dt_s;
    out.add(p);
  }
  return out;
}

const char* toString(ReferenceMode m) {
  switch (m) {
    case ReferenceMode::kHold:
      return "holding";
    case ReferenceMode::kLocal:
      return "tracking local";
    case ReferenceMode::kLocalStopping:
      return "stopping (local plan ended)";
    case ReferenceMode::kLocalEnded:
      return "holding (local plan ended)";
    case ReferenceMode::kGlobal:
      return "tracking global";
    case ReferenceMode::kGlobalEnded:
      return "holding (global plan ended)";
  }
  return "?";
}

void ReferenceSelector::setHold(const Vec3& r_world, const Eigen::Quaterniond& q_world_body) {
  hold_ = model::TrajectoryPoint();
  hold_.r_world = r_world;
  hold_.q_world_body = q_world_body.normalized();
  have_hold_ = true;
}

void ReferenceSelector::setLocalPlan(model::Trajectory plan) {
  local_ = std::move(plan);
  have_local_ = !local_.empty();
  last_is_local_ = have_local_;
}

void ReferenceSelector::setGlobalPlan(model::Trajectory plan) {
  global_ = std::move(plan);
  have_global_ = !global_.empty();
  if (have_global_) last_is_local_ = false;
}

ReferenceChoice ReferenceSelector::select(double t) const {
  ReferenceChoice c;
  c.hold = hold_;
  c.hold.t_s = t;
  if (have_local_ && (last_is_local_ || !have_global_ || t <= local_.endTime())) {
    c.plan = &local_;
    c.mode = t <= local_.endTime()   ? ReferenceMode::kLocal
             : t < local_.restTime() ? ReferenceMode::kLocalStopping
                                     : ReferenceMode::kLocalEnded;
  } else if (have_global_) {
    c.plan = &global_;
    c.mode = t <= global_.endTime() ? ReferenceMode::kGlobal : ReferenceMode::kGlobalEnded;
  }
  return c;
}

ComposedWrench composeWrench(const Vec3& force_world, const Eigen::Quaterniond& q_world_body, const Vec3& omega_body,
                             const model::TrajectoryPoint& ref, const tube_mpc::AttitudeControlGains& gains,
                             const Vec3& inertia_diag_hat, const WrenchLimits& limits) {
  ComposedWrench w;
  const Vec3 f_body = q_world_body.conjugate() * force_world;
  const Vec3 f_clip = f_body.cwiseMax(-limits.force_max_body).cwiseMin(limits.force_max_body);
  w.force_clipped = (f_clip - f_body).norm() > 1e-12;
  tube_mpc::AttitudeReference att;
  att.q_world_body = ref.q_world_body;
  att.omega_body = ref.omega_body;
  att.tau_body = ref.torque_body;
  const tube_mpc::AttitudeCommand c =
      tube_mpc::attitudeControl(gains, q_world_body, omega_body, att, inertia_diag_hat, limits.torque_max_body);
  w.tau_feedforward_body = ref.torque_body;
  w.tau_feedback_body = c.tau_body - ref.torque_body;
  w.torque_clipped = c.saturated;
  w.u_body << f_clip, c.tau_body;
  return w;
}

model::TubeReport tubeReport(const tube_mpc::TubeMpc& mpc) {
  model::TubeReport r;
  if (!mpc.hasModel()) return r;
  const tube_mpc::TubeModel& m = mpc.model();
  r.certified = m.status == tube_mpc::TubeUpdateStatus::kOk || m.status == tube_mpc::TubeUpdateStatus::kReducedCoverage;
  for (int a = 0; a < 3; ++a) {
    r.executable_force_world_N(a) = m.axis[a].tightened_force_max_N;
    r.z_extent_world_m(a) = m.axis[a].mrpi.extent(0);
  }
  r.mass_hat_kg = m.mass_hat_kg;
  r.mass_sigma_kg = m.mass_sigma_kg;
  r.coverage_sigma = m.coverage_sigma;
  return r;
}

model::World robustWorld(const model::World& world, const Vec3& z_extent_world) {
  model::World w = world;
  const Vec3 z = z_extent_world.cwiseAbs();
  w.robot_radius = world.robot_radius + z.norm();
  const Vec3 centre = 0.5 * (world.bounds.min + world.bounds.max);
  w.bounds.min = (world.bounds.min + z).cwiseMin(centre - Vec3::Constant(1e-3));
  w.bounds.max = (world.bounds.max - z).cwiseMax(centre + Vec3::Constant(1e-3));
  return w;
}

}  // namespace mission
}  // namespace rattle
