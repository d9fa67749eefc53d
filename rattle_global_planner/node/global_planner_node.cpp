// rattle_global_planner_node: ROS wiring of the global planner (parameters, messages, timers); the
// replanning rules and the planner live in the ROS-free core (ReplanManager, GlobalPlanner).
// Single-threaded (ros::spin): plans run inside callbacks, so a live-tuned time budget
// (dynamic_reconfigure) applies from the next plan, never during one.
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstdio>

#include <boost/make_shared.hpp>
#include <rattle/GlobalPlannerConfig.h>
#include <yaml-cpp/yaml.h>
#include <memory>
#include <string>

#include <geometry_msgs/PoseStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/ros.h>
#include <std_srvs/Trigger.h>
#include <visualization_msgs/MarkerArray.h>
#include <rattle/EllipsoidObstacleArray.h>
#include <rattle/NodeStatus.h>
#include <rattle/ParameterEstimate.h>
#include <rattle/Trajectory.h>
#include <rattle/TubeStatus.h>

#include "rattle/global_planner/replan_manager.h"
#include "rattle/mission/glue.h"
#include "rattle/model/limits.h"
#include "rattle/model/scenario.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/names.h"
#include "rattle/msgs/live_tuning.h"
#include "rattle/msgs/node_support.h"
#include "rattle/msgs/trajectory_msg.h"

namespace rattle {
namespace global_planner {

namespace {
constexpr const char* kNodeName = "global_planner";
constexpr const char* kMarkers = names::kGlobalPlannerMarkers;

bool worldFrame(const std::string& frame, const std::string& world) { return frame.empty() || frame == world; }
}  // namespace

class GlobalPlannerNode {
 public:
  GlobalPlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : nh_(nh), status_(nh, kNodeName, rejects_), reconfigure_(pnh) {
    settings_file_ = msgs::requireStringParam(pnh, "settings");
    const std::string scenario_file = msgs::requireStringParam(pnh, "scenario");
    settings_ = msgs::loadOrDie<GlobalPlannerSettings>("global_planner", [&] {
      const model::ConfigNode root = model::ConfigNode::loadFile(settings_file_);
      settings_yaml_ = root.raw();
      plan_to_scenario_goal_ = root["replanning"].getBool("plan_to_scenario_goal");
      return GlobalPlannerSettings::fromConfig(root);
    });
    scenario_ = msgs::loadOrDie<model::Scenario>("global_planner", [&] { return model::Scenario::load(scenario_file); });
    // The scenario's hold; a test may shorten it.
    pnh.param("hold_before_plan", hold_before_plan_s_, scenario_.hold_before_plan_s);
    world_frame_ = scenario_.world.frame_id;
    attitude_ = scenario_.goal.pose.world_q_body;
    settings_.default_mass_kg = std::min(settings_.mass_max_kg, std::max(settings_.mass_min_kg, scenario_.prior.theta0(0)));
    // Primitives until the tube reports its executable limit: the fraction of the tube's
    // untightened world box for the robot's body limits (docs/limits.md).
    const double f_default = msgs::loadOrDie<double>("global_planner", [&] {
      return model::primitiveForceMagnitude(model::inscribedWorldForceBox(scenario_.robot.planning_force_max),
                                            settings_.default_mass_kg, 0.0, 0.0, settings_.primitive_force_fraction);
    });
    settings_.setPrimitiveForce(f_default);
    ROS_INFO("global_planner: %s", settings_.describe().c_str());

    manager_ = std::make_unique<ReplanManager>(settings_, scenario_.world);
    timer_ = model::LoopTimer(settings_.time_budget_s);
    msgs::applyTimingProfile(pnh, kNodeName, &timer_);

    plan_pub_ = nh.advertise<rattle::Trajectory>(names::kGlobalPlan, 1, true);
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>(kMarkers, 1, true);
    goal_sub_ = nh.subscribe(names::kGoal, 5, &GlobalPlannerNode::onGoal, this);
    obstacles_sub_ = nh.subscribe(names::kObstacles, 5, &GlobalPlannerNode::onObstacles, this);
    insert_sub_ = nh.subscribe(names::kObstacleInsert, 5, &GlobalPlannerNode::onInsert, this);
    estimate_sub_ = nh.subscribe(names::kEstimate, 5, &GlobalPlannerNode::onEstimate, this);
    tube_sub_ = nh.subscribe(names::kTubeStatus, 2, &GlobalPlannerNode::onTubeStatus, this);
    const char* state_topic = settings_.state_source == "nav_state" ? names::kNavState : names::kGroundTruth;
    state_sub_ = nh.subscribe(state_topic, 20, &GlobalPlannerNode::onState, this);
    replan_srv_ = nh.advertiseService(names::kReplan, &GlobalPlannerNode::onReplan, this);
    tick_ = nh.createTimer(ros::Duration(1.0 / settings_.status_rate_hz), &GlobalPlannerNode::onTick, this);
    // The current plan again every ~republish_period s (0: never): one lost message on a lossy link
    // must not leave the consumers without a plan; they skip a plan id and stamp they already have.
    pnh.param("republish_period", republish_period_s_, 2.0);
    if (!(republish_period_s_ >= 0.0) || !std::isfinite(republish_period_s_)) {
      ROS_FATAL("global_planner: cannot start: ~republish_period must be >= 0 s (got %g)", republish_period_s_);
      ros::shutdown();
      std::exit(2);
    }
    if (republish_period_s_ > 0.0) {
      republish_ = nh.createTimer(ros::Duration(republish_period_s_), [this](const ros::TimerEvent&) {
        if (last_plan_) plan_pub_.publish(*last_plan_);
      });
    }
    setStatus(rattle::NodeStatus::OK, "waiting", "no goal yet");
    {
      // Live tuning from the settings file's values (not the .cfg defaults).
      rattle::GlobalPlannerConfig initial;
      initial.time_budget = manager_->timeBudget();
      reconfigure_.start(initial, [this](rattle::GlobalPlannerConfig& c) { onReconfigure(c); });
    }
  }

