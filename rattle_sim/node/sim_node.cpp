// rattle_sim_node: wraps rattle::sim::Simulator. It owns simulated time: it steps the plant at the
// scenario's sensor rate, publishes /clock itself and paces against the wall clock at the
// configured real-time factor. Every message is stamped with the simulator's own time, never
// ros::Time::now(), so the node does not depend on receiving its own clock.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <geometry_msgs/WrenchStamped.h>
#include <nav_msgs/Odometry.h>
#include <rattle/EllipsoidObstacleArray.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Imu.h>
#include <tf2_ros/transform_broadcaster.h>
#include <visualization_msgs/Marker.h>
#include <visualization_msgs/MarkerArray.h>

#include "rattle/model/loop_timer.h"
#include "rattle/model/scenario.h"
#include "rattle/msgs/conversions.h"
#include "rattle/msgs/names.h"
#include "rattle/msgs/node_support.h"
#include "rattle/sim/command_gate.h"
#include "rattle/sim/obstacle_set.h"
#include "rattle/sim/pacer.h"
#include "rattle/sim/sim_config.h"
#include "rattle/sim/simulator.h"
#include "sim_ros.h"

namespace rattle {
namespace sim {

// Deep enough that a subscriber can lag a few hundred steps at high real-time factors.
constexpr uint32_t kSensorQueue = 200;

class SimNode {
 public:
  SimNode(ros::NodeHandle& nh, ros::NodeHandle& pnh)
      : scenario_(loadScenario(pnh)),
        config_(loadConfig(pnh, scenario_)),
        sim_(scenario_, config_.sim),
        gate_(config_.command_timeout_s, config_.body_frame),
        obstacles_(scenario_),
        pacer_(config_.real_time_factor, config_.max_lag_s),
        timer_(config_.real_time_factor > 0.0 ? sim_.period() / config_.real_time_factor : 0.0),
        status_(nh, "sim", rejects_) {
    clock_pub_ = nh.advertise<rosgraph_msgs::Clock>("/clock", 10);
    odom_pub_ = nh.advertise<nav_msgs::Odometry>(names::kOdom, kSensorQueue);
    imu_pub_ = nh.advertise<sensor_msgs::Imu>(names::kImu, kSensorQueue);
    truth_pub_ = nh.advertise<nav_msgs::Odometry>(names::kGroundTruth, kSensorQueue);
    applied_pub_ = nh.advertise<geometry_msgs::WrenchStamped>(names::kWrenchApplied, kSensorQueue);
    obstacles_pub_ = nh.advertise<rattle::EllipsoidObstacleArray>(names::kObstacles, 1, true);
    markers_pub_ = nh.advertise<visualization_msgs::MarkerArray>(names::kObstacleMarkers, 1, true);
    robot_pub_ = nh.advertise<visualization_msgs::Marker>(names::kRobotMarker, 10);
    wrench_sub_ = nh.subscribe(names::kWrenchCmd, 20, &SimNode::onWrench, this, ros::TransportHints().tcpNoDelay());
    insert_sub_ = nh.subscribe(names::kObstacleInsert, 10, &SimNode::onInsert, this);
    ROS_INFO("rattle_sim: scenario '%s' (%s), %zu obstacles, %zu timed insertions\n%s", scenario_.name.c_str(),
             scenario_.file.c_str(), obstacles_.obstacles().size(), obstacles_.pending(),
             describe(config_).c_str());
  }

