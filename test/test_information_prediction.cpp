// Physical check of the local planner's measurement model: does the information a plan predicts
// match what the estimator actually extracts when the plan is flown?
//
// ISS two-wall scenario with the benign profile (and, in the last test, the flight profile), without
// the actuation error, Simbody plant (seeded process and sensor noise), the augmented-state EKF
// from config/estimator.yaml with the scenario's noise (applyScenario), the local planner with that
// estimator's measurement model. The robot holds its start pose for the scenario's hold time
// (20 s) under a PD regulator, as the mission does; then the local planner plans from the
// estimator's state, estimate and covariance with a fixed Gamma (so that the plan excites), and
// the plan's inputs u_k are applied open loop (held over each step) for the plan's duration
// while the estimator runs on the sensor samples and the applied wrench. At the end of the plan
// the estimator's variance of theta = [m, Ixx, Iyy, Izz] is compared with the plan's
// predicted_variance = diag((P^-1 + F)^-1). After that first plan (whose estimate is the wrong
// prior, see below) each further plan is made the same way from a probe estimator started 20 s
// before it (after coming to rest), so that the compared plans start like the mission's first one
// but from an estimate near the truth. Asserted: the median over the probe plans informative for
// a parameter (predicted variance <= prior / 2) of achieved / predicted lies in [0.5, 2]. Also printed: the information gained, (1/achieved - 1/prior) / (1/predicted - 1/prior).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "rattle/estimator/estimator.h"
#include "rattle/estimator/settings.h"
#include "rattle/local_planner/local_planner.h"
#include "rattle/local_planner/settings.h"
#include "rattle/model/scenario.h"
#include "rattle/sim/simulator.h"

using namespace rattle;
using model::Vec3;

namespace {

const std::string kRoot = RATTLE_SOURCE_DIR;

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct PlanOutcome {
  bool from_wrong_prior{false};  ///< the mission's first plan: estimate still at the scenario prior
  model::Theta theta_hat, prior_variance, predicted, achieved;
  model::Theta theta_true;
  /// achieved / predicted with the prediction moved from theta_hat to the truth: every channel's
  /// information scales as theta^-4 at a fixed wrench (F_mm ~ |F|^2 / m^4; F_II ~ (tau / I^2)^2),
  /// so this separates the measurement model from the linearisation point of the prediction.
  double correctedRatio(int p) const {
    const double k = std::pow(theta_hat(p) / theta_true(p), 4);
    const double predicted_at_truth = 1.0 / (1.0 / prior_variance(p) + k * (1.0 / predicted(p) - 1.0 / prior_variance(p)));
    return achieved(p) / predicted_at_truth;
  }
};

estimator::EstimatorSettings estimatorSettings(const model::Scenario& sc) {
  estimator::EstimatorSettings es = estimator::EstimatorSettings::load(kRoot + "/config/estimator.yaml");
  es.applyScenario(sc);
  return es;
}

// Sim + estimators driven together at the sensor rate: the mission's estimator (from the
// scenario's prior) and, when started, a probe estimator.
class Loop {
 public:
  Loop(unsigned int seed, const std::string& profile)
      : sc_(load(seed, profile)), sim_(sc_, sim::SimSettings()), es_(estimatorSettings(sc_)), main_(es_) {}

  const model::Scenario& scenario() const { return sc_; }
  const estimator::EstimatorSettings& settings() const { return es_; }
  double time() const { return sim_.time(); }

  /// A fresh estimator with prior mean theta0 (variance: the scenario's prior), from now on.
  void startProbe(const model::Theta& theta0) {
    estimator::EstimatorSettings ps = es_;
    ps.theta0 = theta0;
    probe_.reset(new estimator::Estimator(ps));
    probe_start_ = sim_.time();
  }
  bool hasProbe() const { return probe_ != nullptr; }
  double probeAge() const { return sim_.time() - probe_start_; }

  /// One sensor period with the body wrench u: sample -> estimators, wrench -> plant and estimators.
  void step(const model::Input& u) {
    const sim::SensorSample s = sim_.measure();
    last_ = s;
    estimator::OdomMeasurement zo;
    zo.t = s.t;
    zo.q_world_body = s.q_world_body;
    zo.v_world = s.v_world;
    zo.omega_body = s.omega_body;
    estimator::ImuMeasurement zi;
    zi.t = s.t;
    zi.omega_body = s.omega_body;
    zi.accel_body = s.accel_body;
    const model::Input applied = sim_.applyCommand(u);
    for (estimator::Estimator* e : {&main_, probe_.get()}) {
      if (e == nullptr) continue;
      e->addOdometry(zo);
      e->addImu(zi);
      e->addWrench(s.t, applied);
    }
    sim_.step();
  }

