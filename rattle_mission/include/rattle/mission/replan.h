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
///   the tube absorbs the tracking error, as it does along one plan. The robot may fly the plan
///   up to `replan_start_max_lag` late (the tube MPC places a plan that arrives late where it
///   matches the robot, rattle_tube_mpc/plan.h): inside the tube around the plan's state at
///   t0 - lag it is still on the plan, and the next plan starts at the plan's state at t0, which
///   the tube then places as late again. So a plan that replaces one at its end starts at that
///   end, which terminal braking made one that can stop outside the clearance and the bounds; a
///   start from the robot's state mid-plan (heading for a wall the plan would still brake for)
///   needs the start-aware relaxation instead (measured on the lossy-link mission).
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
  double start_max_lag_s{1.0};  ///< s; how late on the plan the robot may be for a start from it (>= 0)
  /// Reads root["node"]; `horizon_s` = N dt of the planner. Throws model::ConfigError naming the
  /// file and the field (a period longer than the horizon would leave the robot without a plan).
  static ReplanSettings fromConfig(const model::ConfigNode& root, double horizon_s);
  static ReplanSettings load(const std::string& file, double horizon_s);
};

/// The state a plan made at t0 starts from.
struct StartState {
  model::State x0{model::State::Zero()};
  bool from_plan{false};  ///< the current plan's state (else the estimated one)
  double lag_s{0.0};      ///< with from_plan: how late on the plan the robot was
};

/// By `rule`: `x_estimated` (the estimator's state with the measured position), or the state of
/// `current_plan` (may be null: no plan yet) at t0_s when t0 lies within it and the robot's
/// position is within `z_extent_world_m` (the tube's position extents; null: no usable tube) of
/// the plan's position at t0_s - lag, per world axis, for the least lag in [0, max_lag_s] (steps of
/// kStartLagStepS, not before the plan's start).
StartState replanStart(ReplanStart rule, const model::State& x_estimated, const model::Trajectory* current_plan,
                       double t0_s, const model::Vec3* z_extent_world_m, double max_lag_s);
constexpr double kStartLagStepS = 0.02;

}  // namespace mission
}  // namespace rattle
