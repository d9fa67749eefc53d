#include "estimator_ros.h"

#include <cmath>
#include <cstdio>
#include <numeric>

#include <xmlrpcpp/XmlRpcException.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include "estimator_conversions.h"
#include "rattle/estimator/consistency.h"
#include "rattle/model/scenario.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/names.h"

namespace rattle {
namespace estimator {

EstimatorNode::EstimatorNode(ros::NodeHandle& nh, ros::NodeHandle& pnh) {
  const std::string node = ros::this_node::getName();
  const std::string settings_file = msgs::requireStringParam(pnh, "settings");
  std::string scenario_file;
  pnh.param<std::string>("scenario", scenario_file, "");
  settings_ = msgs::loadOrDie<EstimatorSettings>(node, [&]() {
    EstimatorSettings s = EstimatorSettings::load(settings_file);
    if (!scenario_file.empty()) {
      const model::Scenario sc = model::Scenario::load(scenario_file);
      s.applyScenario(sc);
      // Only for the consistency report on /diagnostics (never used by the filter).
      truth_ = sc.robot.params.theta();
      have_truth_ = true;
      world_frame_ = sc.world.frame_id;
    }
    return s;
  });
  // Frames: the scenario's world frame (the graph's default without one) and the graph's body frame.
  if (world_frame_.empty()) world_frame_ = names::kWorldFrame;
  body_frame_ = names::kBodyFrame;
  est_ = std::make_unique<Estimator>(settings_);
  ROS_INFO("%s: %s (prior and noise from %s)", node.c_str(), settings_.summary().c_str(),
           scenario_file.empty() ? settings_file.c_str() : scenario_file.c_str());

  loop_timer_.setDeadline(1.0 / 62.5);
  msgs::applyTimingProfile(pnh, "estimator", &loop_timer_);
  status_ = std::make_unique<msgs::StatusPublisher>(nh, "estimator", rejects_);
  estimate_pub_ = nh.advertise<rattle::ParameterEstimate>(names::kEstimate, 1, true);
  nav_pub_ = nh.advertise<nav_msgs::Odometry>(names::kNavState, 20);
  const ros::TransportHints hints = ros::TransportHints().tcpNoDelay();
  odom_sub_ = nh.subscribe(names::kOdom, 100, &EstimatorNode::onOdometry, this, hints);
  imu_sub_ = nh.subscribe(names::kImu, 100, &EstimatorNode::onImu, this, hints);
  wrench_sub_ = nh.subscribe(names::kWrenchApplied, 100, &EstimatorNode::onWrench, this, hints);
  reset_srv_ = nh.advertiseService(names::kEstimatorReset, &EstimatorNode::onReset, this);
  publish_timer_ = nh.createTimer(ros::Duration(1.0 / settings_.publish_rate_hz), &EstimatorNode::onPublish, this);
  // Stamps further than this from the ROS clock are rejected (a future one would block the buffer).
  pnh.param("max_stamp_offset", max_stamp_offset_s_, 5.0);
  pnh.param("resume/enabled", resume_enabled_, true);
  pnh.param("resume/max_age_s", resume_max_age_s_, 60.0);
  if (resume_enabled_) resumeFromCheckpoint(pnh);
  checkpoint_nh_ = pnh;
  last_now_ = ros::Time::now();
  onPublish(ros::TimerEvent());  // latch the prior (or the resumed estimate) at once
}

// The checkpoint is the last published estimate on the parameter server (~checkpoint: stamp,
// theta [m, Ixx, Iyy, Izz], covariance 16 row-major, SI), which outlives the node: a respawned
// estimator continues from it when it is at most resume/max_age_s old on the ROS clock (not from
// a later time: an earlier run on the same master), else starts from the prior.
void EstimatorNode::resumeFromCheckpoint(ros::NodeHandle& pnh) {
  const std::string node = ros::this_node::getName();
  XmlRpc::XmlRpcValue cp;
  if (!pnh.getParam("checkpoint", cp)) return;
  // The ROS clock (simulated) must be running to judge the checkpoint's age.
  if (!ros::Time::waitForValid(ros::WallDuration(10.0))) {
    ROS_WARN("%s: a checkpoint exists but the ROS clock is not running: starting from the prior", node.c_str());
    return;
  }
  model::Theta theta;
  model::Mat4 cov;
  double stamp = 0.0;
  try {
    stamp = static_cast<double>(cp["stamp"]);
    for (int i = 0; i < 4; ++i) theta(i) = static_cast<double>(cp["theta"][i]);
    for (int i = 0; i < 16; ++i) cov(i / 4, i % 4) = static_cast<double>(cp["covariance"][i]);
  } catch (const XmlRpc::XmlRpcException& e) {
    rejects_.reject("checkpoint", "malformed (" + e.getMessage() + "): starting from the prior");
    return;
  }
  const double now = ros::Time::now().toSec();
  const double age = now - stamp;
  if (!(age >= 0.0 && age <= resume_max_age_s_)) {
    ROS_INFO("%s: checkpoint at t = %.2f s is %.1f s from now (t = %.2f s), beyond [0, %.0f] s: starting from the prior",
             node.c_str(), stamp, age, now, resume_max_age_s_);
    return;
  }
  if (!est_->resume(theta, cov, stamp)) {
    rejects_.reject("checkpoint", "not a valid estimate (non-positive theta or covariance not positive-definite)");
    return;
  }
  ROS_WARN("%s: restarted: resumed from the estimate published at t = %.2f s (%.2f s ago): m = %.3f kg, "
           "I = [%.4f %.4f %.4f] kg m^2", node.c_str(), stamp, age, theta(0), theta(1), theta(2), theta(3));
}

void EstimatorNode::writeCheckpoint(const EstimateSnapshot& s) {
  if (!resume_enabled_) return;
  XmlRpc::XmlRpcValue cp;
  cp["stamp"] = ros::Time::now().toSec();
  for (int i = 0; i < 4; ++i) cp["theta"][i] = s.theta(i);
  for (int i = 0; i < 16; ++i) cp["covariance"][i] = s.covariance(i / 4, i % 4);
  checkpoint_nh_.setParam("checkpoint", cp);
}

void EstimatorNode::checkClock() {
  const ros::Time now = ros::Time::now();
  if (now < last_now_) {
    ++clock_resets_;
    rejects_.reject("ROS clock", "went back in time (restarted simulation?): time base re-synchronised");
    est_->resync();
  }
  last_now_ = now;
}

bool EstimatorNode::checkFrame(const std::string& topic, const std::string& got, const std::string& expected) {
  if (got == expected) return true;
  rejects_.reject(topic, "frame '" + got + "', expected '" + expected + "'");
  return false;
}

void EstimatorNode::account(const std::string& topic, InputStatus s) {
  if (s != InputStatus::kAccepted) rejects_.reject(topic, toString(s));
}

bool EstimatorNode::checkStamp(const std::string& topic, const ros::Time& stamp) {
  std::string why;
  if (msgs::stampPlausible(stamp, ros::Time::now(), max_stamp_offset_s_, max_stamp_offset_s_, &why)) return true;
  rejects_.reject(topic, why);
  return false;
}

void EstimatorNode::onOdometry(const nav_msgs::Odometry::ConstPtr& msg) {
  loop_timer_.start();
  checkClock();
  // The position is not used, but a message with any non-finite field is not trusted at all.
  if (!msgs::allFinite(*msg)) {
    rejects_.reject(names::kOdom, "non-finite value");
  } else if (checkStamp(names::kOdom, msg->header.stamp) && checkFrame(names::kOdom, msg->header.frame_id, world_frame_) &&
      checkFrame(std::string(names::kOdom) + " child", msg->child_frame_id, body_frame_)) {
    const OdomMeasurement z = fromOdometryMsg(*msg);
    const InputStatus s = est_->addOdometry(z);
    account(names::kOdom, s);
    if (s == InputStatus::kAccepted) {
      const model::Vec3 r_world(msg->pose.pose.position.x, msg->pose.pose.position.y, msg->pose.pose.position.z);
      nav_pub_.publish(msgs::toOdometry(navigationState(est_.get(), r_world, z), msg->header.stamp, world_frame_,
                                        body_frame_));
    }
  }
  loop_timer_.stop();
}

void EstimatorNode::onImu(const sensor_msgs::Imu::ConstPtr& msg) {
  loop_timer_.start();
  checkClock();
  if (checkStamp(names::kImu, msg->header.stamp) && checkFrame(names::kImu, msg->header.frame_id, body_frame_)) {
    account(names::kImu, est_->addImu(fromImuMsg(*msg)));
  }
  loop_timer_.stop();
}

void EstimatorNode::onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
  loop_timer_.start();
  checkClock();
  if (checkStamp(names::kWrenchApplied, msg->header.stamp) &&
      checkFrame(names::kWrenchApplied, msg->header.frame_id, body_frame_)) {
    account(names::kWrenchApplied, est_->addWrench(msg->header.stamp.toSec(), msgs::fromMsg(*msg)));
  }
  loop_timer_.stop();
}

bool EstimatorNode::onReset(std_srvs::Trigger::Request&, std_srvs::Trigger::Response& res) {
  est_->reset();
  res.success = true;
  res.message = "estimate reset to the prior";
  ROS_INFO("%s: %s", ros::this_node::getName().c_str(), res.message.c_str());
  onPublish(ros::TimerEvent());
  return true;
}

void EstimatorNode::onPublish(const ros::TimerEvent&) {
  const EstimateSnapshot s = est_->snapshot();
  estimate_pub_.publish(toEstimateMsg(s, est_->counters(), rejects_.count()));
  uint8_t level = rattle::NodeStatus::OK;
  std::string status = "estimating", reason;
  if (s.health == Health::kReset) {
    status = "at prior";
    reason = s.health_reason;
  } else if (s.health == Health::kDegraded) {
    level = rattle::NodeStatus::WARN;
    reason = s.health_reason;
  }
  reportState(s);
  status_->publish(loop_timer_, level, status, reason);
  if (s.health != Health::kReset) writeCheckpoint(s);
}

namespace {
void push(std::deque<double>* w, double v, size_t n) {
  if (!std::isfinite(v)) return;
  w->push_back(v);
  while (w->size() > n) w->pop_front();
}
double mean(const std::deque<double>& w) {
  return w.empty() ? std::nan("") : std::accumulate(w.begin(), w.end(), 0.0) / static_cast<double>(w.size());
}
std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof(b), "%.4g", v);
  return b;
}
}  // namespace

