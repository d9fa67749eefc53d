#include "rattle/model/trajectory.h"

#include <algorithm>
#include <cmath>

namespace rattle {
namespace model {

bool Trajectory::valid(std::string* why) const {
  auto fail = [why](const std::string& w) {
    if (why) *why = w;
    return false;
  };
  if (points.empty()) return fail("plan has no rows");
  if (!std::isfinite(stop_duration_s) || stop_duration_s < 0.0) {
    return fail("stop duration " + std::to_string(stop_duration_s) + " s is not finite and >= 0");
  }
  for (size_t i = 0; i < points.size(); ++i) {
    const TrajectoryPoint& p = points[i];
    if (!std::isfinite(p.t_s) || !p.r_world.allFinite() || !p.v_world.allFinite() || !p.omega_body.allFinite() ||
        !p.force_world.allFinite() || !p.torque_body.allFinite() || !p.q_world_body.coeffs().allFinite()) {
      return fail("row " + std::to_string(i) + " has a non-finite value");
    }
    if (std::abs(p.q_world_body.norm() - 1.0) > 1e-6) return fail("row " + std::to_string(i) + " quaternion not unit");
    if (i > 0 && !(p.t_s > points[i - 1].t_s)) return fail("row " + std::to_string(i) + " time not increasing");
  }
  return true;
}

bool Trajectory::add(const TrajectoryPoint& p) {
  if (!std::isfinite(p.t_s) || !p.r_world.allFinite() || !p.v_world.allFinite() || !p.omega_body.allFinite() ||
      !p.force_world.allFinite() || !p.torque_body.allFinite() || !p.q_world_body.coeffs().allFinite() ||
      !(p.q_world_body.norm() > 0.0)) {
    return false;
  }
  if (!points.empty() && !(p.t_s > points.back().t_s)) return false;
  TrajectoryPoint q = p;
  q.q_world_body.normalize();
  if (!points.empty() && q.q_world_body.coeffs().dot(points.back().q_world_body.coeffs()) < 0.0) {
    q.q_world_body.coeffs() = -q.q_world_body.coeffs();
  }
  points.push_back(q);
  return true;
}

int activeRow(const Trajectory& tr, double t) {
  const auto& pts = tr.points;
  if (pts.empty() || t < pts.front().t_s) return -1;
  const auto it = std::upper_bound(pts.begin(), pts.end(), t, [](double tt, const TrajectoryPoint& p) { return tt < p.t_s; });
  return static_cast<int>(it - pts.begin()) - 1;
}

TrajectoryPoint sampleTrajectory(const Trajectory& tr, double t) {
  const auto& pts = tr.points;
  if (t <= pts.front().t_s) {
    TrajectoryPoint p = pts.front();
    p.t_s = t;
    return p;
  }
  if (t >= pts.back().t_s) {
    TrajectoryPoint p = pts.back();
    p.t_s = t;
    const double T = tr.stop_duration_s;
    if (T > 0.0) {
      // Constant deceleration v_N / T along the last velocity: v = v_N (1 - tau / T).
      // At rest from restTime() on (compared as such: t - t_N may round below T there).
      const bool rests = t >= tr.restTime();
      const double tau = rests ? T : t - pts.back().t_s;
      p.r_world += p.v_world * (tau - 0.5 * tau * tau / T);
      p.v_world *= 1.0 - tau / T;
      if (rests) p.force_world.setZero();
    } else {
      p.v_world.setZero();
      p.force_world.setZero();
    }
    p.omega_body.setZero();
    p.torque_body.setZero();
    return p;
  }
  const auto it = std::upper_bound(pts.begin(), pts.end(), t, [](double tt, const TrajectoryPoint& p) { return tt < p.t_s; });
  const TrajectoryPoint& b = *it;
  const TrajectoryPoint& a = *(it - 1);
  const double h = b.t_s - a.t_s;
  const double s = (t - a.t_s) / h;
  const double s2 = s * s, s3 = s2 * s;
  TrajectoryPoint p;
  p.t_s = t;
  // Cubic Hermite basis and its derivative (per unit s).
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  const double d00 = 6 * s2 - 6 * s, d10 = 3 * s2 - 4 * s + 1, d01 = -6 * s2 + 6 * s, d11 = 3 * s2 - 2 * s;
  p.r_world = h00 * a.r_world + h10 * h * a.v_world + h01 * b.r_world + h11 * h * b.v_world;
  p.v_world = (d00 * a.r_world + d10 * h * a.v_world + d01 * b.r_world + d11 * h * b.v_world) / h;
  p.q_world_body = a.q_world_body.slerp(s, b.q_world_body);
  p.omega_body = (1.0 - s) * a.omega_body + s * b.omega_body;
  p.force_world = a.force_world;
  p.torque_body = a.torque_body;
  return p;
}

}  // namespace model
}  // namespace rattle