  /// PD hold of a pose (world force rotated into body axes, clipped to the planning limits).
  model::Input holdInput(const Vec3& r_ref, const Eigen::Quaterniond& q_ref) const {
    const sim::SensorSample s = sim_.trueSample();
    const Vec3 f_world = -0.2 * (s.r_world - r_ref) - 1.0 * s.v_world;
    Eigen::Quaterniond dq = q_ref.conjugate() * s.q_world_body;
    if (dq.w() < 0.0) dq.coeffs() = -dq.coeffs();
    const Vec3 tau = -0.02 * 2.0 * dq.vec() - 0.05 * s.omega_body;
    const Vec3 fmax = sc_.robot.planning_force_max, tmax = sc_.robot.planning_torque_max;
    model::Input u;
    u << (s.q_world_body.conjugate() * f_world).cwiseMax(-fmax).cwiseMin(fmax), tau.cwiseMax(-tmax).cwiseMin(tmax);
    return u;
  }
  void hold(double duration_s, const Vec3& r, const Eigen::Quaterniond& q) {
    const double t_end = time() + duration_s - 1e-9;
    while (time() < t_end) step(holdInput(r, q));
  }

  /// The probe's snapshot when there is a probe, else the mission estimator's.
  estimator::EstimateSnapshot snapshot(bool probe) {
    estimator::Estimator& e = probe ? *probe_ : main_;
    e.flush();
    return e.snapshot();
  }
  /// The estimator's motion state with the measured position (the filter does not estimate r).
  model::State stateEstimate(bool probe) const {
    model::State x = (probe ? *probe_ : main_).filter().state().x;
    x.segment<3>(model::kPos) = last_.r_world;
    return x;
  }
  Vec3 position() const { return last_.r_world; }

