// rattle_local_planner_node: wiring only. Parameters, subscriptions, threads; the inputs' checks
// and the solve's request are local_planner_inputs.h, the output messages local_plan_messages.h,
// the settings and live tuning local_planner_tuning.h; the planning itself is
// rattle::local_planner::LocalPlanner.
//
// Replanning (mission::ReplanSettings, the `node` block; the in-process runner reads the same):
// every node.replan_period (N dt by default; N dt / 4 overlaps the plans, each solve warm-started
// from the previous solution shifted to its t0) and at each new global plan; by node.replan_start, a plan
// starts at the published plan's state at t0 when the robot is inside the tube around it, so the
// tube MPC's reference continues without a jump.
//
// Threads: the ROS callbacks (odometry, estimate, obstacles, global plan, replan timer) run in the
// ros::spin() thread and only validate and store inputs under `mu_`, then post a replan request.
// One worker thread owns the planner: it takes a snapshot of the newest inputs under `mu_`, solves
// without holding it, and publishes the plan, its info, markers and the status. Requests posted
// while a solve is in flight coalesce into one re-plan right after it, with the inputs of that time.
// Live tuning (dynamic_reconfigure, spin thread) validates a change and leaves it under `mu_`; the
// worker takes it with the next snapshot (a new planner with the new settings), never mid-solve.
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <nav_msgs/Odometry.h>
#include <rattle/EllipsoidObstacleArray.h>
#include <rattle/LocalPlanInfo.h>
#include <rattle/ParameterEstimate.h>
#include <rattle/Trajectory.h>
#include <rattle/TubeStatus.h>
#include <ros/ros.h>
#include <string>
#include <thread>
#include <visualization_msgs/MarkerArray.h>

#include "rattle/estimator/settings.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/mission/glue.h"
#include "rattle/mission/replan.h"
#include "rattle/model/scenario.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/names.h"
#include "rattle/msgs/live_tuning.h"
#include "rattle/msgs/node_support.h"
#include "rattle/msgs/trajectory_msg.h"
#include "local_plan_messages.h"
#include "local_planner_inputs.h"
#include "local_planner_tuning.h"