 private:
  // Live tuning: validated by the settings loader on the file with the new value (the same checks);
  // a refused value is logged and counted as a rejected input, and the old one stays.
  void onReconfigure(rattle::GlobalPlannerConfig& c) {
    YAML::Node y = YAML::Clone(settings_yaml_);
    y["planner"]["time_budget"] = c.time_budget;
    std::string why;
    try {
      const GlobalPlannerSettings s = GlobalPlannerSettings::fromConfig(model::ConfigNode(y, "live tuning of " + settings_file_));
      if (!manager_->setTimeBudget(s.time_budget_s, &why)) throw std::invalid_argument(why);
    } catch (const std::exception& e) {
      rejects_.reject("live tuning", std::string(e.what()) + "; the previous values stay");
      c.time_budget = manager_->timeBudget();
      publishStatus();
      return;
    }
    timer_.setDeadline(manager_->timeBudget());
    ROS_INFO("global_planner: live tuning: time budget %.3g s from the next plan", manager_->timeBudget());
    publishStatus();
  }

  void onGoal(const geometry_msgs::PoseStamped& m) {
    const Vec3 g = msgs::fromMsg(m.pose.position);
    if (!worldFrame(m.header.frame_id, world_frame_)) {
      return reject("goal", "frame '" + m.header.frame_id + "' is not the world frame '" + world_frame_ + "'");
    }
    if (!g.allFinite()) return reject("goal", "position not finite");
    const Eigen::Quaterniond q = msgs::fromMsg(m.pose.orientation);
    if (q.coeffs().allFinite() && q.norm() > 0.5) attitude_ = q.normalized();
    timer_.start();
    handle(manager_->setGoal(g, now()), "goal");
  }

  /// The first invalid obstacle of a set ("obstacle 'id': why"), or empty.
  static std::string invalidObstacle(const std::vector<model::Ellipsoid>& obs) {
    for (const model::Ellipsoid& e : obs) {
      if (!e.valid()) return "obstacle '" + e.id + "': " + e.invalidReason();
    }
    return "";
  }

  void onObstacles(const rattle::EllipsoidObstacleArray& m) {
    if (!worldFrame(m.header.frame_id, world_frame_)) return reject("obstacles", "not in the world frame");
    timer_.start();
    const std::vector<model::Ellipsoid> obs = msgs::fromMsg(m);
    const std::string bad = invalidObstacle(obs);
    if (!bad.empty()) return reject("obstacles", bad);
    handle(manager_->setObstacles(obs, now()), "obstacles");
  }

  void onInsert(const rattle::EllipsoidObstacleArray& m) {
    if (!worldFrame(m.header.frame_id, world_frame_)) return reject("obstacle insert", "not in the world frame");
    timer_.start();
    const std::vector<model::Ellipsoid> obs = msgs::fromMsg(m);
    const std::string bad = invalidObstacle(obs);
    if (!bad.empty()) return reject("obstacle insert", bad);
    handle(manager_->insertObstacles(obs, now()), "obstacle insert");
  }

  void onEstimate(const rattle::ParameterEstimate& m) {
    std::string why;
    if (!msgs::allFinite(m)) return reject("estimate", "not finite");
    if (!manager_->setMass(m.mass, &why)) reject("estimate", why);
  }

