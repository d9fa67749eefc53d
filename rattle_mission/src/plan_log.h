#pragma once
// The local plans of an in-process run as flown (runner.cpp): each plan's record in
// RunSummary::plans, the open plan's flown motion (for PlanRecord::flown_variance), its torque
// correlation, and the time each information weight was on. Private to rattle_mission/src.
#include <vector>

#include "loop_stats.h"
#include "rattle/estimator/estimator.h"
#include "rattle/local_planner/information.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/settings.h"
#include "rattle/mission/runner.h"
#include "rattle/model/world.h"

namespace rattle {
namespace mission {
namespace detail {

class PlanLog {
 public:
  /// `settings`: the local planner's (its step and horizon); `measurement`: the estimator's model
  /// (the flown plan's information is computed with it, as the planner's).
  PlanLog(const local_planner::LocalPlannerSettings& settings, const model::MeasurementModel& measurement);

  /// A plan made at t from `snap` in `world`, with a solution or not (`from_plan`: started at the
  /// previous plan's state): closes the open plan (complete when flown to its horizon's end, else
  /// with the part flown), appends the new record to out->plans and, when the plan has a solution,
  /// opens it.
  void add(double t, const local_planner::LocalPlan& plan, const estimator::EstimateSnapshot& snap,
           const model::World& world, bool from_plan, RunSummary* out);
  bool isOpen() const { return open_ >= 0; }
  /// The open plan has been flown to the end of its horizon at t.
  bool horizonFlown(double t, const RunSummary& out) const;
  /// Ends the open plan at t with the estimator's covariance P then (no-op without an open plan):
  /// its prediction over the part flown, that part's information as flown, the variance achieved.
  void close(double t, const model::Mat4& P, bool complete, RunSummary* out);

  /// One sensor period of dt at t with the open plan: the true state at the plan's nodes and the
  /// applied wrench averaged over each plan step.
  void sampleFlown(double t, double dt, const model::State& x_true, const model::Input& applied);
  /// The applied and the planned body torque of one sample while the open plan is tracked.
  void addTorque(const model::Input& applied, const model::Vec3& torque_plan_body);
  /// The weights' time on up to t (at the end of the run).
  void finish(double t, RunSummary* out);

 private:
  /// The open plan as flown.
  struct Flown {
    double t0{0.0};
    model::Theta theta{model::Theta::Zero()};
    model::Mat4 P{model::Mat4::Identity()};
    local_planner::FisherModel fm;
    std::vector<model::State> x;  ///< the true states at the plan's nodes so far
    std::vector<model::Input> u;  ///< the applied wrench averaged over each step flown
    std::vector<model::State> plan_x;  ///< the plan's states and inputs (its prediction)
    std::vector<model::Input> plan_u;
    model::Input u_sum{model::Input::Zero()};
    double u_time{0.0};
  };
  void addGammaTime(double t, RunSummary* out) const;

  double dt_s_;
  int horizon_steps_;
  double horizon_s_;
  model::MeasurementModel measurement_;
  int open_{-1};  ///< index in RunSummary::plans of the plan being flown
  Flown flown_;
  Correlation torque_;
  double last_gamma_t_{0.0};
  model::Theta last_gamma_{model::Theta::Zero()};
};

}  // namespace detail
}  // namespace mission
}  // namespace rattle
