#include "rattle/estimator/estimator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace rattle {
namespace estimator {

namespace {
constexpr size_t kMaxPendingWrenches = 64;
constexpr double kRejectRateAlpha = 0.02;  // ~50-sample memory of the gated fraction

bool finite3(const model::Vec3& v) { return v.allFinite(); }
}  // namespace

const char* toString(InputStatus s) {
  switch (s) {
    case InputStatus::kAccepted: return "accepted";
    case InputStatus::kNonFinite: return "NaN or Inf value or stamp";
    case InputStatus::kInvalid: return "invalid value (quaternion not of unit norm)";
    case InputStatus::kTooOld: return "stamp older than the buffer window (already processed)";
    case InputStatus::kDuplicate: return "duplicate stamp on the same stream";
    case InputStatus::kClockJump: return "stamp jumps too far ahead (non-monotonic clock)";
  }
  return "unknown";
}

Estimator::Estimator(const EstimatorSettings& settings)
    : settings_(settings),
      main_(settings),
      twin_(settings),
      predict_scratch_(settings),
      last_odom_nis_(std::numeric_limits<double>::quiet_NaN()),
      last_imu_nis_(std::numeric_limits<double>::quiet_NaN()) {
  buffer_.reserve(2 * static_cast<size_t>(settings_.buffer_capacity) + 1);
  main_.pending.reserve(kMaxPendingWrenches + 1);
  twin_.pending.reserve(kMaxPendingWrenches + 1);
}

InputStatus Estimator::addOdometry(const OdomMeasurement& z) {
  Event ev;
  ev.odom = z;
  const bool finite = std::isfinite(z.t) && z.q_world_body.coeffs().allFinite() && finite3(z.v_world) &&
                      finite3(z.omega_body);
  return admit(z.t, Type::kOdom, finite, finite && model::isUnitQuaternion(z.q_world_body), &ev);
}

InputStatus Estimator::addImu(const ImuMeasurement& z) {
  Event ev;
  ev.imu = z;
  const bool finite = std::isfinite(z.t) && finite3(z.omega_body) && finite3(z.accel_body);
  return admit(z.t, Type::kImu, finite, true, &ev);
}

InputStatus Estimator::addWrench(double t, const model::Input& u_body) {
  Event ev;
  ev.wrench = u_body;
  return admit(t, Type::kWrench, std::isfinite(t) && u_body.allFinite(), true, &ev);
}

InputStatus Estimator::admit(double t, Type type, bool finite, bool valid, Event* ev) {
  if (!finite) {
    ++counters_.rejected_non_finite;
    return InputStatus::kNonFinite;
  }
  if (!valid) {
    ++counters_.rejected_invalid;
    return InputStatus::kInvalid;
  }
  if (have_newest_ && t < newest_) noteLateness(newest_ - t);
  if (t <= released_until_) {
    // A persistent run of old stamps means the clock went back (e.g. a restarted simulation).
    if (++consecutive_too_old_ < settings_.resync_after_jumps) {
      ++counters_.rejected_too_old;
      return InputStatus::kTooOld;
    }
    resync();
  } else if (have_newest_ && t > newest_ + settings_.max_forward_jump_s) {
    if (++consecutive_jumps_ < settings_.resync_after_jumps) {
      ++counters_.rejected_clock_jump;
      return InputStatus::kClockJump;
    }
    resync();
  }
  consecutive_too_old_ = 0;
  consecutive_jumps_ = 0;

  ev->t = t;
  ev->type = type;
  auto pos = std::upper_bound(buffer_.begin(), buffer_.end(), *ev, &Estimator::before);
  if (pos != buffer_.begin() && (pos - 1)->t == t && (pos - 1)->type == type) {
    ++counters_.rejected_duplicate;
    return InputStatus::kDuplicate;
  }
  if (buffer_.size() >= static_cast<size_t>(settings_.buffer_capacity)) {
    // Full: process the oldest event now (it is older than everything else held).
    ++counters_.forced_releases;
    const Event oldest = buffer_.front();
    buffer_.erase(buffer_.begin());
    released_until_ = oldest.t;
    process(oldest);
    pos = std::upper_bound(buffer_.begin(), buffer_.end(), *ev, &Estimator::before);
    if (t <= released_until_) {
      ++counters_.rejected_too_old;
      return InputStatus::kTooOld;
    }
  }
  const bool in_order = pos == buffer_.end();
  buffer_.insert(pos, *ev);
  if (!have_newest_ || t > newest_) {
    // The lateness peak decays with the stamp time that passes.
    if (have_newest_) lateness_peak_ *= std::exp(-(t - newest_) / settings_.lateness_memory_s);
    newest_ = t;
  }
  have_newest_ = true;
  releaseUpTo(newest_ - reorderWindow());
  // The twin follows every event at once while they come in order; otherwise it is rebuilt.
  if (twin_valid_ && in_order && t >= twin_last_t_) {
    UpdateResult ignored;
    apply(&twin_, *ev, &ignored);
    twin_last_t_ = t;
  } else {
    twin_valid_ = false;
  }
  return InputStatus::kAccepted;
}

void Estimator::noteLateness(double lateness) {
  // A sample later than the largest window could never be processed in order: it does not widen it.
  if (lateness <= settings_.buffer_max_window_s) lateness_peak_ = std::max(lateness_peak_, lateness);
  max_lateness_ = std::max(max_lateness_, lateness);
}

double Estimator::reorderWindow() const {
  return std::min(settings_.buffer_max_window_s, settings_.buffer_window_s + lateness_peak_);
}

void Estimator::releaseUpTo(double t) {
  size_t n = 0;
  while (n < buffer_.size() && buffer_[n].t <= t) {
    released_until_ = buffer_[n].t;
    process(buffer_[n]);
    ++n;
  }
  if (n > 0) buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n));
}

