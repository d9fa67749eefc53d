// rattle_tube_mpc_node: runs the tube MPC at 1/dt, holds and publishes the wrench at the GNC rate.
// Wiring only: parameters, messages, timers, then calls into rattle::tube_mpc.
// Single-threaded (ros::spin). Live tuning (dynamic_reconfigure) of the MPC's and the LQR's weights
// and the attitude gains is validated at once and applied at the start of the next MPC step (a new
// tube for the new K, from the last estimate), never during one.
#include <geometry_msgs/WrenchStamped.h>
#include <rattle/TubeMpcConfig.h>
#include <yaml-cpp/yaml.h>
#include <nav_msgs/Odometry.h>
#include <rattle/ParameterEstimate.h>
#include <rattle/Trajectory.h>
#include <rattle/TubeStatus.h>
#include <ros/ros.h>
#include <visualization_msgs/MarkerArray.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>

#include "rattle/mission/glue.h"
#include "rattle/model/rigid_body.h"
#include "rattle/model/scenario.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/names.h"
#include "rattle/msgs/live_tuning.h"
#include "rattle/msgs/node_support.h"
#include "rattle/msgs/trajectory_msg.h"
#include "rattle/tube_mpc/attitude_control.h"
#include "rattle/tube_mpc/plan.h"
#include "rattle/tube_mpc/tube_mpc.h"
#include "tube_mpc_conversions.h"

namespace rattle {
namespace {

using model::Vec3;
namespace tmpc = tube_mpc;

class TubeMpcNode {
 public:
  TubeMpcNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : nh_(nh), node_status_(nh, "tube_mpc", rejects_), reconfigure_(pnh) {
    settings_file_ = msgs::requireStringParam(pnh, "settings");
    const std::string scenario_file = msgs::requireStringParam(pnh, "scenario");
    scenario_ =
        msgs::loadOrDie<model::Scenario>("rattle_tube_mpc_node", [&] { return model::Scenario::load(scenario_file); });
    // The robot's limits (and the check of the torque cap against them) as the in-process runner applies them.
    settings_ = msgs::loadOrDie<tmpc::TubeMpcSettings>("rattle_tube_mpc_node", [&] {
      const model::ConfigNode root = model::ConfigNode::loadFile(settings_file_);
      settings_yaml_ = root.raw();
      tmpc::TubeMpcSettings s = tmpc::TubeMpcSettings::fromConfig(root);
      s.applyScenario(scenario_);
      return s;
    });
    world_frame_ = scenario_.world.frame_id;
    limits_.force_max_body = scenario_.robot.planning_force_max;
    limits_.torque_max_body = scenario_.robot.planning_torque_max;
    attitude_gains_ = tmpc::attitudeGains(settings_);
    inertia_diag_hat_ = scenario_.prior.theta0.tail<3>();  // until the estimator speaks
    mpc_ = std::make_unique<tmpc::TubeMpc>(settings_, tmpc::worldForceLimit(settings_, limits_.force_max_body));
    timer_.setDeadline(settings_.dt_s);
    msgs::applyTimingProfile(pnh, "tube_mpc", &timer_);
    selector_.setHold(scenario_.start.position_world, scenario_.start.world_q_body);

    // Until the estimator speaks, the tube is built from the scenario's prior.
    mass_hat_ = scenario_.prior.theta0(0);
    mass_variance_ = scenario_.prior.variance0(0);
    mpc_->offerEstimate(ros::Time::now().toSec(), mass_hat_, mass_variance_);
    reportTubeUpdate();

    wrench_pub_ = nh_.advertise<geometry_msgs::WrenchStamped>(names::kWrenchCmd, 10);
    tube_pub_ = nh_.advertise<rattle::TubeStatus>(names::kTubeStatus, 10);
    nominal_pub_ = nh_.advertise<rattle::Trajectory>(names::kTubeNominal, 5);
    marker_pub_ = nh_.advertise<visualization_msgs::MarkerArray>(names::kTubeMarkers, 5);
    odom_sub_ = nh_.subscribe(names::kNavState, 20, &TubeMpcNode::onOdom, this, ros::TransportHints().tcpNoDelay());
    estimate_sub_ = nh_.subscribe(names::kEstimate, 5, &TubeMpcNode::onEstimate, this);
    local_sub_ = nh_.subscribe(names::kLocalPlan, 2, &TubeMpcNode::onLocalPlan, this);
    if (settings_.plan_fallback_to_global) {
      global_sub_ = nh_.subscribe(names::kGlobalPlan, 2, &TubeMpcNode::onGlobalPlan, this);
    }
    mpc_timer_ = nh_.createTimer(ros::Duration(settings_.dt_s), &TubeMpcNode::onMpcTimer, this);
    wrench_timer_ = nh_.createTimer(ros::Duration(1.0 / settings_.wrench_rate_hz), &TubeMpcNode::onWrenchTimer, this);
    ROS_INFO("rattle_tube_mpc_node: %s", settings_.summary().c_str());
    // Live tuning from the settings file's values (not the .cfg defaults).
    reconfigure_.start(toConfig(settings_), [this](rattle::TubeMpcConfig& c) { onReconfigure(c); });
  }