void EstimatorNode::reportState(const EstimateSnapshot& s) {
  push(&odom_nis_window_, est_->lastOdomNis(), kWindow);
  push(&imu_nis_window_, est_->lastImuNis(), kWindow);
  std::vector<std::pair<std::string, std::string>> v;
  v.emplace_back("health", s.health == Health::kOk ? "ok" : s.health == Health::kDegraded ? "degraded" : "at prior");
  v.emplace_back("health reason", s.health_reason);
  static const char* kNames[4] = {"m (kg)", "Ixx (kg m^2)", "Iyy (kg m^2)", "Izz (kg m^2)"};
  for (int i = 0; i < 4; ++i) {
    v.emplace_back(std::string("theta ") + kNames[i],
                   num(s.theta(i)) + " +- " + num(std::sqrt(std::max(0.0, s.covariance(i, i)))) + " (1 sigma)");
  }
  const EstimatorCounters& c = est_->counters();
  v.emplace_back("measurements used", std::to_string(c.measurementsUsed()));
  v.emplace_back("measurements gated", std::to_string(c.measurementsRejected()));
  v.emplace_back("refused as too old (behind the reorder window)", std::to_string(c.rejected_too_old));
  v.emplace_back("reorder window (s)", num(est_->reorderWindow()));
  v.emplace_back("lateness peak / max (s)", num(est_->latenessPeak()) + " / " + num(est_->maxLateness()));
  v.emplace_back("NIS window mean (odometry)", num(mean(odom_nis_window_)));
  v.emplace_back("NIS window mean (imu)", num(mean(imu_nis_window_)));
  if (have_truth_) {
    const model::Theta e = s.theta - truth_;
    push(&nees_window_, nees<4>(e, s.covariance), kWindow);
    const double n = static_cast<double>(nees_window_.size());
    v.emplace_back("NEES window mean (vs simulated truth, 4 dof)", num(mean(nees_window_)));
    if (nees_band_n_ != nees_window_.size()) {  // the window is full after kWindow samples: computed once then
      nees_band_n_ = nees_window_.size();
      nees_band_ = "[" + num(chiSquareQuantile(0.025, 4.0 * n) / n) + ", " + num(chiSquareQuantile(0.975, 4.0 * n) / n) + "]";
    }
    v.emplace_back("NEES window 95% band of the mean (independent samples)", nees_band_);
    v.emplace_back("NEES window samples", std::to_string(nees_window_.size()));
  }
  status_->setState(std::move(v));
}

}  // namespace estimator
}  // namespace rattle
