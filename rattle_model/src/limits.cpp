#include "rattle/model/limits.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rattle {
namespace model {

namespace {
void requirePositive(const Vec3& v, const char* what) {
  if (!v.allFinite() || !(v.array() > 0.0).all()) {
    std::ostringstream os;
    os << what << ": expected three positive finite limits, got [" << v.transpose() << "]";
    throw std::invalid_argument(os.str());
  }
}
}  // namespace

Vec3 inscribedWorldForceBox(const Vec3& force_max_body_N) {
  requirePositive(force_max_body_N, "inscribedWorldForceBox");
  return Vec3::Constant(force_max_body_N.minCoeff() / std::sqrt(3.0));
}

double forceBallRadius(const Vec3& force_max_world_N) {
  requirePositive(force_max_world_N, "forceBallRadius");
  return force_max_world_N.minCoeff();
}

double primitiveForceMagnitude(const Vec3& executable_force_max_world_N, double mass_hat_kg, double mass_sigma_kg,
                               double sigma_multiplier, double fraction) {
  requirePositive(executable_force_max_world_N, "primitiveForceMagnitude");
  if (!std::isfinite(mass_hat_kg) || !(mass_hat_kg > 0.0) || !std::isfinite(mass_sigma_kg) || mass_sigma_kg < 0.0 ||
      !std::isfinite(sigma_multiplier) || sigma_multiplier < 0.0) {
    std::ostringstream os;
    os << "primitiveForceMagnitude: invalid mass estimate " << mass_hat_kg << " kg, sigma " << mass_sigma_kg
       << " kg, multiplier " << sigma_multiplier;
    throw std::invalid_argument(os.str());
  }
  if (!std::isfinite(fraction) || !(fraction > 0.0) || fraction > 1.0) {
    throw std::invalid_argument("primitiveForceMagnitude: fraction must be in (0, 1], got " + std::to_string(fraction));
  }
  const double m_high = mass_hat_kg + sigma_multiplier * mass_sigma_kg;
  return fraction * executable_force_max_world_N.minCoeff() * mass_hat_kg / m_high;
}

std::string TubeReport::problem() const {
  if (!certified) return "no certified tube";
  if (!executable_force_world_N.allFinite() || !(executable_force_world_N.array() > 0.0).all()) {
    return "executable force limit not positive and finite";
  }
  if (!z_extent_world_m.allFinite() || (z_extent_world_m.array() < 0.0).any() || z_extent_world_m.maxCoeff() > 1.0) {
    return "position extents not finite, negative or above 1 m";
  }
  if (!std::isfinite(mass_hat_kg) || !(mass_hat_kg > 0.0) || !std::isfinite(mass_sigma_kg) || mass_sigma_kg < 0.0 ||
      !(coverage_sigma >= 0.0) || !std::isfinite(coverage_sigma)) {
    return "mass estimate not usable";
  }
  return "";
}

double primitiveForce(const TubeReport& r, double fraction) {
  return primitiveForceMagnitude(r.executable_force_world_N, r.mass_hat_kg, r.mass_sigma_kg, r.coverage_sigma, fraction);
}

bool forceWithinLimits(const Vec3& f_world_N, const Eigen::Quaterniond& q_world_body, const Vec3& force_max_world_N,
                       const Vec3& force_max_body_N, double tol_N) {
  const Vec3 f_body = q_world_body.normalized().conjugate() * f_world_N;
  return (f_world_N.cwiseAbs().array() <= force_max_world_N.array() + tol_N).all() &&
         (f_body.cwiseAbs().array() <= force_max_body_N.array() + tol_N).all();
}

}  // namespace model
}  // namespace rattle