 private:
  static rattle::TubeMpcConfig toConfig(const tmpc::TubeMpcSettings& s) {
    rattle::TubeMpcConfig c;
    c.q_position = s.q_position;
    c.q_velocity = s.q_velocity;
    c.r_force = s.r_force;
    c.p_position = s.p_position;
    c.p_velocity = s.p_velocity;
    c.lqr_q_position = s.lqr_q_position;
    c.lqr_q_velocity = s.lqr_q_velocity;
    c.lqr_r_force = s.lqr_r_force;
    c.attitude_natural_frequency = s.attitude_natural_frequency_radps;
    c.attitude_damping_ratio = s.attitude_damping_ratio;
    c.torque_norm_max = s.torque_norm_max_Nm;
    return c;
  }

  // Validated by the settings loader on the file with the new values in place (the same checks);
  // a refused change is logged and counted as a rejected input, and the old values stay.
  void onReconfigure(rattle::TubeMpcConfig& c) {
    YAML::Node y = YAML::Clone(settings_yaml_);
    y["nominal_weights"]["position"] = c.q_position;
    y["nominal_weights"]["velocity"] = c.q_velocity;
    y["nominal_weights"]["force"] = c.r_force;
    y["nominal_weights"]["terminal_position"] = c.p_position;
    y["nominal_weights"]["terminal_velocity"] = c.p_velocity;
    y["ancillary_lqr"]["position"] = c.lqr_q_position;
    y["ancillary_lqr"]["velocity"] = c.lqr_q_velocity;
    y["ancillary_lqr"]["force"] = c.lqr_r_force;
    y["attitude_control"]["natural_frequency"] = c.attitude_natural_frequency;
    y["attitude_control"]["damping_ratio"] = c.attitude_damping_ratio;
    y["attitude_control"]["torque_norm_max"] = c.torque_norm_max;
    try {
      auto s = std::make_unique<tmpc::TubeMpcSettings>(
          tmpc::TubeMpcSettings::fromConfig(model::ConfigNode(y, "live tuning of " + settings_file_)));
      s->applyScenario(scenario_);
      tuned_ = std::move(s);
    } catch (const std::exception& e) {
      rejects_.reject("live tuning", std::string(e.what()) + "; the previous values stay");
      c = toConfig(tuned_ ? *tuned_ : settings_);
      return;
    }
    ROS_INFO("rattle_tube_mpc_node: live tuning: %s (from the next step)", tuned_->summary().c_str());
  }

  /// Start of an MPC step: a validated live-tuned change replaces the controller (a new tube for
  /// the new K from the last estimate) and the attitude gains.
  void applyTuning() {
    if (!tuned_) return;
    try {
      auto mpc = std::make_unique<tmpc::TubeMpc>(*tuned_, tmpc::worldForceLimit(*tuned_, limits_.force_max_body));
      mpc->offerEstimate(ros::Time::now().toSec(), mass_hat_, mass_variance_);
      mpc_ = std::move(mpc);
      settings_ = *tuned_;
      attitude_gains_ = tmpc::attitudeGains(settings_);
      reportTubeUpdate();
    } catch (const std::exception& e) {
      rejects_.reject("live tuning", std::string("controller refused the settings: ") + e.what());
    }
    tuned_.reset();
  }

