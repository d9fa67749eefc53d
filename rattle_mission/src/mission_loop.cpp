#include "mission_loop.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>
#include <stdexcept>

#include "rattle/local_planner/information.h"
#include "rattle/model/config.h"
#include "rattle/model/limits.h"
#include "rattle/tube_mpc/plan.h"

namespace rattle {
namespace mission {
namespace detail {

using model::Vec3;

namespace {

// ---- set-up: the scenario with the run's options, each core's settings as its node applies them

model::Scenario loadScenario(const RunnerOptions& opt) {
  model::Scenario sc = model::Scenario::load(opt.scenario_file);
  sc.seed = opt.seed;
  if (opt.weighting) sc.information.mode = *opt.weighting;
  if (opt.fixed_gamma) {
    if (!opt.fixed_gamma->allFinite() || (opt.fixed_gamma->array() < 0.0).any()) {
      throw std::invalid_argument("fixed Gamma must be four finite non-negative weights");
    }
    sc.information.fixed_gamma = *opt.fixed_gamma;
  }
  return sc;
}

/// The settings directory: the option's, else the scenario file's grandparent (config/).
std::string configDir(const RunnerOptions& opt) {
  return opt.config_dir.empty() ? model::dirName(model::dirName(opt.scenario_file)) : opt.config_dir;
}

/// Loads the settings `file` of a core and applies the scenario's facts to them.
template <typename Settings>
Settings scenarioSettings(const std::string& file, const model::Scenario& sc) {
  Settings s = Settings::load(file);
  s.applyScenario(sc);
  return s;
}

sim::SimSettings simSettings(const model::Scenario& sc) {
  sim::SimSettings s;
  s.applyScenario(sc);
  return s;
}

global_planner::GlobalPlannerSettings globalPlannerSettings(const std::string& dir, const RunnerOptions& opt,
                                                            const model::Scenario& sc) {
  global_planner::GlobalPlannerSettings s = global_planner::GlobalPlannerSettings::load(dir + "/global_planner.yaml");
  s.seed = opt.seed;
  s.applyScenario(sc);
  return s;
}

local_planner::LocalPlannerSettings localPlannerSettings(const std::string& dir, const RunnerOptions& opt,
                                                         const model::Scenario& sc) {
  local_planner::LocalPlannerSettings s = local_planner::LocalPlannerSettings::load(dir + "/local_planner.yaml", sc.robot);
  s.applyScenario(sc);
  if (opt.deterministic_budget) s.wall_time_budget_s = 1e6;
  return s;
}

std::vector<Vec3> positions(const model::Trajectory& tr) {
  std::vector<Vec3> out;
  for (const auto& p : tr.points) out.push_back(p.r_world);
  return out;
}

}  // namespace

MissionLoop::MissionLoop(const RunnerOptions& opt, std::function<void(const std::string&)> progress)
    : opt_(opt),
      progress_(std::move(progress)),
      sc_(loadScenario(opt)),
      config_dir_(configDir(opt)),
      sim_settings_(simSettings(sc_)),
      sim_(sc_, sim_settings_),
      est_settings_(scenarioSettings<estimator::EstimatorSettings>(config_dir_ + "/estimator.yaml", sc_)),
      est_(est_settings_),
      gp_settings_(globalPlannerSettings(config_dir_, opt, sc_)),
      gpm_(gp_settings_, sc_.world),
      lp_settings_(localPlannerSettings(config_dir_, opt, sc_)),
      lp_(lp_settings_, est_settings_.measurementModel()),
      replan_(ReplanSettings::load(config_dir_ + "/local_planner.yaml", lp_settings_.horizon_steps * lp_settings_.dt_s)),
      mpc_settings_(scenarioSettings<tube_mpc::TubeMpcSettings>(config_dir_ + "/tube_mpc.yaml", sc_)),
      mpc_(mpc_settings_, mpc_settings_.worldForceLimitForRobot()),
      attitude_gains_(tube_mpc::attitudeGains(mpc_settings_)),
      obstacles_(sc_),
      world_(sc_.world),
      dt_(1.0 / sim_settings_.sensor_rate_hz),
      duration_s_(opt.duration_s > 0.0 ? opt.duration_s : sc_.duration_s),
      plans_(lp_settings_, est_settings_.measurementModel()),
      trace_(opt.trace_csv) {
  mpc_.applyEstimate(0.0, sc_.prior.theta0(0), sc_.prior.variance0(0));
  limits_.force_max_body = mpc_settings_.force_max_body_N;
  limits_.torque_max_body = mpc_settings_.torque_max_body_Nm;
  world_.robot_radius = sc_.robot.collision_radius;
  out_.scenario = sc_.name;
  out_.seed = opt.seed;
  out_.weighting = model::toString(sc_.information.mode);
  out_.truth = arr(sc_.robot.params.theta());
  for (int i = 0; i < 4; ++i) out_.time_to_precision_s[i] = -1.0;
  out_.min_clearance_m = std::numeric_limits<double>::infinity();
  if (opt.record_geometry) {
    for (const auto& o : world_.obstacles) out_.geometry.obstacles.push_back({0.0, o});
  }
}

bool MissionLoop::step(long k) {
  t_ = static_cast<double>(k) * dt_;
  if (t_ > duration_s_ + 1e-9) return false;
  const Navigation nav = sense();
  const estimator::EstimateSnapshot snap = est_.snapshot();
  if (t_ >= next_estimate_s_) {  // the estimate is published at 10 Hz (the tube status at 5 Hz: close enough)
    onEstimate(snap);
    next_estimate_s_ += 0.1;
  }
  globalPlannerStep(nav);
  // Local planner: at each new global plan and every replan period (replan.h), before the plan runs out.
  if (!global_ref_.empty() && (local_due_ || t_ >= next_local_s_)) localPlannerStep(nav, snap);
  if (plans_.horizonFlown(t_, out_)) plans_.close(t_, snap.covariance, true, &out_);
  const Actuation a = control(nav, snap);
  recordFlight(k, nav, snap, a);
  {
    const Timed ts(&out_.compute["simulator"]);
    sim_.step();
  }
  return !checkTruth(k, snap, a.choice);
}

// Sensors -> estimator (odometry and IMU at the sensor rate). The controllers and planners act on
// the estimated motion, as on the robot (the measured position: the estimator propagates it but
// does not estimate it).
MissionLoop::Navigation MissionLoop::sense() {
  const Timed timing(&out_.compute["estimator"]);
  Navigation nav;
  nav.sample = sim_.measure();
  const sim::SensorSample& s = nav.sample;
  estimator::OdomMeasurement zo;
  zo.t = s.t;
  zo.q_world_body = s.q_world_body;
  zo.v_world = s.v_world;
  zo.omega_body = s.omega_body;
  est_.addOdometry(zo);
  estimator::ImuMeasurement zi;
  zi.t = s.t;
  zi.omega_body = s.omega_body;
  zi.accel_body = s.accel_body;
  est_.addImu(zi);
  nav.x = estimator::navigationState(&est_, s.r_world, zo);
  nav.r_world = nav.x.segment<3>(model::kPos);
  nav.v_world = nav.x.segment<3>(model::kVel);
  nav.q_world_body = model::quatFromState(nav.x);
  nav.omega_body = nav.x.segment<3>(model::kOmega);
  if (!selector_.hasHold()) selector_.setHold(nav.r_world, nav.q_world_body);
  return nav;
}

// The estimate's consumers: the tube's model, the global planner's mass and primitives, the
// time to precision.
void MissionLoop::onEstimate(const estimator::EstimateSnapshot& snap) {
  {
    const Timed tt(&out_.compute["tube_mpc_update"]);
    mpc_.offerEstimate(t_, snap.theta(0), snap.covariance(0, 0));
  }
  if (opt_.record_geometry && mpc_.hasModel() &&
      (out_.geometry.tube_z.empty() || mpc_.model().mass_sigma_kg != out_.geometry.tube_z.back().mass_sigma_kg)) {
    out_.geometry.tube_z.push_back({t_, mpc_.model().mass_sigma_kg, mpc_.model().axis[2].polygon.vertices});
  }
  std::string why;
  gpm_.setMass(snap.theta(0), &why);
  const model::TubeReport tube = tubeReport(mpc_);
  if (tube.problem().empty()) {  // the tube's executable limit sets the next global plans' primitives
    gpm_.setPrimitiveForce(model::primitiveForce(tube, gp_settings_.primitive_force_fraction), &why);
  }
  const model::Theta& floor = lp_settings_.weighting.variance_floor;
  for (int i = 0; i < 4; ++i) {
    if (out_.time_to_precision_s[i] < 0.0 && snap.covariance(i, i) <= lp_settings_.weighting.alpha * floor(i)) {
      out_.time_to_precision_s[i] = t_;
    }
  }
}

// Global planner: the scenario goal after the hold; obstacle insertions (the world changes for
// every layer; the global plan is replaced when its unflown part collides).
void MissionLoop::globalPlannerStep(const Navigation& nav) {
  {
    std::string why;
    model::TransState xs;
    xs << nav.r_world, nav.v_world;
    gpm_.setRobotState(xs, t_, &why);
  }
  ComputeStats& timing = out_.compute["global_planner"];
  auto timed = [&](auto&& call) {
    std::optional<Timed> tg(&timing);
    const global_planner::ReplanEvent ev = call();
    tg.reset();
    onGlobalEvent(ev);
  };
  if (!goal_requested_ && t_ >= sc_.hold_before_plan_s) {
    goal_requested_ = true;
    timed([&] { return gpm_.setGoal(sc_.goal.pose.position_world, t_); });
  } else if (goal_requested_ && gpm_.pending()) {
    timed([&] { return gpm_.tick(t_); });
  }
  if (obstacles_.releaseDue(t_) > 0) {  // as the simulator node publishes its obstacle set
    const size_t before = world_.obstacles.size();
    world_.obstacles = obstacles_.obstacles();
    if (opt_.record_geometry) {
      for (size_t i = before; i < world_.obstacles.size(); ++i) out_.geometry.obstacles.push_back({t_, world_.obstacles[i]});
    }
    timed([&] { return gpm_.setObstacles(world_.obstacles, t_); });
  }
}

void MissionLoop::onGlobalEvent(const global_planner::ReplanEvent& ev) {
  if (ev.kind != global_planner::ReplanEvent::Kind::kNewPlan) {
    if (ev.kind == global_planner::ReplanEvent::Kind::kPlanFailed) {
      say("  t " + std::to_string(t_) + " s: global plan failed: " + ev.reason);
    }
    return;
  }
  ++out_.global_plans;
  selector_.setGlobalPlan(fromGlobalPlan(gpm_.plan(), ev.plan_start_s, sc_.goal.pose.world_q_body));
  if (opt_.record_geometry) out_.geometry.global_plans.push_back({t_, positions(selector_.globalPlan())});
  global_ref_ = toReference(selector_.globalPlan());
  local_due_ = true;  // the local planner replans at each new global plan
}

void MissionLoop::localPlannerStep(const Navigation& nav, const estimator::EstimateSnapshot& snap) {
  local_due_ = false;
  next_local_s_ = t_ + replan_.period_s;
  // The tube's report, as the local planner node receives it: its Z as margin, its executable box.
  const model::TubeReport tube = tubeReport(mpc_);
  const bool tube_usable = tube.problem().empty();
  const Vec3 z_extent = tube_usable ? tube.z_extent_world_m : Vec3::Zero();
  const StartState start = replanStart(replan_.start, nav.x, selector_.hasLocal() ? &selector_.localPlan() : nullptr,
                                       t_, tube_usable ? &z_extent : nullptr, replan_.start_max_lag_s);
  local_planner::PlanRequest req;
  req.t0_s = t_;
  req.x0 = start.x0;
  req.theta_hat = snap.theta;
  req.covariance = snap.covariance;
  req.reference = &global_ref_;
  req.motion_tracked_s = t_;  // the estimator tracks the motion from the first sample at t = 0
  out_.max_z_extent_m = std::max(out_.max_z_extent_m, z_extent.norm());
  req.world = robustWorld(world_, z_extent);
  if (tube_usable) req.force_max_world = tube.executable_force_world_N;
  std::optional<Timed> tl(&out_.compute["local_planner"]);
  const local_planner::LocalPlan plan = lp_.plan(req);
  tl.reset();
  if (opt_.record_geometry && local_planner::hasPlan(plan.status)) {
    RunGeometry::Path path{t_, {}};
    for (const auto& xk : plan.x) path.points.push_back(xk.segment<3>(model::kPos));
    out_.geometry.local_plans.push_back(path);
  }
  plans_.add(t_, plan, snap, world_, start.from_plan, &out_);
  if (local_planner::hasPlan(plan.status)) {
    selector_.setLocalPlan(fromLocalPlan(plan));
  } else {
    selector_.setLocalPlan(
        fallbackSegment(selector_.globalPlan(), nav.r_world, t_, lp_settings_.horizon_steps, lp_settings_.dt_s));
    say("  t " + std::to_string(t_) + " s: local plan " + out_.plans.back().status + ": " + plan.message);
  }
}

// Tube MPC every dt on the chosen reference; the attitude reference and the wrench at the sensor
// rate (the plan's attitude, rate and torque); the wrench applied to the plant.
MissionLoop::Actuation MissionLoop::control(const Navigation& nav, const estimator::EstimateSnapshot& snap) {
  Actuation a;
  a.choice = selector_.select(t_);
  if (t_ >= next_mpc_s_ - 1e-9) {
    tube_mpc::Reference ref;
    if (a.choice.plan) {
      tube_mpc::fillReference(*a.choice.plan, t_, mpc_settings_.dt_s, mpc_settings_.horizon_steps, &ref);
    } else {
      ref = tube_mpc::Reference::hold(a.choice.hold.r_world, mpc_settings_.horizon_steps);
    }
    model::TransState xt;
    xt << nav.r_world, nav.v_world;
    std::optional<Timed> tt(&out_.compute["tube_mpc"]);
    const tube_mpc::StepResult r = mpc_.step(t_, xt, ref);
    tt.reset();
    const bool ok = r.status == tube_mpc::StepStatus::kOk || r.status == tube_mpc::StepStatus::kQpNotOptimal;
    force_world_ = ok ? r.force_world : Vec3::Zero();
    nominal_world_ = r.z0_world.head<3>();
    next_mpc_s_ += mpc_settings_.dt_s;
  }
  {
    const Timed ta(&out_.compute["attitude_control"]);
    a.attitude_ref = a.choice.plan ? model::sampleTrajectory(*a.choice.plan, t_) : a.choice.hold;
    a.wrench = composeWrench(force_world_, nav.q_world_body, nav.omega_body, a.attitude_ref, attitude_gains_,
                             snap.theta.tail<3>(), limits_);
  }
  {
    const Timed ts(&out_.compute["simulator"]);
    a.applied = sim_.applyCommand(a.wrench.u_body);
  }
  const Timed te(&out_.compute["estimator"]);
  est_.addWrench(t_, a.applied);
  return a;
}

// What the summary and the trace keep of one sensor period.
void MissionLoop::recordFlight(long k, const Navigation& nav, const estimator::EstimateSnapshot& snap,
                               const Actuation& a) {
  const model::State x_true = sim_.trueState();
  plans_.sampleFlown(t_, dt_, x_true, a.applied);
  ++wrench_count_;
  force_clips_ += a.wrench.force_clipped ? 1 : 0;
  torque_clips_ += a.wrench.torque_clipped ? 1 : 0;
  if (a.choice.mode == ReferenceMode::kLocal && plans_.isOpen()) {
    for (int i = 0; i < 3; ++i) torque_corr_.add(a.applied(3 + i), a.attitude_ref.torque_body(i));
    plans_.addTorque(a.applied, a.attitude_ref.torque_body);
    const double e = tube_mpc::attitudeError(x_true.segment<4>(model::kQuat).norm() > 0 ? model::quatFromState(x_true)
                                                                                          : nav.sample.q_world_body,
                                             a.attitude_ref.q_world_body)
                         .norm();
    att_err_sq_ += e * e;
    ++att_err_n_;
  }
  trace_.add(k, t_, static_cast<int>(a.choice.mode), x_true, a.applied, a.attitude_ref, nominal_world_, snap);
  out_.fuel_Ns += a.applied.head<3>().norm() * dt_;
  out_.torque_impulse_Nms += a.applied.tail<3>().norm() * dt_;
}

bool MissionLoop::checkTruth(long k, const estimator::EstimateSnapshot& snap, const ReferenceChoice& choice) {
  const model::State xt = sim_.trueState();
  const Vec3 r_true = xt.segment<3>(model::kPos);
  const Vec3& goal = sc_.goal.pose.position_world;
  const double c = world_.clearance(r_true);
  out_.min_clearance_m = std::min(out_.min_clearance_m, c);
  if (c < 0.0 && !in_collision_) ++out_.collisions;
  in_collision_ = c < 0.0;
  out_.left_bounds = out_.left_bounds || !sc_.world.bounds.contains(r_true);
  const Vec3 below = sc_.world.bounds.min - r_true, above = r_true - sc_.world.bounds.max;
  const double ex = std::max(below.maxCoeff(), above.maxCoeff());
  if (ex > 0.0 && out_.max_bound_excursion_m == 0.0 && progress_) {
    char buf[200];
    std::snprintf(buf, sizeof(buf), "  t %.2f s: the robot's centre left the bounds at [%.3f %.3f %.3f], v [%.3f %.3f %.3f] (%s)",
                  t_ + dt_, r_true(0), r_true(1), r_true(2), xt(model::kVel), xt(model::kVel + 1), xt(model::kVel + 2),
                  toString(choice.mode));
    say(buf);
  }
  if (ex > out_.max_bound_excursion_m) {
    out_.max_bound_excursion_m = ex;
    out_.max_bound_excursion_t_s = t_ + dt_;
  }
  const bool in_goal = (r_true - goal).norm() <= sc_.goal.position_tolerance;
  if (in_goal && out_.time_to_goal_s < 0.0) out_.time_to_goal_s = t_ + dt_;
  if (in_goal && xt.segment<3>(model::kVel).norm() <= sc_.goal.velocity_tolerance && selector_.hasGlobal() &&
      t_ >= selector_.globalPlan().endTime()) {
    if (at_rest_goal_s_ < 0.0) at_rest_goal_s_ = t_;
  } else {
    at_rest_goal_s_ = -1.0;
  }
  if (opt_.stop_at_goal && at_rest_goal_s_ >= 0.0 && t_ - at_rest_goal_s_ >= 1.0) return true;
  if (progress_ && k > 0 && k % static_cast<long>(60.0 / dt_) == 0) {
    char buf[160];
    std::snprintf(buf, sizeof(buf), "  t %5.0f s: |r - goal| %.3f m, m %.3f kg, %d local plans", t_,
                  (r_true - goal).norm(), snap.theta(0), out_.local_plans);
    say(buf);
  }
  return false;
}

RunSummary MissionLoop::finish() {
  est_.flush();
  const estimator::EstimateSnapshot fin = est_.snapshot();
  plans_.close(t_, fin.covariance, false, &out_);
  plans_.finish(t_, &out_);
  const model::State xt = sim_.trueState();
  out_.mission_time_s = t_;
  out_.goal_reached = out_.time_to_goal_s >= 0.0;
  out_.final_position_error_m = (xt.segment<3>(model::kPos) - sc_.goal.pose.position_world).norm();
  out_.estimate = arr(fin.theta);
  for (int i = 0; i < 4; ++i) out_.sigma[i] = std::sqrt(std::max(0.0, fin.covariance(i, i)));
  for (int i = 0; i < 16; ++i) out_.covariance[static_cast<size_t>(i)] = fin.covariance(i / 4, i % 4);
  const model::Theta err = fin.theta - sc_.robot.params.theta();
  out_.nees = err.dot(fin.covariance.ldlt().solve(err));
  out_.force_clip_fraction = wrench_count_ ? static_cast<double>(force_clips_) / wrench_count_ : 0.0;
  out_.torque_clip_fraction = wrench_count_ ? static_cast<double>(torque_clips_) / wrench_count_ : 0.0;
  out_.torque_correlation = torque_corr_.value();
  out_.attitude_error_rms_rad = att_err_n_ ? std::sqrt(att_err_sq_ / att_err_n_) : 0.0;
  return out_;
}

}  // namespace detail
}  // namespace mission
}  // namespace rattle
