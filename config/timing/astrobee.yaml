# Timing profile "astrobee": each node on the Astrobee computer it runs on, its compute time scaled
# to that computer, and the deadline there. Under a profile a node holds each result until
# factor x its compute time measured here has passed in ROS (mission) time, so the rest of the graph
# sees the robot's latency at any real-time factor (rattle_model/include/rattle/model/loop_timer.h).
#   roslaunch rattle rattle.launch profile:=astrobee      make demo PROFILE=astrobee
# Fields per node: computer (a key of `computers`), factor (>= 1: emulated / measured compute time),
# deadline (s on that computer; absent: the node's own, from its config, as in this profile). `table_i` is the paper's
# Table I for the layer (replan period, hardware compute time range on orbit; null: not in it),
# shown beside the measured and emulated times in the demo's timing table (summary.json "timing").
#
# How the factors were derived (measured on this host, 2-core AMD EPYC VM, `lscpu`):
#  MLP (Snapdragon 805): a hardware ratio needs the same code on both computers. The flight code's
#    local planner (its ACADO NMPC, N = 40 x 0.3 s) took 1.07 s cold and 0.18-0.20 s warm on this
#    host (measured when the local-planner speed work was filed); Table I gives 2-7 s for the same
#    code on the Snapdragon, on orbit. The two ends match at 2 / 0.19 = 10.5 and 7 / 1.07 = 6.5; the
#    geometric mids give sqrt(2 x 7) / sqrt(0.19 x 1.07) = 3.74 / 0.451 = 8.3, uncertain by about
#    1.3x either way. (An earlier derivation divided Table I by this implementation's own solve time,
#    0.259 s with its solver of the time, giving 14.5; that ratio mixed the code's speed into the
#    computer's and changed with every solver improvement.) One computer, one factor: the global
#    planner and the tube MPC on the MLP take it too. Their emulated times stay well under Table I's
#    0.5-2 s and 0.05-0.2 s: those two layers are cheaper here than in the flight code (a one-shot
#    C++ RRT without the flight code's 10 000 iterations; a 25-step QP per axis), not the computer
#    faster.
#  LLP (i.MX6, Wandboard Quad, Cortex-A9 at 1.0 GHz): not in Table I. Scaled from the MLP by
#    clock x per-clock floating-point speed: Krait 450 at 2.65 GHz (AnandTech's Snapdragon 805
#    preview) against Cortex-A9 at 1.0 GHz, and Geekbench 2 floating point per clock of a dual
#    Krait at 1.5 GHz (2251) against a dual Cortex-A9 at 1.0 GHz (1298, TI OMAP 4430; Tom's
#    Hardware's Snapdragon S4 review): 2.65 x (2251 / 1.5) / 1298 = 3.06; 8.3 x 3.06 = 25.4.
#    The estimator's update (about 35 us here per sample) becomes about 0.9 ms of its 16 ms period.
#  sim: the robot itself (plant, sensors, propulsion): not a computer, never delayed.
profile: astrobee
computers:
  MLP: "Mid-Level Processor: Inforce 6501, Snapdragon 805 (4x Krait 450, 32-bit ARMv7, 2.65 GHz)"
  LLP: "Low-Level Processor: Wandboard, NXP i.MX6 (Cortex-A9, 32-bit ARMv7, 1.0 GHz)"
  plant: "the simulated robot (stands in for the hardware; no compute emulated)"
nodes:  # deadlines: the node's own, from its config (one place), the same on the robot
  sim:            {computer: plant, factor: 1.0}
  estimator:      {computer: LLP, factor: 25.4, table_i: null}   # deadline 1/62.5 s (one sample)
  global_planner: {computer: MLP, factor: 8.3,  table_i: {period: null, compute: [0.5, 2.0]}}  # deadline: time_budget
  local_planner:  {computer: MLP, factor: 8.3,  table_i: {period: 12.0, compute: [2.0, 7.0]}}  # deadline: replan_period
  tube_mpc:       {computer: MLP, factor: 8.3,  table_i: {period: 0.2, compute: [0.05, 0.2]}}  # deadline: dt