namespace rattle {
namespace {

using local_planner::BudgetClock;
using local_planner::LocalPlan;
using local_planner::LocalPlanner;
using local_planner::LocalPlannerSettings;
using local_planner::PlanRequest;
using local_planner::ReferenceTrajectory;
using local_planner_node::GlobalPlan;
using local_planner_node::Snapshot;
using model::Vec3;

constexpr const char* kNodeName = "local_planner";
constexpr const char* kInfoTopic = names::kLocalPlanInfo;
constexpr const char* kWhyGlobalPlan = "new global plan";

class LocalPlannerNode {
 public:
  LocalPlannerNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : scenario_(msgs::loadOrDie<model::Scenario>(kNodeName, [&] {
          return model::Scenario::load(msgs::requireStringParam(pnh, "scenario"));
        })),
        // Force and torque limits come from the scenario's robot file (docs/limits.md); the
        // information weighting is the scenario's; the node's timing is the file's `node` block.
        tuning_(msgs::loadOrDie<local_planner_node::Tuning>(kNodeName, [&] {
          // ~settings_override (YAML map, optional) is merged over the file, e.g. to inject a solver failure.
          return local_planner_node::Tuning(msgs::requireStringParam(pnh, "config"), scenario_,
                                            pnh.param<std::string>("settings_override", ""));
        })),
        settings_(tuning_.current().planner),
        measurement_(msgs::loadOrDie<model::MeasurementModel>(kNodeName, [&] {
          // The estimator's own settings and scenario, as the estimator node applies them: the
          // plans' Fisher information uses the estimator's measurement model.
          estimator::EstimatorSettings es =
              estimator::EstimatorSettings::load(msgs::requireStringParam(pnh, "estimator_settings"));
          es.applyScenario(scenario_);
          return es.measurementModel();
        })),
        planner_(std::make_unique<LocalPlanner>(settings_, measurement_)),
        status_(nh, kNodeName, rejects_),
        reconfigure_(pnh) {
    const local_planner_node::NodeSettings& ns = tuning_.current().node;
    replan_period_s_ = ns.replan_period_s;
    replan_start_ = ns.replan_start;
    replan_start_max_lag_s_ = ns.replan_start_max_lag_s;
    max_state_age_s_ = ns.max_state_age_s;
    tube_status_timeout_s_ = ns.tube_status_timeout_s;
    timer_.setDeadline(ns.replan_period_s);
    msgs::applyTimingProfile(pnh, kNodeName, &timer_);  // the worker's LoopTimer holds each plan
    if (timer_.factor() > 1.0) planner_ = std::make_unique<LocalPlanner>(onEmulatedComputer(settings_), measurement_);
    world_ = scenario_.world;
    world_.robot_radius = scenario_.robot.collision_radius;
    world_frame_ = world_.frame_id;
    plan_pub_ = nh.advertise<rattle::Trajectory>(names::kLocalPlan, 2, true);
    info_pub_ = nh.advertise<rattle::LocalPlanInfo>(kInfoTopic, 2, true);
    marker_pub_ = nh.advertise<visualization_msgs::MarkerArray>(names::kLocalPlanMarkers, 2, true);
    status_.publish(timer_, rattle::NodeStatus::WARN, "waiting", "no global plan yet");
    // Live tuning from the settings file's values (not the .cfg defaults).
    reconfigure_.start(tuning_.toConfig(), [this](rattle::LocalPlannerConfig& c) { onReconfigure(c); });
    // A respawned planner (same master) numbers its plans on from the last instance's.
    int id_before = 0;
    if (pnh.getParam("checkpoint/plan_id", id_before) && id_before > 0) {
      plan_id_ = static_cast<uint32_t>(id_before);
      ROS_WARN("%s: restarted: plans continue from id %u", kNodeName, plan_id_);
    }
    checkpoint_nh_ = pnh;
    worker_ = std::thread(&LocalPlannerNode::workerLoop, this);
    global_sub_ = nh.subscribe(names::kGlobalPlan, 2, &LocalPlannerNode::onGlobalPlan, this);
    estimate_sub_ = nh.subscribe(names::kEstimate, 5, &LocalPlannerNode::onEstimate, this);
    odom_sub_ = nh.subscribe(names::kNavState, 20, &LocalPlannerNode::onOdom, this);
    obstacles_sub_ = nh.subscribe(names::kObstacles, 2, &LocalPlannerNode::onObstacles, this);
    tube_sub_ = nh.subscribe(names::kTubeStatus, 2, &LocalPlannerNode::onTubeStatus, this);
    replan_timer_ = nh.createTimer(ros::Duration(replan_period_s_.load()), [this](const ros::TimerEvent&) { request("period"); });
    ROS_INFO("%s: %s; replan every %.1f s from the %s (solves on a worker thread)", kNodeName,
             settings_.summary().c_str(), replan_period_s_.load(),
             replan_start_ == mission::ReplanStart::kPlan ? "plan's state inside the tube" : "estimate");
  }

  ~LocalPlannerNode() { stop(); }

  /// Stops the worker: a solve in flight is cancelled at its next iteration and not published;
  /// a slow-down wait is cut short. Idempotent.
  void stop() {
    {
      std::lock_guard<std::mutex> lk(mu_);
      stop_ = true;
      planner_->cancel();  // under mu_: the worker replaces planner_ only under mu_
    }
    cv_.notify_all();
    if (worker_.joinable()) worker_.join();
  }

 private:
  // ---- callbacks (spin thread): validate, store under mu_, never wait for the solver ----

  void onOdom(const nav_msgs::Odometry& m) {
    std::lock_guard<std::mutex> lk(mu_);
    std::string why = local_planner_node::checkOdometry(m, world_.frame_id);
    if (!why.empty()) return rejects_.reject("odometry", why);
    if (!msgs::stampPlausible(m.header.stamp, ros::Time::now(), max_state_age_s_, max_state_age_s_, &why)) {
      return rejects_.reject("odometry", why);
    }
    state_ = msgs::fromOdometry(m);
    state_stamp_ = m.header.stamp;
    have_state_ = true;
  }

  void onEstimate(const rattle::ParameterEstimate& m) {
    std::lock_guard<std::mutex> lk(mu_);
    const std::string why = local_planner_node::checkEstimate(m, &theta_, &covariance_);
    if (!why.empty()) return rejects_.reject("estimate", why);
    if (!have_estimate_) first_estimate_stamp_ = m.header.stamp;
    have_estimate_ = true;
  }