  void onOdom(const nav_msgs::Odometry& m) {
    if (!msgs::allFinite(m)) return invalidOdom("non-finite value");
    if (!m.header.frame_id.empty() && m.header.frame_id != world_frame_) {
      return invalidOdom("frame '" + m.header.frame_id + "', expected '" + world_frame_ + "'");
    }
    const Eigen::Quaterniond q = msgs::fromMsg(m.pose.pose.orientation);
    if (!model::isUnitQuaternion(q)) return invalidOdom("quaternion norm " + std::to_string(q.norm()));
    std::string why;
    if (!msgs::stampPlausible(m.header.stamp, ros::Time::now(), settings_.odom_timeout_s, settings_.odom_timeout_s,
                              &why)) {
      // Stale or from the future: not the robot's state now (the last good one ages out as usual).
      return rejects_.reject("odometry", why);
    }
    x_ = msgs::fromOdometry(m);
    odom_stamp_ = m.header.stamp.isZero() ? ros::Time::now() : m.header.stamp;
    odom_invalid_ = false;
    if (!have_odom_) {
      selector_.setHold(x_.head<3>(), model::quatFromState(x_));  // hold where the robot first was
      have_odom_ = true;
    }
  }

  void invalidOdom(const std::string& why) {
    rejects_.reject("odometry", why);
    odom_invalid_ = true;
    odom_reason_ = why;
  }

  void onEstimate(const rattle::ParameterEstimate& m) {
    if (!msgs::allFinite(m)) return rejects_.reject("estimate", "non-finite value");
    if (!(m.mass > 0.0)) return rejects_.reject("estimate", "non-positive mass");
    if (m.covariance[0] < 0.0) return rejects_.reject("estimate", "negative mass variance");
    mass_hat_ = m.mass;
    mass_variance_ = m.covariance[0];
    mpc_->offerEstimate(ros::Time::now().toSec(), m.mass, m.covariance[0]);
    reportTubeUpdate();
    const Vec3 inertia(m.inertia[0], m.inertia[1], m.inertia[2]);
    if ((inertia.array() > 0.0).all()) {
      inertia_diag_hat_ = inertia;
    } else {
      rejects_.reject("estimate", "non-positive inertia (attitude control keeps the previous one)");
    }
  }

  void onLocalPlan(const rattle::Trajectory& m) { onPlan(m, true, "local plan"); }
  void onGlobalPlan(const rattle::Trajectory& m) { onPlan(m, false, "global plan"); }

  void onPlan(const rattle::Trajectory& m, bool local, const char* what) {
    // A plan received again (republished, or a relay's repeat) changes nothing.
    std::pair<uint32_t, ros::Time>& last = local ? last_local_ : last_global_;
    if (!last.second.isZero() && last.first == m.plan_id && last.second == m.header.stamp) return;
    tmpc::Plan p;
    const double t_now = ros::Time::now().toSec();
    const Eigen::Quaterniond q_default = selector_.select(t_now).hold.q_world_body;
    const std::string why = msgs::readCurrentPlan(m, world_frame_, t_now, q_default, &p);
    if (!why.empty()) return rejects_.reject(what, why);
    // Just (re)started: the latched local plan is the newest reference the robot was flying; the
    // latched global plan delivered with it must not replace it (it would pull the robot back onto
    // the global path). Later a new global plan (a replan) takes over as designed.
    const bool starting = (ros::WallTime::now() - started_).toSec() < kStartupS;
    if (!local && starting && !last_local_.second.isZero()) {
      ROS_INFO("rattle_tube_mpc_node: started: keeps tracking the latched local plan %u, not global plan %u",
               last_local_.first, m.plan_id);
      last = {m.plan_id, m.header.stamp};
      return;
    }
    last = {m.plan_id, m.header.stamp};
    std::string unused;
    if (local && settings_.plan_alignment_max_delay_s > 0.0 && odomUsable(ros::Time::now(), &unused)) {
      // The plan left from the robot's state at its start; it arrives a solve time plus the link
      // latency later. Placed in time where it matches the robot now (a robot that held meanwhile
      // starts it now instead of chasing a reference that left without it).
      const double d = tmpc::alignmentDelay(p, t_now, stateNow(ros::Time::now()), settings_.plan_alignment_max_delay_s,
                                            settings_.plan_alignment_velocity_weight_s, 0.02);
      if (d > 0.0) {
        tmpc::delayPlan(&p, d);
        ++plans_delayed_;
        ROS_INFO("rattle_tube_mpc_node: local plan %u (%.2f s old on arrival) delayed by %.2f s to the robot's state",
                 m.plan_id, t_now - m.header.stamp.toSec(), d);
      }
    }
    if (local) {
      selector_.setLocalPlan(std::move(p));
    } else {
      selector_.setGlobalPlan(std::move(p));
    }
  }

