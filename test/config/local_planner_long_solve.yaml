# Test-only copy of config/local_planner.yaml for test/local_planner_async.test: the tolerances
# cannot be reached, so every solve runs to its wall-clock budget (the same on any machine) and the
# test can send inputs while a solve is certainly in flight. Everything else as the flight config.
# Every field is required; a bad value stops start-up with an error naming this file and the field.
horizon:
  steps: 40            # N
  dt: 0.3              # s (horizon N dt = 12 s)
weights:               # diagonal Q on the error against the global plan, R on the inputs
  position: [10.0, 10.0, 10.0]      # 1/m^2
  velocity: [5.0, 5.0, 5.0]         # 1/(m/s)^2
  attitude: [1.0, 1.0, 1.0, 1.0]    # on q_world_body - q_ref, (w, x, y, z)
  omega: [1.0, 1.0, 1.0]            # 1/(rad/s)^2
  force: [1.0, 1.0, 1.0]            # 1/N^2
  torque: [1.0, 1.0, 1.0]           # 1/(N m)^2
  terminal_scale: 10.0              # Q_N = terminal_scale Q
limits:
  world_force_constraint: world_box  # force and torque boxes come from the robot file (docs/limits.md)
  world_force_fraction: 1.0          # share of the tube's executable world box the plan may use (docs/limits.md:
                                     # 0.9 measured: no safer, astronaut seed 18 touched by 4.3 mm)
  torque_fraction: 1.0
  velocity_max_world: [0.1, 0.1, 0.1]      # m/s at the nodes
obstacles:
  inter_sample_margin: true   # add 0.5 dt (|v_max| + 0.5 dt |F_max| / m): clearance holds between nodes too
  margin: 0.0                 # m, extra clearance beyond the robot radius
  terminal_braking: true      # the last node can still stop an approach outside the clearance (braking as
                              # the start-aware margins assume), so the next plan starts outside it
  support_epsilon: 1.0e-3     # m, smoothing of the support function (conservative by at most this)
information:
  variant: prior_aware        # prior_aware: Gamma' diag((P^-1 + F)^-1) | plain: Gamma' diag((F + reg)^-1)
  plain_regularisation: [0.01, 10.0, 10.0, 10.0]   # plain variant only: [1/kg^2, 1/(kg m^2)^2 x3]
  weighting:                  # CovarWeight (paper, Fig. "algo"); flight values
    alpha: 2.2
    beta: 5.0
    variance_floor: [0.03, 1.0e-4, 1.0e-4, 1.0e-4]   # sigma_n on the variances of [m, Ixx, Iyy, Izz]
    gamma0: [50.0, 20.0, 20.0, 20.0]
solver:
  method: ipopt                # ipopt | structured (config/local_planner.yaml); Ipopt here: this test needs
                              # solves that run to their budget at an unreachable tolerance, which Ipopt does
  barrier: monotone            # structured only: monotone | adaptive
  threads: 1                  # structured only: 1 | 2
  ipopt_fallback: true        # structured only
  max_iterations: 100000
  tolerance: 1.0e-30          # Ipopt tol
  constraint_tolerance: 1.0e-30
  wall_time_budget: 3.0       # s of wall clock per solve; then the best feasible iterate
  exact_hessian: true         # false: limited-memory quasi-Newton (comparison only)
  warm_start: true
  print_level: 0
node:
  replan_period: 12.0         # s: the longest period (N dt): no periodic replan before the test's own replans end
  replan_start: measured      # each solve starts from the test's odometry
  replan_start_max_lag: 1.0   # s (used by replan_start: plan only)
  max_state_age: 1.0
  tube_status_timeout: 1.0
