# Robust tube MPC (translation) and attitude control: rattle_tube_mpc. SI units throughout.
# Loaded by rattle::tube_mpc::TubeMpcSettings::load; every field is required and validated.
controller:
  dt: 0.2                      # s, MPC and ancillary step (the node runs the MPC at 1/dt = 5 Hz)
  horizon_steps: 25            # N; N dt = 5 s, the flight code's horizon
  wrench_rate_hz: 62.5         # the held wrench is published at the GNC rate
  world_force_limit: inscribed # inscribed: min(planning_force_max)/sqrt(3) per world axis, never
                               # saturates a body axis at any attitude | body_box: planning_force_max

nominal_weights:               # stage (z - r)' diag(position, velocity) (z - r) + force (v - F_ref)^2
  position: 100.0
  velocity: 5.0
  force: 0.1
  terminal_position: 1000.0
  terminal_velocity: 50.0

ancillary_lqr:                 # K from the discrete LQR of the current model (per axis)
  position: 5.0
  velocity: 2.0
  force: 0.5

disturbance:                   # W: one-step effect of m in [m_hat - k sigma, m_hat + k sigma] at full force
  sigma_multiplier: 2.0        # k (the paper's 95th percentile)
  min_mass: 1.0                # kg, lower clamp of m_hat - k sigma
  force_floor: [5.0e-4, 5.0e-4, 5.0e-4]  # N per world axis, additive process-noise bound
  actuator_error: true         # W also covers the scenario's actuator force error (its simulation profile's
                               # actuator block) at k sigma per world axis: 4.9 mN for the flight profile
  position_floor: 0.0          # m, additive one-step bound (e.g. unmodelled effects)
  velocity_floor: 0.0          # m/s
  on_infeasible: reduce_coverage  # reduce_coverage: largest k' < k that leaves an input (reported) | reject
  min_nominal_force_fraction: 0.1 # the tightened box must keep this fraction of the force limit

mrpi:
  epsilon: 0.005               # Z <= F_inf (+) epsilon W (Rakovic 2005, epsilon relative to W)
  min_update_period: 1.0       # s; estimates arriving faster are applied at this rate

qp:
  max_iterations: 200          # active-set iterations per axis (the feasible iterate is used beyond)

attitude_control:              # tau = plan torque + J_hat (-wn^2 e - 2 zeta wn (omega - omega_ref)) (+ gyroscopic
                               # correction), J_hat = current inertia estimate (rattle_tube_mpc/README.md)
  natural_frequency: 0.4       # rad/s, wn; loop crossover 2.06 wn = 0.82 rad/s, below the local planner's
                               # inertia excitation (periods 1.2-4.8 s: 1.31-5.24 rad/s); at most 0.1 wrench_rate_hz
  damping_ratio: 1.0           # zeta, in [1/sqrt(2), 2]; 1: no overshoot, |S| <= 1 at every frequency
  torque_norm_max: 0.026       # N m, norm cap before the per-axis clip to planning_torque_max (robot file);
                               # >= |planning_torque_max| = 0.015 sqrt(3) so that no torque the planner may plan is cut

inputs:
  odom_timeout: 0.5            # s; older odometry is stale: zero force, hold
  fallback_to_global_plan: true  # track rattle/global_plan while no local plan has arrived
  plan_alignment_max_delay: 5.0  # s; a local plan arrives a solve time plus the link latency after its
                                 # start: it is delayed by up to this much to match the robot's state on
                                 # arrival (a robot that held meanwhile starts it then); 0: never
  plan_alignment_velocity_weight: 1.0  # s, velocity error weight against the position error in that match