 private:
  // The shipped scenario with a profile's noise, without its actuation error: the measurement
  // model is what is checked, and the estimator is given the wrench that acts.
  static model::Scenario load(unsigned int seed, const std::string& profile) {
    model::Scenario sc = model::Scenario::load(kRoot + "/config/scenarios/iss_two_walls.yaml");
    sc.applyProfile(kRoot + "/config/profiles/" + profile + ".yaml");
    sc.actuator = model::ActuatorUncertainty();
    sc.seed = seed;
    return sc;
  }
  model::Scenario sc_;
  sim::Simulator sim_;
  estimator::EstimatorSettings es_;
  estimator::Estimator main_;
  std::unique_ptr<estimator::Estimator> probe_;
  double probe_start_{0.0};
  sim::SensorSample last_;
};

// Plans from the chosen estimator with Gamma = gamma, flies the plan open loop, returns the outcome.
bool planAndFly(Loop* loop, local_planner::LocalPlanner* lp, bool probe, const model::Theta& gamma, unsigned seed,
                int index, PlanOutcome* o) {
  const model::Scenario& sc = loop->scenario();
  const estimator::EstimateSnapshot snap = loop->snapshot(probe);
  const double t0 = loop->time();
  const model::State x0 = loop->stateEstimate(probe);
  // Reference: hold where the plan starts (the plan's own excitation is what is measured).
  local_planner::ReferenceTrajectory ref;
  const model::State hold = model::makeState(x0.segment<3>(model::kPos), Vec3::Zero(), sc.start.world_q_body, Vec3::Zero());
  ref.add(t0, hold);
  ref.add(t0 + 1000.0, hold);
  local_planner::PlanRequest req;
  req.t0_s = t0;
  req.x0 = x0;
  req.theta_hat = snap.theta;
  req.covariance = snap.covariance;
  req.reference = &ref;
  req.world = sc.world;
  req.override_gamma = true;
  req.gamma = gamma;
  req.motion_tracked_s = probe ? loop->probeAge() : t0;
  const local_planner::LocalPlan plan = lp->plan(req);
  EXPECT_TRUE(local_planner::hasPlan(plan.status)) << local_planner::toString(plan.status) << ": " << plan.message;
  if (!local_planner::hasPlan(plan.status)) return false;
  const double dt = 1.0 / sim::SimSettings().sensor_rate_hz;
  const int steps = static_cast<int>(std::lround(plan.dt_s * static_cast<double>(plan.u.size()) / dt));
  for (int s = 0; s < steps; ++s) {
    const double tau = (loop->time() - t0) / plan.dt_s;
    const size_t k = std::min(plan.u.size() - 1, static_cast<size_t>(std::max(0.0, std::floor(tau + 1e-9))));
    loop->step(plan.u[k]);
  }
  const estimator::EstimateSnapshot fin = loop->snapshot(probe);
  o->from_wrong_prior = !probe;
  o->theta_hat = snap.theta;
  o->prior_variance = snap.covariance.diagonal();
  o->predicted = plan.predicted_variance;
  o->achieved = fin.covariance.diagonal();
  o->theta_true = sc.robot.params.theta();
  std::printf("seed %u plan %d (%s) t0 %5.1f %-17s theta_hat [%.3f %.4f %.4f %.4f] -> [%.3f %.4f %.4f %.4f]\n", seed,
              index, probe ? "probe estimator" : "mission estimator, scenario prior", t0,
              local_planner::toString(plan.status), snap.theta(0), snap.theta(1), snap.theta(2), snap.theta(3),
              fin.theta(0), fin.theta(1), fin.theta(2), fin.theta(3));
  for (int p = 0; p < 4; ++p) {
    std::printf("   %-3s prior %.3e predicted %.3e achieved %.3e  achieved/predicted %.3f\n",
                p == 0 ? "m" : p == 1 ? "Ixx" : p == 2 ? "Iyy" : "Izz", o->prior_variance(p), o->predicted(p),
                o->achieved(p), o->achieved(p) / o->predicted(p));
  }
  return true;
}

// One seed: the mission's start (20 s hold, then a plan from the estimator at the scenario's
// deliberately wrong prior), then `probes` plans each made and flown like the mission's first
// one, from a probe estimator started 20 s before it (hold) with its prior mean at the mission
// estimator's current estimate and the scenario's prior variance.
std::vector<PlanOutcome> fly(unsigned int seed, const model::Theta& gamma, int probes, const std::string& profile) {
  Loop loop(seed, profile);
  const model::Scenario& sc = loop.scenario();
  local_planner::LocalPlannerSettings ls =
      local_planner::LocalPlannerSettings::load(kRoot + "/config/local_planner.yaml", sc.robot);
  ls.wall_time_budget_s = 1e6;  // the outcome must not depend on this machine's load (or emulation's)
  local_planner::LocalPlanner lp(ls, loop.settings().measurementModel());
  std::vector<PlanOutcome> out;
  loop.hold(sc.hold_before_plan_s, sc.start.position_world, sc.start.world_q_body);
  PlanOutcome o;
  if (!planAndFly(&loop, &lp, false, gamma, seed, 0, &o)) return out;
  out.push_back(o);
  for (int i = 1; i <= probes; ++i) {
    // Come to rest first, so that the probe's hold starts like the mission's (at rest).
    loop.hold(10.0, loop.position(), sc.start.world_q_body);
    loop.startProbe(loop.snapshot(false).theta);
    loop.hold(sc.hold_before_plan_s, loop.position(), sc.start.world_q_body);
    if (!planAndFly(&loop, &lp, true, gamma, seed, i, &o)) break;
    out.push_back(o);
  }
  return out;
}

// Medians over the plans selected (first plans or probe plans; with `informative_only` only
// those whose predicted information on the parameter at least equals its prior information,
// i.e. predicted variance <= prior / 2, counted in *count); prints the variance ratio and the
// information-gain ratio.
model::Theta report(const std::vector<PlanOutcome>& all, bool wrong_prior, bool informative_only, const char* label,
                    Eigen::Vector4i* count = nullptr, model::Theta* corrected_median = nullptr) {
  const char* names[4] = {"m", "Ixx", "Iyy", "Izz"};
  model::Theta med = model::Theta::Zero();
  if (count) count->setZero();
  for (int p = 0; p < 4; ++p) {
    std::vector<double> r, gain, corrected;
    for (const auto& o : all) {
      if (o.from_wrong_prior != wrong_prior) continue;
      if (informative_only && !(o.predicted(p) <= 0.5 * o.prior_variance(p))) continue;
      r.push_back(o.achieved(p) / o.predicted(p));
      corrected.push_back(o.correctedRatio(p));
      gain.push_back((1.0 / o.achieved(p) - 1.0 / o.prior_variance(p)) / (1.0 / o.predicted(p) - 1.0 / o.prior_variance(p)));
    }
    if (count) (*count)(p) = static_cast<int>(r.size());
    if (r.empty()) continue;
    med(p) = median(r);
    std::printf("%s: %-3s achieved/predicted variance median %.3f (min %.3f, max %.3f, %zu plans); information gained "
                "achieved/predicted median %.3f; variance ratio with the prediction at the true theta median %.3f "
                "(min %.3f, max %.3f)\n",
                label, names[p], med(p), *std::min_element(r.begin(), r.end()), *std::max_element(r.begin(), r.end()),
                r.size(), median(gain), median(corrected), *std::min_element(corrected.begin(), corrected.end()),
                *std::max_element(corrected.begin(), corrected.end()));
    if (corrected_median) (*corrected_median)(p) = median(corrected);
  }
  return med;
}

std::vector<PlanOutcome> flySeeds(const model::Theta& gamma, int probes, const std::string& profile = "benign") {
  std::vector<PlanOutcome> all;
  for (unsigned int seed = 1; seed <= 3; ++seed) {
    const auto o = fly(seed, gamma, probes, profile);
    all.insert(all.end(), o.begin(), o.end());
  }
  return all;
}

}  // namespace

