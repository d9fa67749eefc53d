#include "rattle/mission/replan.h"

#include <sstream>

namespace rattle {
namespace mission {

const model::EnumNames<ReplanStart>& replanStartNames() {
  static const model::EnumNames<ReplanStart> names{{"measured", ReplanStart::kMeasured}, {"plan", ReplanStart::kPlan}};
  return names;
}

const char* toString(ReplanStart s) { return replanStartNames().name(s); }

ReplanSettings ReplanSettings::fromConfig(const model::ConfigNode& root, double horizon_s) {
  const model::ConfigNode n = root["node"];
  ReplanSettings s;
  s.period_s = n.getPositive("replan_period");
  if (s.period_s > horizon_s + 1e-9) {
    std::ostringstream expected;
    expected << "a period of at most the horizon N dt = " << horizon_s << " s (the plan would run out before the next)";
    n.fail("replan_period", expected.str(), std::to_string(s.period_s));
  }
  s.start = n.getEnum("replan_start", replanStartNames());
  s.start_max_lag_s = n.getNonNegative("replan_start_max_lag");
  return s;
}

ReplanSettings ReplanSettings::load(const std::string& file, double horizon_s) {
  return fromConfig(model::ConfigNode::loadFile(file), horizon_s);
}

StartState replanStart(ReplanStart rule, const model::State& x_estimated, const model::Trajectory* current_plan,
                       double t0_s, const model::Vec3* z_extent_world_m, double max_lag_s) {
  StartState out;
  out.x0 = x_estimated;
  if (rule != ReplanStart::kPlan || current_plan == nullptr || current_plan->empty() || z_extent_world_m == nullptr) {
    return out;
  }
  if (t0_s < current_plan->startTime() || t0_s > current_plan->endTime()) return out;
  const model::Vec3 r = x_estimated.segment<3>(model::kPos);
  for (int i = 0; i * kStartLagStepS <= max_lag_s + 1e-12; ++i) {
    const double lag = i * kStartLagStepS;
    if (t0_s - lag < current_plan->startTime() - 1e-12) break;
    const model::Vec3 e = (r - model::sampleTrajectory(*current_plan, t0_s - lag).r_world).cwiseAbs();
    if (!e.allFinite()) return out;
    if ((e.array() <= z_extent_world_m->array()).all()) {
      const model::TrajectoryPoint p = model::sampleTrajectory(*current_plan, t0_s);
      out.x0 = model::makeState(p.r_world, p.v_world, p.q_world_body, p.omega_body);
      out.from_plan = true;
      out.lag_s = lag;
      return out;
    }
  }
  return out;
}

}  // namespace mission
}  // namespace rattle