void Estimator::flush() { releaseUpTo(std::numeric_limits<double>::infinity()); }

model::Input Estimator::predictThrough(const Track& tr, ParameterEkf* cand, double t, size_t* consumed) {
  double tc = cand->time();
  model::Input u = tr.u_current;
  size_t i = 0;
  for (; i < tr.pending.size() && tr.pending[i].t <= t; ++i) {
    cand->predict(u, tr.pending[i].t - tc);
    tc = tr.pending[i].t;
    u = tr.pending[i].u;
  }
  cand->predict(u, t - tc);
  cand->setTime(std::max(t, cand->time()));
  *consumed = i;
  return u;
}

void Estimator::commit(Track* tr, size_t consumed, const model::Input& u_at_t) {
  tr->ekf = tr->candidate;
  tr->u_current = u_at_t;
  tr->pending.erase(tr->pending.begin(), tr->pending.begin() + static_cast<std::ptrdiff_t>(consumed));
}

void Estimator::noteOutcome(bool rejected) {
  reject_rate_ = (1.0 - kRejectRateAlpha) * reject_rate_ + (rejected ? kRejectRateAlpha : 0.0);
}

Estimator::Outcome Estimator::apply(Track* tr, const Event& ev, UpdateResult* result) {
  switch (ev.type) {
    case Type::kWrench: {
      if (!tr->ekf.motionInitialised()) {
        tr->u_current = ev.wrench;
        return Outcome::kWrench;
      }
      tr->pending.push_back({ev.t, ev.wrench});
      if (tr->pending.size() >= kMaxPendingWrenches) {
        tr->candidate = tr->ekf;
        size_t consumed = 0;
        const model::Input u = predictThrough(*tr, &tr->candidate, ev.t, &consumed);
        commit(tr, consumed, u);
      }
      return Outcome::kWrench;
    }
    case Type::kOdom:
    case Type::kImu: {
      if (!tr->ekf.motionInitialised()) {
        if (ev.type == Type::kImu) return Outcome::kBeforeInit;
        tr->ekf.initialiseMotion(ev.odom);
        return Outcome::kInitialised;
      }
      tr->candidate = tr->ekf;
      size_t consumed = 0;
      const model::Input u = predictThrough(*tr, &tr->candidate, ev.t, &consumed);
      *result = ev.type == Type::kOdom ? tr->candidate.updateOdometry(ev.odom) : tr->candidate.updateImu(ev.imu, u);
      if (result->status == UpdateStatus::kAccepted) {
        commit(tr, consumed, u);
        return Outcome::kAccepted;
      }
      return result->status == UpdateStatus::kGated ? Outcome::kGated : Outcome::kFailed;
    }
  }
  return Outcome::kFailed;
}

