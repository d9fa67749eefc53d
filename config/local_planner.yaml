# Information-aware local planner (rattle_local_planner). SI units; frames world / body.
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
limits:                      # force and torque boxes, angular rate: the robot file's limits (docs/limits.md)
  world_force_constraint: world_box  # world_box: |R(q_k) F_k| <= the tube's executable world limit per axis
                                     # | ball: |F_k| <= its smallest axis | none: body box only
  world_force_fraction: 1.0          # share of the tube's executable world box the plan may use (docs/limits.md:
                                     # 0.9 measured: no safer, astronaut seed 18 touched by 4.3 mm)
  torque_fraction: 0.9               # torque box = this * robot planning_torque_max: the attitude control
                                     # applies the planned torque as feed-forward and adds its feedback, so
                                     # 10 % per axis is left for the feedback (docs/limits.md)
  velocity_max_world: [0.1, 0.1, 0.1]      # m/s at the nodes (at most the robot's max_speed); the angular
                                           # rate at the nodes is the robot's max_angular_rate
obstacles:
  inter_sample_margin: true   # add 0.5 dt (|v_max| + 0.5 dt |F_max| / m): clearance holds between nodes too
  margin: 0.0                 # m, extra clearance beyond the robot radius
  terminal_braking: true      # the last node can still stop an approach outside the clearance (braking as
                              # the start-aware margins assume), so the next plan starts outside it
  support_epsilon: 1.0e-3     # m, smoothing of the support function (conservative by at most this)
information:                 # the measurement model (channels, noise, rate) is the estimator's: config/estimator.yaml + scenario
  variant: prior_aware        # prior_aware: Gamma' diag((P^-1 + F)^-1) | plain: Gamma' diag((F + reg)^-1)
  plain_regularisation: [0.01, 10.0, 10.0, 10.0]   # plain variant only: [1/kg^2, 1/(kg m^2)^2 x3]
  weighting:                  # CovarWeight (paper, Fig. "algo"); flight values. The mode (none | covariance |
                              # fixed) and a fixed Gamma are the scenario's information_weighting block.
    alpha: 2.2
    beta: 5.0
    variance_floor: [0.03, 1.0e-4, 1.0e-4, 1.0e-4]   # sigma_n on the variances of [m, Ixx, Iyy, Izz]
    gamma0: [50.0, 20.0, 20.0, 20.0]
solver:
  method: structured           # structured: our interior-point method with a Riccati recursion over the
                              # stages and the Fisher border | ipopt: Ipopt with MUMPS (the reference); README
  barrier: monotone            # structured only: monotone (Fiacco-McCormick) | adaptive (Mehrotra's probing,
                              # monotone as the fallback); measured in the README
  threads: 1                  # structured only: 1 | 2 (a helper thread evaluates half of the stages'
                              # derivatives; one thread under a timing profile); measured in the README
  ipopt_fallback: true        # structured only: when it fails without a feasible iterate, Ipopt solves the
                              # same problem from the same start in the rest of the budget (README)
  max_iterations: 400
  tolerance: 1.0e-6           # overall NLP error (Ipopt's tol; the structured solver uses the same test)
  constraint_tolerance: 1.0e-6
  wall_time_budget: 4.0       # s of wall clock per solve (a third of T_l); then the best feasible iterate
  exact_hessian: true         # false: limited-memory quasi-Newton (comparison only)
  warm_start: true
  print_level: 0
node:                         # replanning (the ROS node and the in-process runner) and the node's inputs
  replan_period: 12.0         # s between periodic replans (and at each new global plan), 0 < period <= N dt;
                              # live-tunable on the node. N dt (T_l) here; 3.0 (N dt / 4) overlaps the replans
                              # (each warm-started from the previous plan shifted), measured in the README
  replan_start: plan          # plan: from the current plan's state at t0 when the robot is within the tube's
                              # position extents of it, else from the estimate | measured: from the estimate
  replan_start_max_lag: 1.0   # s; with plan: the robot may fly the plan up to this late (the tube places a late
                              # plan where it matches the robot) and the next plan still starts at the plan's
                              # state at t0 (its end, which can brake outside the margins); 0: no lag
  max_state_age: 1.0          # s; older odometry is stale and the plan is skipped
  tube_status_timeout: 1.0    # s; an older tube status no longer limits the plan's world force