  void reportTubeUpdate() {
    if (mpc_->lastUpdateStatus() != tmpc::TubeUpdateStatus::kOk) {
      ROS_WARN_THROTTLE(5.0, "rattle_tube_mpc_node: tube update: %s: %s", tmpc::toString(mpc_->lastUpdateStatus()),
                        mpc_->lastUpdateReason().c_str());
    }
  }

  bool odomUsable(const ros::Time& now, std::string* why) const {
    if (!have_odom_) return (*why = "no odometry yet"), false;
    if (odom_invalid_) return (*why = "invalid odometry: " + odom_reason_), false;
    const double age = (now - odom_stamp_).toSec();
    if (age > settings_.odom_timeout_s) return (*why = "stale odometry (" + std::to_string(age) + " s)"), false;
    return true;
  }

  /// The translational state at `now`: the odometry is `age` old (transport; a late or lost message
  /// on a lossy link), so it is predicted to now with the force last commanded (double integrator
  /// at the mass estimate), so that a delay does not act as a lag inside the loop.
  model::TransState stateNow(const ros::Time& now) const {
    model::TransState xt;
    xt << x_.head<3>(), x_.segment<3>(model::kVel);
    const double age = std::min(std::max(0.0, (now - odom_stamp_).toSec()), settings_.odom_timeout_s);
    if (age > 0.0 && mass_hat_ > 0.0) {
      const Vec3 a = force_world_ / mass_hat_;
      xt.head<3>() += xt.tail<3>() * age + 0.5 * a * age * age;
      xt.tail<3>() += a * age;
    }
    return xt;
  }

