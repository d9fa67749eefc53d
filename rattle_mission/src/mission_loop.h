#pragma once
// The in-process flight loop of runMission (runner.h), by job: the loop's components configured as
// the nodes configure them (the constructor), then each sensor period in the loop's order: sensors
// and estimator, the estimate's consumers (10 Hz), the global planner, the local planner, the tube
// MPC and the attitude control, the plant, the truth's checks; the summary at the end. Private to
// rattle_mission/src.
#include <functional>
#include <limits>
#include <string>

#include "flight_trace.h"
#include "plan_log.h"
#include "rattle/estimator/estimator.h"
#include "rattle/estimator/settings.h"
#include "rattle/global_planner/replan_manager.h"
#include "rattle/global_planner/settings.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/settings.h"
#include "rattle/mission/glue.h"
#include "rattle/mission/replan.h"
#include "rattle/mission/runner.h"
#include "rattle/model/scenario.h"
#include "rattle/sim/obstacle_set.h"
#include "rattle/sim/simulator.h"
#include "rattle/tube_mpc/settings.h"
#include "rattle/tube_mpc/tube_mpc.h"

namespace rattle {
namespace mission {
namespace detail {

class MissionLoop {
 public:
  /// Loads the scenario and the settings (RunnerOptions::config_dir); throws model::ConfigError or
  /// std::runtime_error for bad input.
  MissionLoop(const RunnerOptions& options, std::function<void(const std::string&)> progress);
  /// Runs sensor period k (t = k dt). False once the mission is over: past its time limit, or (with
  /// stop_at_goal) at rest in the goal region for a second.
  bool step(long k);
  /// The run's summary (wall and processor time of the whole run left to the caller).
  RunSummary finish();

 private:
  /// The robot's motion as the controllers see it at one sensor period.
  struct Navigation {
    sim::SensorSample sample;
    model::State x;  ///< the estimated motion with the measured position
    model::Vec3 r_world, v_world, omega_body;
    Eigen::Quaterniond q_world_body;
  };
  /// What was commanded and applied in one sensor period.
  struct Actuation {
    ReferenceChoice choice;
    model::TrajectoryPoint attitude_ref;
    ComposedWrench wrench;
    model::Input applied;
  };

  Navigation sense();
  void onEstimate(const estimator::EstimateSnapshot& snap);
  void globalPlannerStep(const Navigation& nav);
  void onGlobalEvent(const global_planner::ReplanEvent& ev);
  void localPlannerStep(const Navigation& nav, const estimator::EstimateSnapshot& snap);
  Actuation control(const Navigation& nav, const estimator::EstimateSnapshot& snap);
  void recordFlight(long k, const Navigation& nav, const estimator::EstimateSnapshot& snap, const Actuation& a);
  /// Safety and goal checks on the true state after the plant's step; true: the mission is over.
  bool checkTruth(long k, const estimator::EstimateSnapshot& snap, const ReferenceChoice& choice);
  void say(const std::string& line) const {
    if (progress_) progress_(line);
  }

  // The loop's components, in the order of their set-up.
  RunnerOptions opt_;
  std::function<void(const std::string&)> progress_;
  model::Scenario sc_;
  std::string config_dir_;
  sim::SimSettings sim_settings_;
  sim::Simulator sim_;
  estimator::EstimatorSettings est_settings_;
  estimator::Estimator est_;
  global_planner::GlobalPlannerSettings gp_settings_;
  global_planner::ReplanManager gpm_;
  local_planner::LocalPlannerSettings lp_settings_;
  local_planner::LocalPlanner lp_;
  ReplanSettings replan_;  ///< the node's period and start rule (config/local_planner.yaml, node block)
  tube_mpc::TubeMpcSettings mpc_settings_;
  tube_mpc::TubeMpc mpc_;
  tube_mpc::AttitudeControlGains attitude_gains_;
  WrenchLimits limits_;
  sim::ObstacleSet obstacles_;
  model::World world_;  ///< the scenario's world with the obstacles released so far
  double dt_;           ///< s, the sensor period
  double duration_s_;

  // The loop's state.
  ReferenceSelector selector_;
  local_planner::ReferenceTrajectory global_ref_;
  bool goal_requested_{false}, local_due_{false};
  double next_local_s_{std::numeric_limits<double>::infinity()};
  double next_mpc_s_{0.0}, next_estimate_s_{0.0};
  model::Vec3 force_world_{model::Vec3::Zero()};
  model::Vec3 nominal_world_{model::Vec3::Zero()};
  double t_{0.0};
  double at_rest_goal_s_{-1.0};

  // What the summary gathers.
  RunSummary out_;
  PlanLog plans_;
  FlightTrace trace_;
  bool in_collision_{false};
  long wrench_count_{0}, force_clips_{0}, torque_clips_{0};
  Correlation torque_corr_;
  double att_err_sq_{0.0};
  long att_err_n_{0};
};

}  // namespace detail
}  // namespace mission
}  // namespace rattle