  // What the tube can execute now (its nominal input box F_max - h_Z(K) per world axis) and its
  // position extents Z (the plan keeps them as extra margin: the robust world of the glue).
  void onTubeStatus(const rattle::TubeStatus& m) {
    const model::TubeReport tube = msgs::fromMsg(m);
    if (!tube.certified) return;  // no certified tube: the last usable limit ages out
    const std::string problem = tube.problem();
    std::lock_guard<std::mutex> lk(mu_);
    if (!problem.empty()) return rejects_.reject("tube status", problem);
    tube_force_max_world_ = tube.executable_force_world_N;
    tube_extent_world_ = tube.z_extent_world_m;
    tube_stamp_ = m.header.stamp.isZero() ? ros::Time::now() : m.header.stamp;
    have_tube_ = true;
  }

  void onObstacles(const rattle::EllipsoidObstacleArray& m) {
    std::lock_guard<std::mutex> lk(mu_);
    const std::string why = local_planner_node::checkObstacles(m, world_.frame_id, &world_.obstacles);
    if (!why.empty()) return rejects_.reject("obstacles", why);
  }

  void onGlobalPlan(const rattle::Trajectory& m) {
    {
      // The planner republishes its current plan (a lossy link may drop one): nothing new.
      std::lock_guard<std::mutex> lk(mu_);
      if (global_ && global_->msg.plan_id == m.plan_id && global_->msg.header.stamp == m.header.stamp) return;
    }
    // Parsed outside the lock (the frame is fixed after construction), stored under it.
    auto g = std::make_shared<GlobalPlan>();
    const std::string why = local_planner_node::checkGlobalPlan(m, world_frame_, ros::Time::now().toSec(), g.get());
    if (!why.empty()) return rejects_.reject("global plan", why);
    {
      std::lock_guard<std::mutex> lk(mu_);
      global_ = std::move(g);
    }
    request(kWhyGlobalPlan);
  }

  // Live tuning (spin thread): validated by the settings loader; applied by the worker at its next
  // snapshot. A refused change is logged, counted as a rejected input, and the old values stay.
  void onReconfigure(rattle::LocalPlannerConfig& c) {
    local_planner_node::TunedSettings t;
    std::string why;
    if (!tuning_.apply(c, &t, &why)) {
      rejects_.reject("live tuning", why + "; the previous values stay");
      c = tuning_.toConfig();
      return;
    }
    if (t.node.replan_period_s != replan_period_s_) {
      replan_period_s_ = t.node.replan_period_s;
      replan_timer_.setPeriod(ros::Duration(t.node.replan_period_s));
    }
    ROS_INFO("%s: live tuning: %s, replan every %.1f s (from the next plan)", kNodeName, t.planner.summary().c_str(),
             t.node.replan_period_s);
    std::lock_guard<std::mutex> lk(mu_);
    tuned_ = std::make_unique<local_planner_node::TunedSettings>(std::move(t));
  }

  /// Posts a replan request. A request posted during a solve is served right after it; several
  /// coalesce into one (a new global plan keeps its reason in the log).
  void request(const char* why) {
    {
      std::lock_guard<std::mutex> lk(mu_);
      if (!pending_ || pending_why_ != kWhyGlobalPlan) pending_why_ = why;
      pending_ = true;
    }
    cv_.notify_all();
  }

  // ---- worker thread: owns planner_, timer_, status_ and plan_id_ ----

