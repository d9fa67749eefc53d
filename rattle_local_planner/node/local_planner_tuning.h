#pragma once
// The local planner node's own settings (the `node` block of config/local_planner.yaml) and its
// live tuning (dynamic_reconfigure, cfg/LocalPlanner.cfg): conversion between the reconfigure
// message and the settings, validated by the same loader as the file.
#include <string>

#include <rattle/LocalPlannerConfig.h>
#include <yaml-cpp/yaml.h>

#include "rattle/local_planner/settings.h"
#include "rattle/mission/replan.h"
#include "rattle/model/config.h"

namespace rattle {
namespace local_planner_node {

/// Timing of the node (ROS side): the `node` block of config/local_planner.yaml; its replanning
/// (period and start rule) is read by mission::ReplanSettings, as the in-process runner reads it.
struct NodeSettings {
  double replan_period_s{3.0};        ///< s of ROS time between periodic replans (0 < period <= N dt)
  mission::ReplanStart replan_start{mission::ReplanStart::kPlan};
  double replan_start_max_lag_s{1.0};  ///< s (mission::ReplanSettings::start_max_lag_s)
  double max_state_age_s{1.0};        ///< s; older odometry is stale and the plan is skipped
  double tube_status_timeout_s{1.0};  ///< s; an older tube status no longer limits the plan's force
  /// Reads root["node"]; `horizon_s`: the planner's N dt. Throws model::ConfigError naming the
  /// file and the field.
  static NodeSettings fromConfig(const model::ConfigNode& root, double horizon_s);
};

/// Both settings of the node, as loaded from the file and as tuned since.
struct TunedSettings {
  local_planner::LocalPlannerSettings planner;
  NodeSettings node;
};

/// Holds the parsed settings file; turns reconfigure requests into validated settings.
class Tuning {
 public:
  /// Loads `file` (the planner's and the node's settings) and applies the robot's limits and the
  /// scenario's weighting. Throws model::ConfigError naming the file and the field.
  /// `override_yaml` (may be empty): a YAML map merged over the file's before validation (maps
  /// merge, other values replace), e.g. "{solver: {max_iterations: 1}}" to inject a solver failure.
  Tuning(const std::string& file, const model::Scenario& scenario, const std::string& override_yaml = "");
  const TunedSettings& current() const { return current_; }
  /// The reconfigure message of the current settings.
  rattle::LocalPlannerConfig toConfig() const;
  /// Validates `c` by loading the file with its values in place of the file's (the same checks):
  /// on success the result becomes current() and is returned in *out; on failure *why says which
  /// field and current() is unchanged.
  bool apply(const rattle::LocalPlannerConfig& c, TunedSettings* out, std::string* why);

 private:
  std::string file_;
  YAML::Node root_;  ///< the file as parsed at start-up
  model::Scenario scenario_;
  TunedSettings current_;
};

}  // namespace local_planner_node
}  // namespace rattle