  // The tube's executable world force at its current estimate sets the next plans' primitives.
  void onTubeStatus(const rattle::TubeStatus& m) {
    const model::TubeReport tube = msgs::fromMsg(m);
    if (!tube.certified) return;  // no certified tube: keep the previous primitives
    const std::string problem = tube.problem();
    if (!problem.empty()) return reject("tube status", problem);
    const double f = model::primitiveForce(tube, settings_.primitive_force_fraction);
    std::string why;
    if (!manager_->setPrimitiveForce(f, &why)) return reject("tube status", why);
    if (!have_tube_status_) {
      have_tube_status_ = true;
      ROS_INFO("global_planner: primitives follow the tube's executable limit: %.4f N now", f);
    }
  }

  void onState(const nav_msgs::Odometry& m) {
    if (!msgs::allFinite(m)) return reject("state", "not finite");
    if (!worldFrame(m.header.frame_id, world_frame_)) return reject("state", "not in the world frame");
    if (!model::isUnitQuaternion(msgs::fromMsg(m.pose.pose.orientation))) {
      return reject("state", "orientation is not a unit quaternion");
    }
    const double stamp = m.header.stamp.isZero() ? now() : m.header.stamp.toSec();
    if (now() - stamp > settings_.state_timeout_s) return reject("state", "stale (older than state_timeout)");
    if (stamp - now() > settings_.state_timeout_s) return reject("state", "stamp in the future (by more than state_timeout)");
    const model::State x = msgs::fromOdometry(m);
    std::string why;
    if (!manager_->setRobotState(x.head<6>(), stamp, &why)) reject("state", why);
  }

  bool onReplan(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
    timer_.start();
    const ReplanEvent ev = manager_->requestReplan(now());
    handle(ev, "service");
    res.success = ev.kind == ReplanEvent::Kind::kNewPlan;
    res.message = std::string(toString(ev.kind)) + (ev.reason.empty() ? "" : ": " + ev.reason);
    return true;
  }

  void onTick(const ros::TimerEvent&) {
    timer_.start();
    if (!started_) {
      started_ = true;
      t_ref_ = now();
      // A respawned planner (same master): the hold counts from the first instance's start, so
      // mid-mission it plans at once from the current state; plan ids go on from the last one.
      double t_ref_before = 0.0;
      int id_before = 0;
      if (pnh_.getParam("checkpoint/t_ref", t_ref_before) && t_ref_before <= t_ref_) {
        t_ref_ = t_ref_before;
        pnh_.getParam("checkpoint/plan_id", id_before);
        plan_id_offset_ = static_cast<uint32_t>(std::max(0, id_before));
        ROS_WARN("global_planner: restarted at t = %.2f s (first start t = %.2f s): plans continue from id %u",
                 now(), t_ref_, plan_id_offset_);
      } else {
        pnh_.setParam("checkpoint/t_ref", t_ref_);
      }
    }
    if (plan_to_scenario_goal_ && !manager_->hasGoal() && now() - t_ref_ >= hold_before_plan_s_) {
      plan_to_scenario_goal_ = false;
      handle(manager_->setGoal(scenario_.goal.pose.position_world, now()), "scenario goal");
    } else if (manager_->pending()) {
      handle(manager_->tick(now()), "retry");
    }
    publishStatus();
  }

  void handle(const ReplanEvent& ev, const std::string& what) {
    switch (ev.kind) {
      case ReplanEvent::Kind::kNone:
        return;
      case ReplanEvent::Kind::kRejected:
        reject(what, ev.reason);
        return;
      case ReplanEvent::Kind::kPlanFailed:
        timer_.stop();  // since the callback took its inputs (timer_.start())
        ROS_WARN_THROTTLE(2.0, "global_planner: %s: no new plan: %s", what.c_str(), ev.reason.c_str());
        setStatus(manager_->hasPlan() ? rattle::NodeStatus::WARN : rattle::NodeStatus::ERROR, "plan failed",
                  ev.reason + (manager_->hasPlan() ? " (previous plan kept)" : ""));
        publishMarkers(ev.result);
        return;
      case ReplanEvent::Kind::kNewPlan:
        timer_.stop();  // since the callback took its inputs (timer_.start())
        publishPlan(ev.plan_start_s);
        publishMarkers(ev.result);
        ROS_INFO("global_planner: plan %u: %s", planId(), ev.reason.c_str());
        setStatus(rattle::NodeStatus::OK, "planned", ev.reason);
        return;
    }
  }

  void publishPlan(double start_s) {
    const Plan& p = manager_->plan();
    // The attitude held over the whole translational plan (the glue's conversion, as the runner's).
    const rattle::Trajectory t =
        msgs::toMsg(mission::fromGlobalPlan(p, start_s, attitude_), start_s, world_frame_, "global", planId());
    plan_pub_.publish(t);
    last_plan_ = boost::make_shared<rattle::Trajectory>(t);
    pnh_.setParam("checkpoint/plan_id", static_cast<int>(planId()));
  }

