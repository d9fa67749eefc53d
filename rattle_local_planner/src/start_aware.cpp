#include <algorithm>
#include <cmath>
#include <limits>

#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/nlp_builder.h"
#include "rattle/local_planner/start_aware.h"

namespace rattle {
namespace local_planner {

namespace {

/// Fractions of the acceleration available in every direction that the start-state-aware clearance
/// and bounds assume: nearly all of it to stop a motion into the margin (anything less lets the plan
/// go deeper than it must), half of it (and half the speed limit) to leave the margin, the rest
/// staying free for the tangential motion.
constexpr double kBrakeAuthority = 0.9;
constexpr double kEscapeAuthority = 0.5;
/// Position bounds at or beyond this (m) are none (NlpProblem's default 1e19).
constexpr double kUnbounded = 1e18;

/// Lower bound on a distance-like coordinate d(t) that starts at d0 with rate rate0: while it
/// falls it is braked at m.brake_accel_mps2, then driven outwards at m.escape_accel_mps2 until its
/// rate reaches max(rate0, m.escape_speed_mps).
double escapeDistance(double d0, double rate0, const EscapeModel& m, double t) {
  double d = d0, rate = rate0;
  if (rate < 0.0) {  // braking
    if (!(m.brake_accel_mps2 > 0.0)) return d + rate * t;
    const double tb = std::min(t, -rate / m.brake_accel_mps2);
    d += rate * tb + 0.5 * m.brake_accel_mps2 * tb * tb;
    rate += m.brake_accel_mps2 * tb;
    t -= tb;
  }
  const double v_cap = std::max(rate, m.escape_speed_mps);
  if (!(m.escape_accel_mps2 > 0.0)) return d + rate * t;
  const double ta = std::min(t, std::max(0.0, (v_cap - rate) / m.escape_accel_mps2));
  d += rate * ta + 0.5 * m.escape_accel_mps2 * ta * ta;
  rate += m.escape_accel_mps2 * ta;
  return d + rate * (t - ta);
}

}  // namespace

Vec3 outwardNormal(const model::Ellipsoid& e, const Vec3& p) {
  Vec3 closest;
  const double d = model::signedDistance(e, p, &closest);
  Vec3 n = p - closest;
  if (d < 0.0) n = -n;
  if (n.norm() < 1e-9) {
    const Vec3 local = e.world_R_ellipsoid.conjugate() * (p - e.center_world);
    n = e.world_R_ellipsoid * local.cwiseQuotient(e.semi_axes.cwiseAbs2());
  }
  if (n.norm() < 1e-12) n = Vec3::UnitX();
  return n.normalized();
}

std::vector<Vec3> brakingNormals(const std::vector<model::Ellipsoid>& obstacles, const Vec3& r) {
  std::vector<Vec3> out;
  out.reserve(obstacles.size());
  for (const auto& e : obstacles) out.push_back(outwardNormal(e, r));
  return out;
}

double terminalBrakingReserve(const NlpProblem& p, const std::vector<model::Ellipsoid>& obstacles, const State& x_end) {
  double worst = std::numeric_limits<double>::infinity();
  if (!(p.terminal_brake_accel > 0.0)) return worst;
  const Vec3 r = x_end.segment<3>(model::kPos);
  const Vec3 v = x_end.segment<3>(model::kVel);
  const double rho = p.clearanceAt(p.N);
  for (const auto& e : obstacles) {
    const double rate = outwardNormal(e, r).dot(v);
    const double depth = rate < 0.0 ? rate * rate / (2.0 * p.terminal_brake_accel) : 0.0;
    worst = std::min(worst, model::signedDistance(e, r) - rho - depth);
  }
  // The world bounds of node N, per axis and side (NlpProblem's braking rows for them).
  const Vec3& r_min = p.positionMinAt(p.N);
  const Vec3& r_max = p.positionMaxAt(p.N);
  const double two_a = 2.0 * p.terminal_brake_accel;
  for (int i = 0; i < 3; ++i) {
    const double out_hi = std::max(0.0, v(i)), out_lo = std::max(0.0, -v(i));
    if (r_max(i) < kUnbounded) worst = std::min(worst, r_max(i) - r(i) - out_hi * out_hi / two_a);
    if (r_min(i) > -kUnbounded) worst = std::min(worst, r(i) - r_min(i) - out_lo * out_lo / two_a);
  }
  return worst;
}

std::vector<double> startAwareClearance(const State& x0, const model::World& world, double rho, int N, double dt_s,
                                        const EscapeModel& escape, double slack_m) {
  std::vector<double> out(static_cast<size_t>(N + 1), rho);
  const Vec3 r0 = x0.segment<3>(model::kPos);
  const Vec3 v0 = x0.segment<3>(model::kVel);
  for (const auto& e : world.obstacles) {
    const double d0 = model::signedDistance(e, r0);
    const double rate0 = outwardNormal(e, r0).dot(v0);  // rate of change of the distance at x0
    for (int k = 0; k <= N; ++k) {
      const double d = escapeDistance(d0, rate0, escape, k * dt_s);
      double& rk = out[static_cast<size_t>(k)];
      rk = std::min(rk, d - slack_m);
    }
  }
  return out;
}

void startAwareBounds(const State& x0, const model::Bounds& bounds, int N, double dt_s, const EscapeModel& escape,
                      std::vector<Vec3>* lower, std::vector<Vec3>* upper) {
  lower->assign(static_cast<size_t>(N + 1), bounds.min);
  upper->assign(static_cast<size_t>(N + 1), bounds.max);
  const Vec3 r0 = x0.segment<3>(model::kPos);
  const Vec3 v0 = x0.segment<3>(model::kVel);
  for (int k = 0; k <= N; ++k) {
    const double t = k * dt_s;
    for (int i = 0; i < 3; ++i) {
      const double d_lo = escapeDistance(r0(i) - bounds.min(i), v0(i), escape, t);
      const double d_hi = escapeDistance(bounds.max(i) - r0(i), -v0(i), escape, t);
      (*lower)[static_cast<size_t>(k)](i) = bounds.min(i) + std::min(0.0, d_lo);
      (*upper)[static_cast<size_t>(k)](i) = bounds.max(i) - std::min(0.0, d_hi);
    }
  }
}

void applyStartAwareMargins(const LocalPlannerSettings& settings, const PlanRequest& req, double force_ball_n,
                            NlpProblem* p, LocalPlan* out) {
  const int N = p->N;
  const double dt = p->dt;
  // The plan starts at x0 as it is (tracking error, noise): where x0 is inside the obstacle margin
  // or the bounds, or heads out faster than it can brake, node k gets what braking and then an
  // escape along the outward normal reach by t_k (escapeDistance), rising to the full clearance
  // and bounds. The body box and the executable world box both contain the ball of radius
  // force_ball_n, so that acceleration is available in every direction at any attitude.
  const double a_ball = force_ball_n / req.theta_hat(0);
  EscapeModel escape;
  escape.brake_accel_mps2 = kBrakeAuthority * a_ball;
  escape.escape_accel_mps2 = kEscapeAuthority * a_ball;
  escape.escape_speed_mps = kEscapeAuthority * settings.velocity_max_world.minCoeff();
  p->clearance_per_node = startAwareClearance(p->x0, req.world, p->clearance, N, dt, escape, p->support_epsilon);
  // Recursive feasibility: the plan ends where braking at this same deceleration stops an approach
  // outside the clearance, so that the next plan, which starts there, needs no relaxation. The
  // approach is measured along each obstacle's outward normal at the reference's last position,
  // where the terminal cost pulls the plan's end (the next plan's start-aware model uses the normal
  // at its own start; the two agree on the faces and differ round an obstacle's rim).
  p->terminal_brake_accel = settings.terminal_braking ? escape.brake_accel_mps2 : 0.0;
  p->terminal_brake_normal.clear();
  if (p->terminal_brake_accel > 0.0) {
    p->terminal_brake_normal = brakingNormals(req.world.obstacles, p->reference.back().segment<3>(model::kPos));
  }
  out->terminal_brake_accel_mps2 = p->terminal_brake_accel;
  for (int k = 1; k <= N; ++k) {
    if (p->clearance_per_node[static_cast<size_t>(k)] < p->clearance) ++out->relaxed_nodes;
  }
  startAwareBounds(p->x0, req.world.bounds, N, dt, escape, &p->position_min_per_node, &p->position_max_per_node);
  for (int k = 1; k <= N; ++k) {
    const size_t kn = static_cast<size_t>(k);
    if ((p->position_min_per_node[kn].array() < req.world.bounds.min.array()).any() ||
        (p->position_max_per_node[kn].array() > req.world.bounds.max.array()).any()) {
      ++out->relaxed_bound_nodes;
    }
  }
}

}  // namespace local_planner
}  // namespace rattle
