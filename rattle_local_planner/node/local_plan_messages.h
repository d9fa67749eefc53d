#pragma once
// The local planner node's output messages built from a LocalPlan (its rows: mission::fromLocalPlan):
// its info message, its markers and its diagnostics. ROS message types, no ROS graph.
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include <rattle/LocalPlanInfo.h>
#include <rattle/Trajectory.h>
#include <visualization_msgs/MarkerArray.h>

#include "rattle/local_planner/local_planner.h"
#include "rattle/model/scenario.h"
#include "rattle/model/trajectory.h"

namespace rattle {
namespace local_planner_node {

/// The info message of `plan`, solved for `req`, published with the plan message `out`.
rattle::LocalPlanInfo infoMsg(const local_planner::LocalPlan& plan, const local_planner::PlanRequest& req,
                              const rattle::Trajectory& out);

/// The plan as a line strip (green: local plan, orange: global-segment fallback) with its nodes.
visualization_msgs::MarkerArray planMarkers(const rattle::Trajectory& t);

/// The node's own state for /diagnostics after plan `plan_id` (made for `why`): the solver's
/// status, iterations and time, Gamma, the weights off, the weighting mode, the replan period.
std::vector<std::pair<std::string, std::string>> diagnosticValues(const local_planner::LocalPlan& plan,
                                                                   uint32_t plan_id, const std::string& why,
                                                                   model::InformationWeighting::Mode mode,
                                                                   double replan_period_s);

}  // namespace local_planner_node
}  // namespace rattle
