#include "flight_trace.h"

#include <cstdio>
#include <stdexcept>

#include "rattle/model/rigid_body.h"
#include "rattle/tube_mpc/attitude_control.h"

namespace rattle {
namespace mission {
namespace detail {

FlightTrace::FlightTrace(const std::string& path) {
  if (path.empty()) return;
  out_.open(path, std::ios::trunc);
  if (!out_) throw std::runtime_error("cannot write trace '" + path + "'");
  out_ << "t,mode,x,y,z,vx,vy,vz,x_ref,y_ref,z_ref,x_nom,y_nom,z_nom,fx_world,fy_world,fz_world,tx,ty,tz,"
          "tx_plan,ty_plan,tz_plan,att_err,m_hat,Ixx_hat,Iyy_hat,Izz_hat,var_m,var_Ixx,var_Iyy,var_Izz\n";
}

void FlightTrace::add(long k, double t, int mode, const model::State& xs, const model::Input& applied,
                      const model::TrajectoryPoint& ref, const model::Vec3& nom,
                      const estimator::EstimateSnapshot& snap) {
  if (!out_.is_open() || k % 12 != 0) return;
  const model::Vec3 f_w = model::quatFromState(xs) * model::Vec3(applied.head<3>());
  const double ae = tube_mpc::attitudeError(model::quatFromState(xs), ref.q_world_body).norm();
  char buf[640];
  std::snprintf(buf, sizeof(buf),
                "%.3f,%d,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5g,%.5g,%.5g,%.5g,%.5g,%.5g,"
                "%.5g,%.5g,%.5g,%.5g,%.6g,%.6g,%.6g,%.6g,%.5g,%.5g,%.5g,%.5g\n",
                t, mode, xs(0), xs(1), xs(2), xs(3), xs(4), xs(5), ref.r_world(0), ref.r_world(1), ref.r_world(2),
                nom(0), nom(1), nom(2), f_w(0), f_w(1), f_w(2), applied(3), applied(4), applied(5), ref.torque_body(0),
                ref.torque_body(1), ref.torque_body(2), ae, snap.theta(0), snap.theta(1), snap.theta(2), snap.theta(3),
                snap.covariance(0, 0), snap.covariance(1, 1), snap.covariance(2, 2), snap.covariance(3, 3));
  out_ << buf;
}

}  // namespace detail
}  // namespace mission
}  // namespace rattle
