#pragma once
/// \file
/// The estimator core used by the node: input validation, a time-ordered event buffer and the
/// augmented-state EKF (ekf.h).
///
/// Odometry, IMU and applied-wrench samples may arrive out of order. Each is checked (finite,
/// unit quaternion, not older than what was already processed, not a duplicate, no clock jump)
/// and inserted by stamp. An event is processed once it is reorderWindow() older than the newest
/// stamp received (or on flush()), so delivery shuffled within the window gives exactly the result
/// of ordered delivery. The window is `buffer_window_s` plus the recent peak of the observed
/// lateness (how far behind the newest stamp a sample arrives: a stream on a slower link), at most
/// `buffer_max_window_s`: a stream that lags the others by a steady latency is processed in order
/// instead of being refused as too old. At equal stamps measurements are processed before a wrench change: a
/// sample at t was produced under the wrench held up to t.
/// A wrench change takes effect at its own stamp: the prediction to the next measurement
/// integrates piecewise over every wrench segment in between.
/// A measurement is processed on a copy of the filter; a gated one is discarded with that copy,
/// so it never changes the estimate.
///
/// Not thread-safe (the node calls it from one callback queue). No allocation after construction.
#include <cstdint>
#include <string>
#include <vector>

#include "rattle/estimator/ekf.h"
#include "rattle/estimator/settings.h"

namespace rattle {
namespace estimator {

/// Outcome of handing one input to the estimator.
enum class InputStatus {
  kAccepted,     ///< buffered
  kNonFinite,    ///< NaN or Inf in a value or the stamp
  kInvalid,      ///< e.g. a quaternion far from unit norm
  kTooOld,       ///< stamp at or before what was already processed (older than the buffer window)
  kDuplicate,    ///< same stream and stamp already received
  kClockJump,    ///< stamp too far ahead of the newest one (non-monotonic clock)
};
const char* toString(InputStatus s);

enum class Health { kOk, kDegraded, kReset };

/// Counts since construction (reset() keeps them).
struct EstimatorCounters {
  uint64_t odom_used{0}, imu_used{0}, wrench_used{0};
  uint64_t odom_gated{0}, imu_gated{0}, numerical_failures{0};
  uint64_t imu_before_init{0};  ///< IMU samples processed before the first odometry (not used)
  uint64_t rejected_non_finite{0}, rejected_invalid{0}, rejected_too_old{0}, rejected_duplicate{0};
  uint64_t rejected_clock_jump{0};
  uint64_t resyncs{0}, resets{0}, forced_releases{0}, resumes{0};
  uint64_t inputsRejected() const {
    return rejected_non_finite + rejected_invalid + rejected_too_old + rejected_duplicate + rejected_clock_jump;
  }
  uint64_t measurementsUsed() const { return odom_used + imu_used; }
  uint64_t measurementsRejected() const { return odom_gated + imu_gated + numerical_failures; }
};

/// What the node publishes.
struct EstimateSnapshot {
  double t{0.0};  ///< s, stamp of the last processed measurement
  model::Theta theta;  ///< [m (kg), Ixx, Iyy, Izz (kg m^2)]
  model::Mat4 covariance;  ///< of theta, SI units squared
  Health health{Health::kReset};
  std::string health_reason;
  bool motion_initialised{false};
};

class Estimator {
 public:
  /// Throws model::ConfigError if the settings are invalid.
  explicit Estimator(const EstimatorSettings& settings);

  InputStatus addOdometry(const OdomMeasurement& z);
  InputStatus addImu(const ImuMeasurement& z);
  /// Applied (post-saturation) body wrench [F_body, tau_body] in effect from t on.
  InputStatus addWrench(double t, const model::Input& u_body);

  /// Processes every buffered event (end of a log, or before reading a final estimate).
  void flush();
  /// Back to the prior; clears the buffer.
  void reset();
  /// Keeps theta and its covariance but restarts the time base (after the clock jumped):
  /// clears the buffer and re-initialises the motion from the next odometry.
  void resync();

  /// Continues from an estimate published earlier (a restarted node's checkpoint): theta and its
  /// covariance replace the prior, the buffer is cleared and the motion re-initialises from the
  /// next odometry. False (nothing changed) when the estimate is invalid (see ParameterEkf).
  bool resume(const model::Theta& theta, const model::Mat4& cov_theta, double t);

  EstimateSnapshot snapshot() const;
  const ParameterEkf& filter() const { return main_.ekf; }

