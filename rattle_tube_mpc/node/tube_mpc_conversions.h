#pragma once
// Message conversions of rattle_tube_mpc_node (rattle/Trajectory: rattle/msgs/trajectory_msg.h).
#include <rattle/Trajectory.h>
#include <rattle/TubeStatus.h>
#include <visualization_msgs/MarkerArray.h>

#include <string>
#include <vector>

#include "rattle/tube_mpc/plan.h"
#include "rattle/tube_mpc/tube_mpc.h"

namespace rattle {
namespace tube_mpc_node {

/// Vertices of a convex counter-clockwise polygon with those removed whose distance to the chord
/// of their neighbours is below `tolerance` times the polygon's extent (per coordinate, so both
/// axes count alike). The result is inside the polygon and every removed vertex is within that
/// distance of it: Z of a long mRPI sum has hundreds of nearly collinear vertices (4 s), which
/// made TubeStatus ~30 kB at 5 Hz.
std::vector<Eigen::Vector2d> simplifyConvexPolygon(const std::vector<Eigen::Vector2d>& v, double tolerance);

/// Fills the tube part of TubeStatus from the model (Z's polygon simplified at 1e-3 of its extent).
void fillTube(const tube_mpc::TubeModel& model, const tube_mpc::TubeMpcSettings& s, rattle::TubeStatus* m);
/// Fills the per-step part of TubeStatus.
void fillStep(const tube_mpc::StepResult& r, rattle::TubeStatus* m);

/// The predicted nominal trajectory as a rattle/Trajectory (source "tube_nominal").
rattle::Trajectory nominalToMsg(const tube_mpc::StepResult& r, double dt_s, const ros::Time& stamp,
                                const std::string& frame, uint32_t id);

/// rviz: the nominal trajectory, the tube cross-section (position extent of Z) at z0, and the force.
visualization_msgs::MarkerArray tubeMarkers(const tube_mpc::StepResult& r, const tube_mpc::TubeModel& model,
                                            const ros::Time& stamp, const std::string& frame);

}  // namespace tube_mpc_node
}  // namespace rattle