  void run() {
    ros::CallbackQueue* queue = ros::getGlobalCallbackQueue();
    publishObstacles();
    auto wall_start = std::chrono::steady_clock::now();
    pacer_.start(sim_.time(), wall_start);
    double window_sim0 = sim_.time();
    auto window_wall0 = wall_start;
    double next_marker_t = 0.0;
    double next_status_t = 0.0;
    while (ros::ok()) {
      // Serve callbacks until this step is due on the wall clock (at once when unpaced).
      const auto due = pacer_.wallDeadline(sim_.time(), std::chrono::steady_clock::now());
      queue->callAvailable(ros::WallDuration(0.0));
      for (auto now = std::chrono::steady_clock::now(); now < due && ros::ok(); now = std::chrono::steady_clock::now()) {
        queue->callAvailable(ros::WallDuration(std::chrono::duration<double>(due - now).count()));
      }
      if (!ros::ok()) break;

      timer_.start();
      const double t = sim_.time();
      const ros::Time stamp_t(t);
      if (obstacles_.releaseDue(t) > 0) {
        ROS_INFO("rattle_sim: t = %.2f s: scheduled obstacle(s) inserted, %zu in the world", t,
                 obstacles_.obstacles().size());
        publishObstacles();
      }
      const model::Input applied = sim_.applyCommand(gate_.current(t));
      applied_pub_.publish(msgs::toWrenchMsg(applied, stamp_t, config_.body_frame));

      sim_.step();

      const double t1 = sim_.time();
      const ros::Time stamp(t1);
      rosgraph_msgs::Clock clock;
      clock.clock = stamp;
      clock_pub_.publish(clock);
      const SensorSample meas = sim_.measure();
      const SensorSample truth = sim_.trueSample();
      const model::SensorNoise* noise = config_.sim.sensor_noise ? &scenario_.sensor_noise : nullptr;
      odom_pub_.publish(toOdometryMsg(meas, stamp, config_.world_frame, config_.body_frame, noise));
      imu_pub_.publish(toImuMsg(meas, stamp, config_.body_frame, noise));
      truth_pub_.publish(toOdometryMsg(truth, stamp, config_.world_frame, config_.body_frame, nullptr));
      if (config_.publish_tf) tf_.sendTransform(toTransformMsg(truth, stamp, config_.world_frame, config_.body_frame));
      if (t1 >= next_marker_t) {
        robot_pub_.publish(robotMarker(truth, scenario_.robot.collision_radius, stamp, config_.world_frame));
        next_marker_t = t1 + 1.0 / config_.robot_marker_rate_hz;
      }
      timer_.stop();

      if (t1 >= next_status_t) {
        const auto now = std::chrono::steady_clock::now();
        const double wall = std::chrono::duration<double>(now - window_wall0).count();
        if (wall > 0.0) achieved_rtf_ = (t1 - window_sim0) / wall;
        window_sim0 = t1;
        window_wall0 = now;
        publishStatus(t1);
        next_status_t = t1 + 1.0 / config_.status_rate_hz;
      }
    }
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
    ROS_INFO("rattle_sim: stopped at t = %.2f s after %.2f s wall: mean real-time factor %.1f", sim_.time(), wall,
             wall > 0.0 ? sim_.time() / wall : 0.0);
  }

 private:
  static model::Scenario loadScenario(ros::NodeHandle& pnh) {
    const std::string file = msgs::requireStringParam(pnh, "scenario");
    return msgs::loadOrDie<model::Scenario>("rattle_sim", [&] { return model::Scenario::load(file); });
  }

  static SimNodeConfig loadConfig(ros::NodeHandle& pnh, const model::Scenario& sc) {
    const std::string file = msgs::requireStringParam(pnh, "config");
    SimNodeConfig c = msgs::loadOrDie<SimNodeConfig>("rattle_sim", [&] { return loadSimNodeConfig(file); });
    c.sim.sensor_rate_hz = sc.sensor_noise.rate_hz;
    double rtf = 0.0;
    if (pnh.getParam("real_time_factor", rtf)) {
      if (!(std::isfinite(rtf) && rtf >= 0.0)) {
        ROS_FATAL("rattle_sim: cannot start: parameter '%s' must be a number >= 0 (0 = as fast as possible), got %g",
                  pnh.resolveName("real_time_factor").c_str(), rtf);
        ros::shutdown();
        std::exit(2);
      }
      c.real_time_factor = rtf;
    }
    return c;
  }

  void onWrench(const geometry_msgs::WrenchStamped::ConstPtr& msg) {
    const double now = sim_.time();
    const CommandStatus s = gate_.offer(msgs::fromMsg(*msg), msg->header.frame_id, msg->header.stamp.toSec(), now);
    if (s != CommandStatus::kAccepted) {
      std::string why = toString(s);
      if (s == CommandStatus::kWrongFrame) why += " '" + msg->header.frame_id + "', expected '" + config_.body_frame + "'";
      rejects_.reject("wrench command", why + "; zero wrench applied");
    }
  }

