#pragma once
/// \file
/// The NLP's starting point. Warm: the previous solution and multipliers shifted by
/// round(elapsed / dt) <= N/2 steps, the states re-simulated from the actual state with the shifted
/// inputs (so the guess satisfies the dynamics), sensitivities and the Fisher total recomputed.
/// Cold: the roll-out of a saturated PD tracker of the reference plus an excitation chosen by a
/// coordinate search on the NLP objective (plus a penalty on exceeded velocity and rate bounds).
#include <vector>

#include "rattle/local_planner/planner_nlp.h"
#include "rattle/model/world.h"

namespace rattle {
namespace local_planner {

/// The previous plan's final iterate and multipliers, kept to warm-start the next plan.
struct WarmStart {
  double t0_s{0.0};
  int num_obstacles{0};
  PrimalDual point;
};

/// Steps by which `warm` is shifted to start the plan of `p` at t0_s, or -1 for a cold start (no
/// usable warm start, a different layout, or a shift < 0 or > N/2: with little overlap left, e.g.
/// the periodic replan after T_l = N dt, the shifted solution and its multipliers are a worse start
/// than the cold guess).
int warmShift(const WarmStart* warm, double t0_s, const NlpProblem& p);

/// The starting point for `nlp` (the problem prepared for this plan): shifted from `warm` when
/// shift >= 0 (with multipliers), else the cold guess (primal only). `force_ball_n` bounds the cold
/// excitation's force amplitude; `obstacles` (in the order of the problem's) give the separating
/// directions: the outward unit normal at each node, or, in a warm start with
/// `shift_directions`, the previous solution's direction wherever it still separates the node's
/// position with the clearance (the structured solver's choice; Ipopt's warm starts do better
/// from the outward normals, measured in the README).
PrimalDual initialGuess(const PlannerNlp& nlp, const WarmStart* warm, int shift, double force_ball_n,
                        const std::vector<model::Ellipsoid>& obstacles, bool shift_directions = true);

}  // namespace local_planner
}  // namespace rattle
