#include "plan_log.h"

#include <algorithm>
#include <limits>

namespace rattle {
namespace mission {
namespace detail {

using model::Vec3;

namespace {

/// The record of a plan made at t from `snap`; `world`: the true world its clearance is measured in.
PlanRecord planRecord(double t, const local_planner::LocalPlan& plan, const estimator::EstimateSnapshot& snap,
                      const model::World& world) {
  PlanRecord rec;
  rec.t_s = t;
  rec.status = local_planner::toString(plan.status);
  rec.gamma = arr(plan.gamma);
  rec.prior_variance = arr(snap.covariance.diagonal());
  rec.theta_hat = arr(snap.theta);
  rec.predicted_variance = arr(plan.predicted_variance);
  rec.iterations = plan.iterations;
  rec.relaxed_nodes = plan.relaxed_nodes;
  rec.terminal_brake_reserve_m = plan.terminal_brake_reserve_m;
  rec.fallback_solver = plan.fallback_solver;
  rec.plan_min_clearance_m = std::numeric_limits<double>::infinity();
  for (const auto& xk : plan.x) {
    rec.plan_min_clearance_m = std::min(rec.plan_min_clearance_m, world.clearance(xk.segment<3>(model::kPos)));
  }
  for (size_t k = 0; k < plan.u.size() && k < plan.x.size(); ++k) {
    const Vec3 f_world = model::quatFromState(plan.x[k]).normalized() * Vec3(plan.u[k].head<3>());
    rec.force_limit_ratio =
        std::max(rec.force_limit_ratio, (f_world.cwiseAbs().array() / plan.force_max_world.array()).maxCoeff());
  }
  rec.solve_time_s = plan.solve_time_s;
  return rec;
}

}  // namespace

PlanLog::PlanLog(const local_planner::LocalPlannerSettings& settings, const model::MeasurementModel& measurement)
    : dt_s_(settings.dt_s),
      horizon_steps_(settings.horizon_steps),
      horizon_s_(settings.horizon_steps * settings.dt_s),
      measurement_(measurement) {}

void PlanLog::add(double t, const local_planner::LocalPlan& plan, const estimator::EstimateSnapshot& snap,
                  const model::World& world, bool from_plan, RunSummary* out) {
  close(t, snap.covariance, horizonFlown(t, *out), out);
  ++out->local_plans;
  ++out->local_plan_status[local_planner::toString(plan.status)];
  // Time each weight was on: the previous plan's Gamma held until now.
  addGammaTime(t, out);
  last_gamma_ = plan.gamma;
  last_gamma_t_ = t;
  out->plans.push_back(planRecord(t, plan, snap, world));
  out->plans.back().from_plan = from_plan;
  if (from_plan) ++out->local_plans_from_plan;
  if (!local_planner::hasPlan(plan.status)) return;
  open_ = static_cast<int>(out->plans.size()) - 1;
  torque_ = Correlation();
  flown_ = Flown();
  flown_.t0 = t;
  flown_.theta = snap.theta;
  flown_.P = snap.covariance;
  flown_.fm = local_planner::FisherModel::make(measurement_, snap.theta, dt_s_, horizon_steps_, t);
  flown_.plan_x = plan.x;
  flown_.plan_u = plan.u;
}

bool PlanLog::horizonFlown(double t, const RunSummary& out) const {
  return open_ >= 0 && t >= out.plans[static_cast<size_t>(open_)].t_s + horizon_s_ - 1e-9;
}

void PlanLog::close(double t, const model::Mat4& P, bool complete, RunSummary* out) {
  if (open_ < 0) return;
  PlanRecord& r = out->plans[static_cast<size_t>(open_)];
  const model::Mat4 P_inv = flown_.P.inverse();
  r.flown_steps = static_cast<int>(flown_.u.size());
  if (flown_.u.size() >= 1) {
    const model::Mat4 F = local_planner::planFisher(flown_.x, flown_.u, flown_.theta, dt_s_, flown_.fm);
    r.flown_variance = arr((P_inv + F).inverse().diagonal());
  }
  // The plan's prediction over the same steps (planFisher stops at the shorter of its inputs).
  const std::vector<model::Input> part(flown_.plan_u.begin(),
                                       flown_.plan_u.begin() + std::min(flown_.u.size(), flown_.plan_u.size()));
  const model::Mat4 F_part = local_planner::planFisher(flown_.plan_x, part, flown_.theta, dt_s_, flown_.fm);
  r.predicted_part_variance = arr((P_inv + F_part).inverse().diagonal());
  r.achieved_variance = arr(P.diagonal());
  r.achieved_at_s = t;
  r.complete = complete;
  r.torque_correlation = torque_.value();
  open_ = -1;
}

void PlanLog::sampleFlown(double t, double dt, const model::State& x_true, const model::Input& applied) {
  if (open_ < 0 || static_cast<int>(flown_.u.size()) >= horizon_steps_) return;
  const double node_t = flown_.t0 + static_cast<double>(flown_.x.size()) * dt_s_;
  if (flown_.x.empty() || t >= node_t - 0.5 * dt) {
    if (!flown_.x.empty()) {
      flown_.u.push_back(flown_.u_sum / std::max(flown_.u_time, 1e-12));
      flown_.u_sum.setZero();
      flown_.u_time = 0.0;
    }
    if (static_cast<int>(flown_.u.size()) < horizon_steps_ || flown_.x.size() == flown_.u.size()) {
      flown_.x.push_back(x_true);
    }
  }
  flown_.u_sum += applied * dt;
  flown_.u_time += dt;
}

void PlanLog::addTorque(const model::Input& applied, const Vec3& torque_plan_body) {
  for (int i = 0; i < 3; ++i) torque_.add(applied(3 + i), torque_plan_body(i));
}

void PlanLog::finish(double t, RunSummary* out) { addGammaTime(t, out); }

void PlanLog::addGammaTime(double t, RunSummary* out) const {
  for (int i = 0; i < 4; ++i) {
    if (last_gamma_(i) > 0.0) out->gamma_on_s[i] += t - last_gamma_t_;
  }
}

}  // namespace detail
}  // namespace mission
}  // namespace rattle