  void onMpcTimer(const ros::TimerEvent&) {
    applyTuning();
    timer_.start();
    const ros::Time now = ros::Time::now();
    const double t = now.toSec();
    rattle::TubeStatus st;
    st.header.stamp = now;
    st.header.frame_id = world_frame_;
    std::string why;
    uint8_t level = rattle::NodeStatus::OK;
    if (!odomUsable(now, &why)) {
      force_world_.setZero();
      output_valid_ = false;
      pending_ = false;  // stop at once: no emulated latency on the safe hold
      mpc_->resetNominal();
      st.status = rattle::TubeStatus::INVALID_INPUT;
      st.mode = "stopped";
      st.reason = why;
      level = rattle::NodeStatus::WARN;
    } else {
      // Reference: the local plan, else the global plan, else hold where the robot first was (glue).
      const mission::ReferenceChoice choice = selector_.select(t);
      st.mode = mission::toString(choice.mode);
      if (choice.plan) {
        tmpc::fillReference(*choice.plan, t, settings_.dt_s, settings_.horizon_steps, &ref_);
      } else {
        ref_ = tmpc::Reference::hold(choice.hold.r_world, settings_.horizon_steps);
      }
      const tmpc::StepResult r = mpc_->step(t, stateNow(now), ref_);
      // Timing profile: the wrench output takes this force once factor x the compute time has
      // passed (onWrenchTimer); until then it holds the previous one, as the robot would.
      pending_force_world_ = r.force_world;
      pending_valid_ = r.status == tmpc::StepStatus::kOk || r.status == tmpc::StepStatus::kQpNotOptimal;
      pending_ = true;
      switch (r.status) {
        case tmpc::StepStatus::kOk:
          st.status = mpc_->model().status == tmpc::TubeUpdateStatus::kReducedCoverage
                          ? rattle::TubeStatus::REDUCED_COVERAGE
                          : rattle::TubeStatus::OK;
          break;
        case tmpc::StepStatus::kQpNotOptimal:
          st.status = rattle::TubeStatus::QP_NOT_OPTIMAL;
          break;
        case tmpc::StepStatus::kNoModel:
          st.status = rattle::TubeStatus::NO_TUBE;
          break;
        default:
          st.status = rattle::TubeStatus::INVALID_INPUT;
      }
      if (st.status != rattle::TubeStatus::OK) level = rattle::NodeStatus::WARN;
      if (st.status == rattle::TubeStatus::NO_TUBE) level = rattle::NodeStatus::ERROR;
      st.reason = r.status != tmpc::StepStatus::kOk ? tmpc::toString(r.status) : "";
      if (mpc_->model().status == tmpc::TubeUpdateStatus::kReducedCoverage) st.reason = mpc_->model().reason;
      if (mpc_->lastUpdateStatus() != tmpc::TubeUpdateStatus::kOk &&
          mpc_->lastUpdateStatus() != tmpc::TubeUpdateStatus::kReducedCoverage) {
        st.reason +=
            (st.reason.empty() ? "" : "; ") + std::string("last estimate rejected: ") + mpc_->lastUpdateReason();
        level = rattle::NodeStatus::WARN;
      }
      tube_mpc_node::fillStep(r, &st);
      if (pending_valid_) {
        nominal_pub_.publish(tube_mpc_node::nominalToMsg(r, settings_.dt_s, now, world_frame_, ++nominal_id_));
        marker_pub_.publish(tube_mpc_node::tubeMarkers(r, mpc_->model(), now, world_frame_));
      }
    }
    if (mpc_->hasModel()) tube_mpc_node::fillTube(mpc_->model(), settings_, &st);
    st.tube_updates = mpc_->tubeUpdates();
    st.recentre_count = mpc_->recentreCount();
    st.solve_ms = 1e3 * timer_.stopDeferred();
    if (pending_ && timer_.due(ros::Time::now().toSec())) releaseStep();
    tube_pub_.publish(st);
    char coverage[96];
    std::snprintf(coverage, sizeof(coverage), "%.3g of %.3g sigma (mass >= %.4g kg)", st.coverage_sigma,
                  settings_.sigma_multiplier, st.mass_low);
    node_status_.setState({{"tube status", tubeStatusName(st.status)},
                           {"mode", st.mode},
                           {"tube coverage", mpc_->hasModel() ? coverage : "no tube"},
                           {"tube updates", std::to_string(st.tube_updates)},
                           {"recentres", std::to_string(st.recentre_count)},
                           {"local plans delayed to the robot's state", std::to_string(plans_delayed_)},
                           {"QP iterations", std::to_string(st.qp_iterations)},
                           {"mass estimate (kg)", std::to_string(mass_hat_)}});
    node_status_.publish(timer_, level, st.mode, st.reason);
  }

  void releaseStep() {
    force_world_ = pending_force_world_;
    output_valid_ = pending_valid_;
    pending_ = false;
  }