  void workerLoop() {
    std::unique_lock<std::mutex> lk(mu_);
    while (true) {
      cv_.wait(lk, [this] { return stop_ || pending_; });
      if (stop_) return;
      pending_ = false;
      Snapshot snap;
      snap.why = pending_why_;
      const std::string wait_reason = takeSnapshot(&snap);
      if (!wait_reason.empty()) {
        if (wait_reason != "-") {
          lk.unlock();
          status_.publish(timer_, rattle::NodeStatus::WARN, "waiting", wait_reason);
          lk.lock();
          // With a global plan but another input missing (e.g. just respawned, before its first
          // odometry or estimate): try again shortly, not only at the next period.
          if (global_ && !cv_.wait_for(lk, std::chrono::milliseconds(500), [this] { return stop_ || pending_; })) {
            pending_ = true;
          }
        }
        continue;
      }
      if (tuned_) {  // live tuning: a new planner with the new settings from this plan on
        try {
          planner_ = std::make_unique<LocalPlanner>(onEmulatedComputer(tuned_->planner), measurement_);
          settings_ = tuned_->planner;
          timer_.setDeadline(tuned_->node.replan_period_s);
        } catch (const std::exception& e) {
          rejects_.reject("live tuning", std::string("planner refused the settings: ") + e.what());
        }
        tuned_.reset();
      }
      planner_->resetCancel();  // under mu_: a stop() from now on (it sets stop_ under mu_) cancels this solve
      lk.unlock();
      status_.publish(timer_, last_level_, "solving", snap.why);
      timer_.start();
      const ReferenceTrajectory ref = local_planner_node::solveReference(*snap.global, snap.x0);
      const PlanRequest req = local_planner_node::planRequest(snap, &ref);
      LocalPlan plan;
      try {
        plan = planner_->plan(req);
      } catch (const std::exception& e) {  // never expected; the fallback below keeps the robot on the global plan
        plan = LocalPlan();
        plan.status = local_planner::PlanStatus::kFailedNoFeasible;
        plan.message = std::string("planner exception: ") + e.what();
      }
      // Timing profile: the plan leaves when factor x its compute time has passed in ROS time.
      const double compute_s = timer_.stop();
      lk.lock();
      if (stop_ || !ros::ok()) return;  // shutting down: drop the result
      lk.unlock();
      publish(plan, ref, req, *snap.global);
      const bool ok = local_planner::hasPlan(plan.status);
      if (!ok) {
        ROS_WARN("%s: plan (%s) failed: %s (%s); publishing the global plan segment as fallback", kNodeName,
                 snap.why.c_str(), toString(plan.status), plan.message.c_str());
      } else {
        ROS_INFO("%s: plan (%s, from the %s) %s in %.0f ms, %d iterations, diag F = [%.3g %.3g %.3g %.3g], world "
                 "force <= [%.4f %.4f %.4f] N (%s)", kNodeName, snap.why.c_str(), snap.from_plan ? "plan" : "estimate",
                 toString(plan.status), 1e3 * compute_s,
                 plan.iterations, plan.fisher_diag(0), plan.fisher_diag(1), plan.fisher_diag(2), plan.fisher_diag(3),
                 plan.force_max_world(0), plan.force_max_world(1), plan.force_max_world(2),
                 snap.force_max_world ? "tube status" : "no tube status: robot default");
      }
      last_level_ = ok ? rattle::NodeStatus::OK : rattle::NodeStatus::WARN;
      status_.setState(local_planner_node::diagnosticValues(plan, plan_id_, snap.why, settings_.weighting.mode,
                                                         replan_period_s_.load()));
      status_.publish(timer_, last_level_, ok ? "planning" : "fallback", ok ? "" : toString(plan.status));
      lk.lock();
    }
  }

  /// Timing profile: the solver's budget is the emulated computer's, so here it lasts budget / factor
  /// (a solve cut at its budget on the robot is cut here too, and held for at most the budget),
  /// counted on the clock the hold is: the thread's CPU time, so a busy host costs no iterations.
  LocalPlannerSettings onEmulatedComputer(LocalPlannerSettings s) const {
    s.wall_time_budget_s /= timer_.factor();
    if (timer_.measuresThreadCpu()) s.budget_clock = BudgetClock::kThreadCpu;
    return s;
  }

  /// Copies the newest inputs into *s (mu_ held). Returns "" when a solve can start, "-" when
  /// there is no global plan yet (nothing to report), else why the node waits.
  std::string takeSnapshot(Snapshot* s) {
    if (!global_) return "-";
    if (!have_state_ || !have_estimate_) return have_state_ ? "no estimate yet" : "no state yet";
    const double age = (ros::Time::now() - state_stamp_).toSec();
    if (age > max_state_age_s_) {
      rejects_.reject("state", "stale odometry (" + std::to_string(age) + " s old), plan skipped");
      return "stale state";
    }
    s->global = global_;
    s->stamp = state_stamp_;
    s->motion_tracked_s = std::max(0.0, (state_stamp_ - first_estimate_stamp_).toSec());
    s->theta = theta_;
    s->covariance = covariance_;
    s->world = world_;
    s->tube_extent_world = tube_extent_world_;
    s->force_max_world.reset();
    const bool tube_fresh = have_tube_ && (ros::Time::now() - tube_stamp_).toSec() <= tube_status_timeout_s_;
    if (tube_fresh) s->force_max_world = tube_force_max_world_;
    // From the plan the tube MPC tracks (the last one published) when the robot is inside its tube.
    const mission::StartState start =
        mission::replanStart(replan_start_, state_, current_plan_.empty() ? nullptr : &current_plan_,
                             state_stamp_.toSec(), tube_fresh ? &tube_extent_world_ : nullptr,
                             replan_start_max_lag_s_);
    s->x0 = start.x0;
    s->from_plan = start.from_plan;
    return "";
  }