  void onInsert(const rattle::EllipsoidObstacleArray::ConstPtr& msg) {
    if (msg->header.frame_id != config_.world_frame) {
      rejects_.reject("obstacle insertion", "frame_id '" + msg->header.frame_id + "', expected '" +
                                                config_.world_frame + "'");
      return;
    }
    int changed = 0;
    for (const rattle::EllipsoidObstacle& o : msg->obstacles) {
      const model::Ellipsoid e = msgs::fromMsg(o);
      if (obstacles_.insert(e) == InsertStatus::kInvalid) {
        rejects_.reject("obstacle '" + o.id + "'", e.invalidReason());
      } else {
        ++changed;
      }
    }
    if (changed > 0) {
      ROS_INFO("rattle_sim: t = %.2f s: %d obstacle(s) inserted, %zu in the world", sim_.time(), changed,
               obstacles_.obstacles().size());
      publishObstacles();
    }
  }

  void publishObstacles() {
    const ros::Time stamp(sim_.time());
    rattle::EllipsoidObstacleArray arr;
    arr.header.stamp = stamp;
    arr.header.frame_id = config_.world_frame;
    for (const model::Ellipsoid& e : obstacles_.obstacles()) arr.obstacles.push_back(msgs::toMsg(e));
    obstacles_pub_.publish(arr);
    model::World w = obstacles_.world();
    w.frame_id = config_.world_frame;
    markers_pub_.publish(worldMarkers(w, stamp));
  }

  void publishStatus(double t) {
    char target[32] = "max";
    if (config_.real_time_factor > 0.0) std::snprintf(target, sizeof(target), "%g", config_.real_time_factor);
    char text[160];
    std::snprintf(text, sizeof(text), "%s, real-time factor %.1f (target %s)",
                  gate_.fresh(t) ? "commanded" : "holding zero", achieved_rtf_, target);
    uint8_t level = rattle::NodeStatus::OK;
    std::string reason;
    if (pacer_.resyncs() > reported_resyncs_) {
      level = rattle::NodeStatus::WARN;
      reason = "cannot keep the requested real-time factor (" + std::to_string(pacer_.resyncs()) + " re-syncs)";
      reported_resyncs_ = pacer_.resyncs();
    }
    char rtf[32];
    std::snprintf(rtf, sizeof(rtf), "%.2f", achieved_rtf_);
    status_.setState({{"real-time factor", rtf},
                      {"real-time factor target", target},
                      {"sim time (s)", std::to_string(t)},
                      {"wrench command", gate_.fresh(t) ? "fresh" : "stale: zero wrench"},
                      {"pacer re-syncs", std::to_string(pacer_.resyncs())},
                      {"obstacles", std::to_string(obstacles_.obstacles().size())},
                      {"timed insertions pending", std::to_string(obstacles_.pending())}});
    status_.publish(timer_, level, text, reason);
  }

  model::Scenario scenario_;
  SimNodeConfig config_;
  Simulator sim_;
  CommandGate gate_;
  ObstacleSet obstacles_;
  Pacer pacer_;
  model::LoopTimer timer_;
  msgs::StatusPublisher status_;
  msgs::RejectCounter rejects_;
  tf2_ros::TransformBroadcaster tf_;
  double achieved_rtf_{0.0};
  std::uint64_t reported_resyncs_{0};

  ros::Publisher clock_pub_, odom_pub_, imu_pub_, truth_pub_, applied_pub_, obstacles_pub_, markers_pub_, robot_pub_;
  ros::Subscriber wrench_sub_, insert_sub_;
};

}  // namespace sim
}  // namespace rattle

int main(int argc, char** argv) {
  ros::init(argc, argv, "rattle_sim");
  ros::NodeHandle nh;
  ros::NodeHandle pnh("~");
  std::unique_ptr<rattle::sim::SimNode> node;
  try {
    node = std::make_unique<rattle::sim::SimNode>(nh, pnh);
  } catch (const std::exception& e) {  // e.g. truth parameters the plant cannot simulate
    ROS_FATAL("rattle_sim: cannot start: %s", e.what());
    return 2;
  }
  node->run();
  return 0;
}