// The probe plans (9: 3 seeds x 3) that are informative for a parameter are asserted: their
// prediction is well below the prior, so the ratio says something about the measurement model
// and not only about the prior. The mission's first plans are printed: their estimate is the
// scenario's wrong prior (15 kg, 0.1 kg m^2) and F depends on theta (F_mm ~ 1/m^4 for the
// accelerometer), so their mass prediction is off by about (m / m_hat)^4 = 0.17 whatever the
// measurement model (the estimator's own linearisation point moves to the truth in the plan).
TEST(InformationPrediction, ExcitingPlansPredictTheEstimatorsVariance) {
  const std::vector<PlanOutcome> all = flySeeds((model::Theta() << 50.0, 20.0, 20.0, 20.0).finished(), 3);
  ASSERT_GE(all.size(), 10u);
  report(all, true, false, "Gamma [50 20 20 20], first plan at the scenario prior");
  report(all, false, false, "Gamma [50 20 20 20], probe plans, all");
  Eigen::Vector4i n;
  model::Theta corrected;
  const model::Theta med = report(all, false, true, "Gamma [50 20 20 20], probe plans, informative", &n, &corrected);
  for (int p = 0; p < 4; ++p) {
    EXPECT_GE(n(p), 5) << "too few informative plans for parameter " << p;
    EXPECT_GE(med(p), 0.5) << "parameter " << p;
    EXPECT_LE(med(p), 2.0) << "parameter " << p;
    // With the prediction moved to the true theta the scatter of the estimate is gone: what is
    // left is the measurement model itself.
    EXPECT_GE(corrected(p), 0.67) << "parameter " << p;
    EXPECT_LE(corrected(p), 1.5) << "parameter " << p;
  }
}

// Without information weighting the plans only hold the pose: little information is predicted
// and the estimator must not gain much more either (the variance stays near the prior on both
// sides; a consistency check, weaker than the one above). Checked with the prediction moved to the
// true theta, as for the flight profile below: with Gamma 0 nothing is planned to excite the
// inertias, so how far theta_hat is from the truth when a probe plan is made is left to the
// solver's choice among near-equal holding plans, and the raw ratio carries (theta / theta_hat)^4.
// Measured (2 seeds, 6 probe plans, medians for m, Ixx, Iyy, Izz): Ipopt raw 0.70, 1.06, 1.11,
// 0.56, at the true theta 0.75, 1.47, 1.22, 0.59; the structured solver raw 0.70, 0.44, 0.17, 0.43
// (seed 1's first probe plan starts from Iyy_hat 0.146, with Ipopt 0.180), at the true theta
// 0.75, 1.24, 1.08, 0.63.
TEST(InformationPrediction, HoldingPlansPredictTheEstimatorsVariance) {
  const std::vector<PlanOutcome> all = flySeeds(model::Theta::Zero(), 2);
  ASSERT_GE(all.size(), 7u);
  report(all, true, false, "Gamma 0, first plan at the scenario prior");
  model::Theta corrected;
  report(all, false, false, "Gamma 0, probe plans", nullptr, &corrected);
  for (int p = 0; p < 4; ++p) {
    EXPECT_GE(corrected(p), 0.5) << "parameter " << p;
    EXPECT_LE(corrected(p), 2.0) << "parameter " << p;
  }
}

// The flight profile (16x the gyro noise): the estimate at each probe plan is less accurate, and
// every channel's information scales as theta^-4 at the planned estimate, so the raw ratio
// scatters more (printed). The measurement model itself, the ratio with the prediction moved to
// the true theta, must still hold.
TEST(InformationPrediction, FlightProfileMeasurementModelHolds) {
  const std::vector<PlanOutcome> all = flySeeds((model::Theta() << 50.0, 20.0, 20.0, 20.0).finished(), 3, "flight");
  ASSERT_GE(all.size(), 10u);
  Eigen::Vector4i n;
  model::Theta corrected;
  report(all, false, true, "flight profile, Gamma [50 20 20 20], probe plans, informative", &n, &corrected);
  for (int p = 0; p < 4; ++p) {
    EXPECT_GE(n(p), 5) << "too few informative plans for parameter " << p;
    EXPECT_GE(corrected(p), 0.67) << "parameter " << p;
    EXPECT_LE(corrected(p), 1.5) << "parameter " << p;
  }
}
