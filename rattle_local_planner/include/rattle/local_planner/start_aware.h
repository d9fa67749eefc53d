#pragma once
/// \file
/// Start-state-aware clearance and bounds: what a plan that must start at the estimated state as it
/// is (inside a margin, or heading into it) can reach per node (see the README).
#include <vector>

#include "rattle/local_planner/planner_nlp.h"
#include "rattle/model/types.h"
#include "rattle/model/world.h"

namespace rattle {
namespace local_planner {

using model::State;
using model::Vec3;

/// How a plan can leave a margin it starts in (used by startAwareClearance and startAwareBounds):
/// a distance that falls is braked at brake_accel, then raised at escape_accel up to escape_speed.
struct EscapeModel {
  double brake_accel_mps2{0.0};
  double escape_accel_mps2{0.0};
  double escape_speed_mps{0.0};
};

/// Start-state-aware obstacle clearance, per node k = 0..N (N + 1 entries, m of signed distance
/// from the robot centre to the obstacle surface, i.e. robot radius + margin when not relaxed).
/// A plan must start at x0 as it is: when tracking error or noise has put x0 inside the margin
/// `rho`, or x0 moves towards an obstacle faster than it can brake outside the margin, the full
/// clearance at the first nodes is unreachable and the NLP is infeasible. For each obstacle the
/// distance d0 of x0 and its rate n . v0 (n: outward normal at x0) give, through `escape`, a
/// distance profile that a plan moving along n achieves (the distance to a convex set grows at
/// least like the motion along its normal): rho_k = min(rho, profile(t_k) - slack_m) over the
/// obstacles. So the required clearance rises from the start state's own clearance to the full rho
/// over a few nodes, and equals rho at every node when x0 is clear and not heading in (most plans).
std::vector<double> startAwareClearance(const State& x0, const model::World& world, double rho, int N, double dt_s,
                                        const EscapeModel& escape, double slack_m);
/// The same for the world bounds of the robot centre, per axis and side (rate: the outward
/// velocity): node k's bounds are the world bounds, widened where x0 is outside them or cannot
/// brake before them, to what the profile reaches by t_k.
void startAwareBounds(const State& x0, const model::Bounds& bounds, int N, double dt_s, const EscapeModel& escape,
                      std::vector<Vec3>* lower, std::vector<Vec3>* upper);

/// Terminal braking's directions (NlpProblem::terminal_brake_normal): the outward normal of each
/// obstacle at position r.
std::vector<Vec3> brakingNormals(const std::vector<model::Ellipsoid>& obstacles, const Vec3& r);
/// How far outside the clearance of node N (m; < 0: inside) braking at p.terminal_brake_accel
/// stops the approach of the end state x_end to each obstacle of `obstacles` (the world's, in the
/// order of p's) and to each side of node N's position bounds, the worst over them: signed
/// distance - rho_N - (n^T v)^2 / (2 a) where n^T v < 0, with n the outward normal at x_end's own
/// position (what the next plan's start-aware clearance assumes; the NLP's row measures the
/// approach along the fixed terminal_brake_normal), and per axis the distance to the bound less
/// (outward speed)^2 / (2 a). +infinity when braking is off, or with no obstacles and no bounds.
double terminalBrakingReserve(const NlpProblem& p, const std::vector<model::Ellipsoid>& obstacles,
                              const State& x_end);

/// Separating direction for point p and an ellipsoid: the outward normal at the nearest surface
/// point (also the initial guess of the NLP's separating directions).
Vec3 outwardNormal(const model::Ellipsoid& e, const Vec3& p);

}  // namespace local_planner
}  // namespace rattle
