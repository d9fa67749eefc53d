#pragma once
/// \file
/// The local planner's replanning, written once for its node and the in-process runner (runner.h):
/// how often it replans (before the current plan runs out, so the plans overlap and each solve is
/// warm-started from the previous one shifted to the new t0) and from which state a plan starts.
///
/// Start rule (`node.replan_start` of config/local_planner.yaml):
/// - `measured`: the estimated state at t0 (the measured position);
/// - `plan`: the current plan's state at t0 when the robot is inside the tube around it (its
///   position within the tube's position extents Z of the plan's, per world axis), else the
///   estimated state. The controller's reference then continues without a jump at the switch and
///   the tube absorbs the tracking error, as it does along one plan.
#include <string>

#include "rattle/model/config.h"
#include "rattle/model/enum_names.h"
#include "rattle/model/trajectory.h"
#include "rattle/model/types.h"

namespace rattle {
namespace mission {

enum class ReplanStart { kMeasured, kPlan };
const model::EnumNames<ReplanStart>& replanStartNames();
const char* toString(ReplanStart s);

/// When and from where the local planner replans: `replan_period` and `replan_start` of the `node`
/// block of the local planner's settings file (the node reads the same block, and tunes the period
/// live).
struct ReplanSettings {
  double period_s{3.0};  ///< s between periodic replans; 0 < period <= N dt (the plan's horizon)
  ReplanStart start{ReplanStart::kPlan};
  /// Reads root["node"]; `horizon_s` = N dt of the planner. Throws model::ConfigError naming the
  /// file and the field (a period longer than the horizon would leave the robot without a plan).
  static ReplanSettings fromConfig(const model::ConfigNode& root, double horizon_s);
  static ReplanSettings load(const std::string& file, double horizon_s);
};

/// The state a plan made at t0 starts from.
struct StartState {
  model::State x0{model::State::Zero()};
  bool from_plan{false};  ///< the current plan's state (else the estimated one)
};

/// By `rule`: `x_estimated` (the estimator's state with the measured position), or the state of
/// `current_plan` (may be null: no plan yet) at t0_s when t0 lies within it and the robot's
/// position is within `z_extent_world_m` (the tube's position extents; null: no usable tube) of
/// the plan's position there, per world axis.
StartState replanStart(ReplanStart rule, const model::State& x_estimated, const model::Trajectory* current_plan,
                       double t0_s, const model::Vec3* z_extent_world_m);

}  // namespace mission
}  // namespace rattle
