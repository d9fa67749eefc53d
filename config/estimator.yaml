# Settings of rattle_estimator (augmented-state EKF of motion and theta = [m, Ixx, Iyy, Izz]).
# Every field is required. SI units. When the node is given ~scenario, the prior and the noise
# levels below are replaced by the scenario's (estimator_prior, sensor_noise, process_noise).

prior:
  theta: [15.0, 0.1, 0.1, 0.1]            # [kg, kg m^2 x3], the flight code's prior
  variance: [15.0, 0.005, 0.005, 0.005]   # [kg^2, (kg m^2)^2 x3]

process_noise:                            # white-noise power spectral densities
  force_psd: [1.6e-10, 1.6e-10, 1.6e-10]  # N^2 s, unmodelled body force (1e-4 N held 16 ms)
  torque_psd: [1.6e-12, 1.6e-12, 1.6e-12] # N^2 m^2 s, unmodelled body torque (1e-5 N m held 16 ms)
  log_theta_psd: [0.0, 0.0, 0.0, 0.0]     # 1/s, random walk of log(theta); 0 = constant parameters

measurement_noise:                        # standard deviations
  attitude_sigma: 1.0e-3                  # rad, odometry attitude (small angle, per axis)
  velocity_sigma: 2.2e-3                  # m/s, odometry v_world
  omega_sigma: 1.0e-3                     # rad/s, angular rate omega_body
  accel_sigma: 2.2e-3                     # m/s^2, IMU linear acceleration (body axes)
  rate_hz: 62.5                           # Hz, samples per second of odometry and of the IMU (each)

channels:
  use_odom_omega: false                   # the simulator's odometry and IMU carry the same rate sample
  use_imu_omega: true
  use_imu_accel: true                     # F/m: the strongest information on the mass

gating:
  enabled: true
  probability: 0.9999                     # chi-square quantile of the NIS gate (dof = block size)

buffer:
  window: 0.25                            # s, reorder margin: an event is processed once it is this much
                                          # plus the observed lateness older than the newest stamp
  max_window: 1.0                         # s, largest window (a stream lagging the others by up to 0.75 s,
                                          # e.g. odometry on a 200 ms link, is still processed in order)
  lateness_memory: 10.0                   # s, time constant of the observed lateness peak (stamp time)
  capacity: 512                           # events
  max_forward_jump: 2.0                   # s, a stamp further ahead of the newest is a clock jump
  resync_after_jumps: 20                  # consecutive clock-jump / too-old samples before re-synchronising

integration:
  max_step: 0.02                          # s, longest RK4 step of the prediction

health:
  degraded_reject_fraction: 0.2           # DEGRADED above this recent gated fraction

node:
  publish_rate_hz: 10.0                   # Hz, estimate publication (latched)