void Estimator::process(const Event& ev) {
  UpdateResult r;
  const Outcome o = apply(&main_, ev, &r);
  const bool odom = ev.type == Type::kOdom;
  switch (o) {
    case Outcome::kWrench: ++counters_.wrench_used; return;
    case Outcome::kBeforeInit: ++counters_.imu_before_init; return;
    case Outcome::kInitialised:
      ++counters_.odom_used;
      just_reset_ = false;
      return;
    case Outcome::kAccepted:
      ++(odom ? counters_.odom_used : counters_.imu_used);
      just_reset_ = false;
      break;
    case Outcome::kGated: ++(odom ? counters_.odom_gated : counters_.imu_gated); break;
    case Outcome::kFailed: ++counters_.numerical_failures; break;
  }
  (odom ? last_odom_nis_ : last_imu_nis_) = r.nis;
  noteOutcome(o != Outcome::kAccepted);
}

void Estimator::rebuildTwin() {
  twin_.ekf = main_.ekf;
  twin_.pending = main_.pending;
  twin_.u_current = main_.u_current;
  twin_last_t_ = released_until_;
  for (const Event& ev : buffer_) {
    UpdateResult ignored;
    apply(&twin_, ev, &ignored);
    twin_last_t_ = ev.t;
  }
  twin_valid_ = true;
}

bool Estimator::motionEstimate(double t, model::State* x) {
  if (!twin_valid_) rebuildTwin();
  if (!twin_.ekf.motionInitialised() || !std::isfinite(t)) return false;
  predict_scratch_ = twin_.ekf;
  size_t consumed = 0;
  if (t > predict_scratch_.time()) predictThrough(twin_, &predict_scratch_, t, &consumed);
  *x = predict_scratch_.state().x;
  return true;
}

void Estimator::reset() {
  // The wrench in effect stays known: fold the pending changes into it.
  if (!main_.pending.empty()) main_.u_current = main_.pending.back().u;
  main_.pending.clear();
  main_.ekf.reset();
  twin_valid_ = false;
  just_reset_ = true;
  reject_rate_ = 0.0;
  ++counters_.resets;
}

void Estimator::resync() {
  if (!main_.pending.empty()) main_.u_current = main_.pending.back().u;
  main_.pending.clear();
  buffer_.clear();
  main_.ekf.forgetMotion();
  twin_valid_ = false;
  have_newest_ = false;
  released_until_ = -std::numeric_limits<double>::infinity();
  lateness_peak_ = 0.0;
  consecutive_jumps_ = 0;
  consecutive_too_old_ = 0;
  ++counters_.resyncs;
}

bool Estimator::resume(const model::Theta& theta, const model::Mat4& cov_theta, double t) {
  ParameterEkf resumed = main_.ekf;
  if (!resumed.resumeParameters(theta, cov_theta, t)) return false;
  resync();
  --counters_.resyncs;  // a resume, not a clock discontinuity
  main_.ekf = resumed;
  twin_valid_ = false;
  just_reset_ = false;
  reject_rate_ = 0.0;
  ++counters_.resumes;
  return true;
}

EstimateSnapshot Estimator::snapshot() const {
  EstimateSnapshot s;
  s.t = main_.ekf.time();
  s.theta = main_.ekf.theta();
  s.covariance = main_.ekf.thetaCovariance();
  s.motion_initialised = main_.ekf.motionInitialised();
  if (just_reset_) {
    s.health = Health::kReset;
    s.health_reason = "at the prior (reset, no measurement used yet)";
  } else if (reject_rate_ > settings_.degraded_reject_fraction) {
    std::ostringstream os;
    os << static_cast<int>(std::lround(100.0 * reject_rate_)) << " % of recent measurements gated";
    s.health = Health::kDegraded;
    s.health_reason = os.str();
  } else if (!s.motion_initialised) {
    s.health = Health::kDegraded;
    s.health_reason = "waiting for odometry (time base re-synchronised)";
  } else {
    s.health = Health::kOk;
  }
  return s;
}

model::State navigationState(Estimator* est, const model::Vec3& r_world, const OdomMeasurement& z) {
  model::State x;
  if (est->motionEstimate(z.t, &x)) {
    x.segment<3>(model::kPos) = r_world;
    return x;
  }
  return model::makeState(r_world, z.v_world, z.q_world_body, z.omega_body);
}

}  // namespace estimator
}  // namespace rattle
