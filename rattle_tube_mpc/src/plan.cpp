#include "rattle/tube_mpc/plan.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace rattle {
namespace tube_mpc {

void fillReference(const Plan& plan, double t0, double dt, int N, Reference* ref) {
  ref->horizon = N;
  for (int k = 0; k <= N; ++k) {
    const PlanPoint p = samplePlan(plan, t0 + k * dt);
    ref->x_world.col(k).head<3>() = p.r_world;
    ref->x_world.col(k).tail<3>() = p.v_world;
    if (k < N) {
      // Average of the held force over [t_k, t_k + dt] so a step that straddles rows is exact in impulse.
      const double ta = t0 + k * dt, tb = ta + dt;
      model::Vec3 impulse = model::Vec3::Zero();
      double t = ta;
      while (t < tb) {
        const PlanPoint q = samplePlan(plan, t);
        double t_next = tb;
        if (t >= plan.startTime() && t < plan.endTime()) {
          const auto it = std::upper_bound(plan.points.begin(), plan.points.end(), t,
                                           [](double tt, const PlanPoint& pp) { return tt < pp.t_s; });
          t_next = std::min(tb, it->t_s);
        } else if (t < plan.startTime()) {
          t_next = std::min(tb, plan.startTime());
        } else if (t < plan.restTime()) {  // the stop past the end: its force until it rests
          t_next = std::min(tb, plan.restTime());
        }
        impulse += (t_next - t) * q.force_world;
        t = t_next;
      }
      ref->force_world.col(k) = impulse / dt;
    }
  }
}

double alignmentDelay(const Plan& plan, double t_now_s, const model::TransState& x_now, double max_delay_s,
                      double velocity_weight_s, double step_s) {
  if (plan.empty() || !(step_s > 0.0) || !x_now.allFinite()) return 0.0;
  const double d_max = std::min(max_delay_s, t_now_s - plan.startTime());
  double best_d = 0.0, best = std::numeric_limits<double>::infinity();
  for (int k = 0; k * step_s <= d_max + 1e-12; ++k) {
    const double d = k * step_s;
    const PlanPoint p = samplePlan(plan, t_now_s - d);
    const double cost = (x_now.head<3>() - p.r_world).squaredNorm() +
                        velocity_weight_s * velocity_weight_s * (x_now.tail<3>() - p.v_world).squaredNorm();
    if (cost < best) {
      best = cost;
      best_d = d;
    }
  }
  return best_d;
}

void delayPlan(Plan* plan, double d_s) {
  for (PlanPoint& p : plan->points) p.t_s += d_s;
}

}  // namespace tube_mpc
}  // namespace rattle