  void publish(const LocalPlan& plan, const ReferenceTrajectory& ref, const PlanRequest& req, const GlobalPlan& global) {
    const bool ok = local_planner::hasPlan(plan.status);
    // A local plan starts at its request time; the fallback starts now (the solve may have taken its budget).
    const double stamp_s = ok ? req.t0_s : ros::Time::now().toSec();
    // The fallback: the global plan's segment from its point nearest to the robot (glue), with its own inputs.
    const model::Trajectory rows =
        ok ? mission::fromLocalPlan(plan)
           : mission::fallbackSegment(global.trajectory, req.x0.segment<3>(model::kPos), stamp_s,
                                      settings_.horizon_steps, settings_.dt_s);
    {
      std::lock_guard<std::mutex> lk(mu_);
      current_plan_ = rows;  // the next replan may start from it (takeSnapshot)
    }
    rattle::Trajectory out = msgs::toMsg(rows, stamp_s, req.world.frame_id, ok ? "local" : "fallback", ++plan_id_);
    plan_pub_.publish(out);
    checkpoint_nh_.setParam("checkpoint/plan_id", static_cast<int>(plan_id_));
    marker_pub_.publish(local_planner_node::planMarkers(out));
    info_pub_.publish(local_planner_node::infoMsg(plan, req, out));
  }

  // Fixed after construction (in this order: the initialisers use the earlier members), except
  // what live tuning changes: replan_period_s_ (spin thread) and settings_ (worker, under mu_).
  model::Scenario scenario_;
  local_planner_node::Tuning tuning_;  ///< spin thread (reconfigure callback) after construction
  LocalPlannerSettings settings_;
  model::MeasurementModel measurement_;
  double tube_status_timeout_s_{1.0};
  std::atomic<double> replan_period_s_{12.0};  // the file's value from the constructor on
  mission::ReplanStart replan_start_{mission::ReplanStart::kPlan};  ///< not live-tunable
  double replan_start_max_lag_s_{1.0};                              ///< not live-tunable
  double max_state_age_s_{1.0};
  std::string world_frame_;
  ros::Publisher plan_pub_, info_pub_, marker_pub_;
  ros::Subscriber global_sub_, estimate_sub_, odom_sub_, obstacles_sub_, tube_sub_;
  ros::Timer replan_timer_;

  // Worker thread only (and the constructor, before the worker starts); replaced under mu_.
  std::unique_ptr<LocalPlanner> planner_;
  msgs::StatusPublisher status_;
  msgs::LiveTuning<rattle::LocalPlannerConfig> reconfigure_;  ///< spin thread
  model::LoopTimer timer_;
  uint8_t last_level_{rattle::NodeStatus::OK};
  uint32_t plan_id_{0};
  ros::NodeHandle checkpoint_nh_;  ///< ~checkpoint/plan_id on the parameter server (respawn)

  // Shared: guarded by mu_.
  std::mutex mu_;
  std::condition_variable cv_;
  bool stop_{false};
  bool pending_{false};
  std::string pending_why_;
  msgs::RejectCounter rejects_;  ///< thread-safe itself
  std::unique_ptr<local_planner_node::TunedSettings> tuned_;  ///< validated live tuning for the next plan
  model::World world_;
  model::Vec3 tube_extent_world_{model::Vec3::Zero()};
  model::State state_{model::State::Zero()};
  ros::Time state_stamp_;
  bool have_state_{false};
  model::Theta theta_{model::Theta::Zero()};
  model::Mat4 covariance_{model::Mat4::Identity()};
  bool have_estimate_{false};
  ros::Time first_estimate_stamp_;  ///< stamp of the first estimate: the estimator tracks the motion since about then
  Vec3 tube_force_max_world_{Vec3::Zero()};
  ros::Time tube_stamp_;
  bool have_tube_{false};
  std::shared_ptr<const GlobalPlan> global_;
  model::Trajectory current_plan_;  ///< the last plan published (rows with absolute times)

  std::thread worker_;  // last: started in the constructor body, joined by stop()
};

}  // namespace
}  // namespace rattle

int main(int argc, char** argv) {
  ros::init(argc, argv, "rattle_local_planner");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  rattle::LocalPlannerNode node(nh, pnh);
  ros::spin();  // returns on Ctrl-C / ros::shutdown()
  node.stop();  // cancels a solve in flight (it stops at its next iteration); its result is dropped
  return 0;
}