  /// The motion state at t for the controllers and planners, with no delivery latency: the filter
  /// with every accepted event up to t applied (also those still held in the delivery buffer), then
  /// predicted to t with the wrench in effect. False (x untouched) before the motion is initialised.
  /// The position is propagated, not estimated (see ParameterEkf). Costs one extra filter update
  /// per event when events arrive in order; an event older than the newest one makes the next call
  /// replay the buffer.
  bool motionEstimate(double t, model::State* x);
  const EstimatorCounters& counters() const { return counters_; }
  /// Last NIS of each block (for consistency checks); NaN before the first update.
  double lastOdomNis() const { return last_odom_nis_; }
  double lastImuNis() const { return last_imu_nis_; }
  size_t buffered() const { return buffer_.size(); }
  /// s, the current reorder window: buffer_window_s + the lateness peak, at most buffer_max_window_s.
  double reorderWindow() const;
  /// s, the decaying peak of the observed lateness the window follows.
  double latenessPeak() const { return lateness_peak_; }
  /// s, the largest lateness observed since construction (also of samples refused as too old).
  double maxLateness() const { return max_lateness_; }

 private:
  enum class Type : uint8_t { kOdom = 0, kImu = 1, kWrench = 2 };
  struct Event {
    double t;
    Type type;
    OdomMeasurement odom;
    ImuMeasurement imu;
    model::Input wrench;
  };
  struct WrenchChange {
    double t;
    model::Input u;
  };
  /// A filter with the wrench changes it has not predicted through yet.
  struct Track {
    explicit Track(const EstimatorSettings& s) : ekf(s), candidate(s) {}
    ParameterEkf ekf;
    ParameterEkf candidate;              ///< scratch copy for an update that may be rejected
    std::vector<WrenchChange> pending;   ///< wrench changes after ekf.time(), in order
    model::Input u_current{model::Input::Zero()};  ///< wrench in effect at ekf.time()
  };
  enum class Outcome { kWrench, kInitialised, kBeforeInit, kAccepted, kGated, kFailed };
  /// Processes one event on a track (the released stream, or the zero-latency twin).
  static Outcome apply(Track* tr, const Event& ev, UpdateResult* result);

  /// Processing order: by stamp, then measurements before a wrench change.
  static bool before(const Event& a, const Event& b) { return a.t < b.t || (a.t == b.t && a.type < b.type); }
  InputStatus admit(double t, Type type, bool finite, bool valid, Event* ev);
  void releaseUpTo(double t);
  void noteLateness(double lateness);
  void process(const Event& ev);
  /// Predicts `cand` to t through the track's pending wrench changes; returns the wrench in effect at t.
  static model::Input predictThrough(const Track& tr, ParameterEkf* cand, double t, size_t* consumed);
  static void commit(Track* tr, size_t consumed, const model::Input& u_at_t);
  void noteOutcome(bool rejected);
  /// Brings the twin to the released track plus every buffered event.
  void rebuildTwin();

  EstimatorSettings settings_;
  Track main_;                          ///< the events released from the buffer, in stamp order
  Track twin_;                          ///< main_ plus the buffered events (what motionEstimate reads)
  bool twin_valid_{false};
  double twin_last_t_{-1e300};          ///< stamp of the newest event the twin has processed
  ParameterEkf predict_scratch_;        ///< motionEstimate's prediction to the query time
  std::vector<Event> buffer_;           ///< sorted by (t, type)
  double newest_{0.0};
  bool have_newest_{false};
  double released_until_{-1e300};
  double lateness_peak_{0.0};  ///< s, decays with settings_.lateness_memory_s of stamp time
  double max_lateness_{0.0};   ///< s
  int consecutive_jumps_{0};
  int consecutive_too_old_{0};
  bool just_reset_{true};
  double reject_rate_{0.0};  ///< exponential average of the gated fraction
  double last_odom_nis_;
  double last_imu_nis_;
  EstimatorCounters counters_;
};

/// The state the controllers and planners act on at an odometry sample, as on the robot: the
/// estimator's motion (v_world, q_world_body, omega_body) at the sample's stamp with the sample's
/// measured position r_world (propagated, not estimated, by the filter); the sample itself until
/// the estimator tracks the motion.
model::State navigationState(Estimator* est, const model::Vec3& r_world, const OdomMeasurement& z);

}  // namespace estimator
}  // namespace rattle