  void publishMarkers(const PlanResult& res) {
    visualization_msgs::MarkerArray arr;
    visualization_msgs::Marker tree;
    tree.header.frame_id = world_frame_;
    tree.header.stamp = ros::Time::now();
    tree.ns = "global_tree";
    tree.type = visualization_msgs::Marker::LINE_LIST;
    tree.action = visualization_msgs::Marker::ADD;
    tree.pose.orientation.w = 1.0;
    tree.scale.x = 0.003;
    tree.color.r = 1.0;
    tree.color.g = 0.85;
    tree.color.a = 0.5;
    const size_t n = std::min(res.tree.size(), static_cast<size_t>(settings_.max_tree_marker_edges));
    for (size_t i = 0; i < n; ++i) {
      tree.points.push_back(msgs::toPointMsg(res.tree[i].from_world));
      tree.points.push_back(msgs::toPointMsg(res.tree[i].to_world));
    }
    if (tree.points.empty()) tree.action = visualization_msgs::Marker::DELETE;
    arr.markers.push_back(tree);
    visualization_msgs::Marker plan = tree;
    plan.ns = "global_plan";
    plan.type = visualization_msgs::Marker::LINE_STRIP;
    plan.action = visualization_msgs::Marker::ADD;
    plan.points.clear();
    plan.scale.x = 0.01;
    plan.color.r = 1.0;
    plan.color.g = 0.0;
    plan.color.a = 1.0;
    if (manager_->hasPlan()) {
      const Plan fine = manager_->plan().resampled(0.5);
      for (const auto& r : fine.rows) plan.points.push_back(msgs::toPointMsg(r.r_world));
    }
    if (plan.points.size() < 2) plan.action = visualization_msgs::Marker::DELETE;
    arr.markers.push_back(plan);
    marker_pub_.publish(arr);
  }

  // A rejected input leaves the planner's own state as it is; the shared level mapping raises the
  // node's level while rejections are recent.
  void reject(const std::string& what, const std::string& why) {
    rejects_.reject(what, why);
    publishStatus();
  }

  void setStatus(uint8_t level, const std::string& status, const std::string& reason) {
    level_ = level;
    status_text_ = status;
    reason_ = reason;
    publishStatus();
  }

  void publishStatus() {
    if (manager_) {
      const PlanResult& r = manager_->lastResult();
      char buf[64];
      std::snprintf(buf, sizeof(buf), "%.3g", manager_->timeBudget());
      status_.setState({{"plans", std::to_string(planId())},
                        {"last plan status", toString(r.status)},
                        {"last plan reason", r.reason},
                        {"last solve time (ms)", std::to_string(1e3 * r.solve_time_s)},
                        {"tree nodes", std::to_string(r.tree_nodes)},
                        {"time budget (s)", buf},
                        {"mass for plans (kg)", std::to_string(manager_->mass())},
                        {"primitive force (N)", std::to_string(manager_->primitiveForce())}});
    }
    status_.publish(timer_, level_, status_text_, reason_);
  }

  double now() const { return ros::Time::now().toSec(); }

  ros::NodeHandle nh_;
  GlobalPlannerSettings settings_;
  model::Scenario scenario_;
  std::unique_ptr<ReplanManager> manager_;
  model::LoopTimer timer_;
  msgs::StatusPublisher status_;
  msgs::RejectCounter rejects_;
  msgs::LiveTuning<rattle::GlobalPlannerConfig> reconfigure_;  ///< spin thread
  std::string settings_file_;
  YAML::Node settings_yaml_;  ///< the settings file as parsed at start-up (live tuning patches a copy)
  ros::Publisher plan_pub_, marker_pub_;
  ros::Subscriber goal_sub_, obstacles_sub_, insert_sub_, estimate_sub_, state_sub_, tube_sub_;
  ros::ServiceServer replan_srv_;
  ros::Timer tick_, republish_;
  double republish_period_s_{2.0};
  rattle::Trajectory::ConstPtr last_plan_;  ///< the plan last published (republished)
  std::string world_frame_{"world"};
  Eigen::Quaterniond attitude_{Eigen::Quaterniond::Identity()};
  bool plan_to_scenario_goal_{true};
  bool have_tube_status_{false};
  double hold_before_plan_s_{0.0};
  bool started_{false};
  double t_ref_{0.0};
  uint32_t plan_id_offset_{0};  ///< plans of earlier instances of this node (respawn)
  ros::NodeHandle pnh_{"~"};
  uint32_t planId() const { return plan_id_offset_ + manager_->planId(); }
  uint8_t level_{rattle::NodeStatus::OK};
  std::string status_text_, reason_;
};

}  // namespace global_planner
}  // namespace rattle

int main(int argc, char** argv) {
  ros::init(argc, argv, "global_planner");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  rattle::global_planner::GlobalPlannerNode node(nh, pnh);
  ros::spin();
  return 0;
}