  void onWrenchTimer(const ros::TimerEvent&) {
    const ros::Time now = ros::Time::now();
    if (pending_ && timer_.due(now.toSec())) releaseStep();
    model::Input u = model::Input::Zero();
    std::string why;
    if (output_valid_ && odomUsable(now, &why)) {
      // The plan's attitude, rate and torque at this instant: torque feed-forward plus feedback (glue).
      const mission::ReferenceChoice choice = selector_.select(now.toSec());
      const model::TrajectoryPoint att_ref = choice.plan ? model::sampleTrajectory(*choice.plan, now.toSec()) : choice.hold;
      const mission::ComposedWrench w = mission::composeWrench(force_world_, model::quatFromState(x_),
                                                               x_.segment<3>(model::kOmega), att_ref, attitude_gains_,
                                                               inertia_diag_hat_, limits_);
      if (w.force_clipped) {
        ROS_WARN_THROTTLE(5.0, "rattle_tube_mpc_node: body force clipped to the robot's planning_force_max");
      }
      u = w.u_body;
    } else if (have_odom_ && !odom_invalid_) {
      // No valid controller output but a usable attitude: hold the attitude (no force).
      const mission::ReferenceChoice choice = selector_.select(now.toSec());
      const mission::ComposedWrench w = mission::composeWrench(Vec3::Zero(), model::quatFromState(x_),
                                                               x_.segment<3>(model::kOmega), choice.hold,
                                                               attitude_gains_, inertia_diag_hat_, limits_);
      if (odomUsable(now, &why)) u.tail<3>() = w.u_body.tail<3>();
    }
    wrench_pub_.publish(msgs::toWrenchMsg(u, now, names::kBodyFrame));
  }

  static const char* tubeStatusName(uint8_t s) {
    switch (s) {
      case rattle::TubeStatus::OK:
        return "ok";
      case rattle::TubeStatus::REDUCED_COVERAGE:
        return "reduced coverage";
      case rattle::TubeStatus::NO_TUBE:
        return "no tube";
      case rattle::TubeStatus::INVALID_INPUT:
        return "invalid input";
      case rattle::TubeStatus::QP_NOT_OPTIMAL:
        return "QP not optimal";
    }
    return "unknown";
  }

  static constexpr double kStartupS = 2.0;      ///< wall s after start in which latched plans are delivered
  const ros::WallTime started_{ros::WallTime::now()};
  ros::NodeHandle nh_;
  tmpc::TubeMpcSettings settings_;
  std::string settings_file_;
  YAML::Node settings_yaml_;  ///< the settings file as parsed at start-up (live tuning patches a copy)
  std::unique_ptr<tmpc::TubeMpcSettings> tuned_;  ///< validated, for the next step
  double mass_hat_{1.0}, mass_variance_{0.0};     ///< last accepted mass estimate (a new tube starts from it)
  model::Scenario scenario_;
  std::unique_ptr<tmpc::TubeMpc> mpc_;
  tmpc::AttitudeControlGains attitude_gains_;
  Vec3 inertia_diag_hat_{Vec3::Ones()};  ///< latest inertia estimate (prior until the first one)
  std::string world_frame_;
  mission::WrenchLimits limits_;

  model::State x_{model::State::Zero()};
  ros::Time odom_stamp_;
  uint64_t plans_delayed_{0};  ///< local plans placed later in time to match the robot (alignmentDelay)
  bool have_odom_{false}, odom_invalid_{false};
  std::string odom_reason_;
  mission::ReferenceSelector selector_;
  std::pair<uint32_t, ros::Time> last_local_{0, ros::Time()}, last_global_{0, ros::Time()};  ///< id, stamp

  tmpc::Reference ref_;
  Vec3 force_world_{Vec3::Zero()};
  bool output_valid_{false};
  Vec3 pending_force_world_{Vec3::Zero()};  ///< the last MPC step's force, until its release time
  bool pending_valid_{false}, pending_{false};
  uint32_t nominal_id_{0};

  ros::Publisher wrench_pub_, tube_pub_, nominal_pub_, marker_pub_;
  ros::Subscriber odom_sub_, estimate_sub_, local_sub_, global_sub_;
  ros::Timer mpc_timer_, wrench_timer_;
  msgs::StatusPublisher node_status_;
  msgs::RejectCounter rejects_;
  model::LoopTimer timer_;
  msgs::LiveTuning<rattle::TubeMpcConfig> reconfigure_;  ///< spin thread
};

}  // namespace
}  // namespace rattle

int main(int argc, char** argv) {
  ros::init(argc, argv, "rattle_tube_mpc_node");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  rattle::TubeMpcNode node(nh, pnh);
  ros::spin();
  return 0;
}
