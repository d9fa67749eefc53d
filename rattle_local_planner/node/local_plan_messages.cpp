#include "local_plan_messages.h"

#include <cstdio>

#include "rattle/model/scenario.h"

namespace rattle {
namespace local_planner_node {

rattle::LocalPlanInfo infoMsg(const local_planner::LocalPlan& plan, const local_planner::PlanRequest& req,
                              const rattle::Trajectory& out) {
  rattle::LocalPlanInfo info;
  info.header = out.header;
  info.plan_id = out.plan_id;
  info.source = out.source;
  info.status = toString(plan.status);
  info.message = plan.message;
  for (int i = 0; i < 4; ++i) {
    info.fisher_diag[i] = plan.fisher_diag(i);
    info.gamma[i] = plan.gamma(i);
    info.prior_variance[i] = req.covariance(i, i);
    info.predicted_variance[i] = plan.predicted_variance(i);
  }
  info.solve_time_ms = 1e3 * plan.solve_time_s;
  info.iterations = static_cast<uint32_t>(plan.iterations);
  info.kkt_error = plan.kkt_error;
  info.objective = plan.objective;
  info.warm_started = plan.warm_started;
  return info;
}

visualization_msgs::MarkerArray planMarkers(const rattle::Trajectory& t) {
  visualization_msgs::Marker line;
  line.header = t.header;
  line.header.stamp = ros::Time(0);
  line.ns = "local_plan";
  line.type = visualization_msgs::Marker::LINE_STRIP;
  line.action = visualization_msgs::Marker::ADD;
  line.pose.orientation.w = 1.0;
  line.scale.x = 0.008;
  const bool local = t.source == "local";
  line.color.r = local ? 0.1 : 1.0;
  line.color.g = local ? 0.9 : 0.5;
  line.color.b = 0.1;
  line.color.a = 1.0;
  visualization_msgs::Marker nodes = line;
  nodes.ns = "local_plan_nodes";
  nodes.type = visualization_msgs::Marker::SPHERE_LIST;
  nodes.scale.x = nodes.scale.y = nodes.scale.z = 0.02;
  for (const auto& p : t.points) {
    line.points.push_back(p.position);
    nodes.points.push_back(p.position);
  }
  visualization_msgs::MarkerArray arr;
  arr.markers.push_back(line);
  arr.markers.push_back(nodes);
  return arr;
}

std::vector<std::pair<std::string, std::string>> diagnosticValues(const local_planner::LocalPlan& plan,
                                                                   uint32_t plan_id, const std::string& why,
                                                                   model::InformationWeighting::Mode mode,
                                                                   double replan_period_s) {
  char gamma[128];
  std::snprintf(gamma, sizeof(gamma), "[%.3g, %.3g, %.3g, %.3g]", plan.gamma(0), plan.gamma(1), plan.gamma(2),
                plan.gamma(3));
  static const char* kTheta[4] = {"m", "Ixx", "Iyy", "Izz"};
  std::string off;
  for (int i = 0; i < 4; ++i) {
    if (plan.gamma(i) == 0.0) off += std::string(off.empty() ? "" : ", ") + kTheta[i];
  }
  return {{"last plan", std::to_string(plan_id) + " (" + why + ")"},
          {"solver status", toString(plan.status)},
          {"solver message", plan.message},
          {"iterations", std::to_string(plan.iterations)},
          {"solve time (ms)", std::to_string(1e3 * plan.solve_time_s)},
          {"Gamma", gamma},
          {"weights off", off.empty() ? "none" : off},
          {"weighting", model::toString(mode)},
          {"replan period (s)", std::to_string(replan_period_s)}};
}

}  // namespace local_planner_node
}  // namespace rattle
