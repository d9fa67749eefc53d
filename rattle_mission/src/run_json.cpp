// JSON of the runner's per-run summaries and the flight geometry (rattle_mission/runner.h).
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "rattle/mission/runner.h"

namespace rattle {
namespace mission {

// ---- JSON

namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.9g", v);
  return buf;
}
std::string str(const std::string& s) {
  std::string o = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') {
      o += '\\';
      o += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buf[8];
      std::snprintf(buf, sizeof(buf), "\\u%04x", c);
      o += buf;
    } else {
      o += c;
    }
  }
  return o + "\"";
}
std::string vec(const std::array<double, 4>& v, bool negative_is_null = false) {
  std::string o = "[";
  for (size_t i = 0; i < 4; ++i) {
    o += (i ? ", " : "") + ((negative_is_null && v[i] < 0.0) ? std::string("null") : num(v[i]));
  }
  return o + "]";
}

}  // namespace

std::string toJson(const RunSummary& s, int indent) {
  const std::string in(static_cast<size_t>(indent) + 2, ' '), end(static_cast<size_t>(indent), ' ');
  std::ostringstream o;
  o << "{\n";
  auto field = [&](const std::string& k, const std::string& v, bool last = false) {
    o << in << str(k) << ": " << v << (last ? "\n" : ",\n");
  };
  field("scenario", str(s.scenario));
  field("seed", std::to_string(s.seed));
  field("runner", str(s.runner));
  field("weighting", str(s.weighting));
  field("goal_reached", s.goal_reached ? "true" : "false");
  field("time_to_goal_s", s.time_to_goal_s < 0.0 ? "null" : num(s.time_to_goal_s));
  field("final_position_error_m", num(s.final_position_error_m));
  field("min_clearance_m", num(s.min_clearance_m));
  field("collisions", std::to_string(s.collisions));
  field("left_bounds", s.left_bounds ? "true" : "false");
  field("global_plans", std::to_string(s.global_plans));
  field("local_plans", std::to_string(s.local_plans));
  field("local_plans_from_plan", std::to_string(s.local_plans_from_plan));
  {
    std::string m = "{";
    bool first = true;
    for (const auto& kv : s.local_plan_status) {
      m += (first ? "" : ", ") + str(kv.first) + ": " + std::to_string(kv.second);
      first = false;
    }
    field("local_plan_status", m + "}");
  }
  field("fuel_Ns", num(s.fuel_Ns));
  field("torque_impulse_Nms", num(s.torque_impulse_Nms));
  field("truth", vec(s.truth));
  field("estimate", vec(s.estimate));
  field("sigma", vec(s.sigma));
  {
    std::string c = "[";
    for (size_t i = 0; i < 16; ++i) c += (i ? ", " : "") + num(s.covariance[i]);
    field("covariance", c + "]");
  }
  field("nees", num(s.nees));
  field("time_to_precision_s", vec(s.time_to_precision_s, true));
  field("gamma_on_s", vec(s.gamma_on_s));
  field("mission_time_s", num(s.mission_time_s));
  field("wall_time_s", num(s.wall_time_s));
  field("cpu_time_s", num(s.cpu_time_s));
  field("force_clip_fraction", num(s.force_clip_fraction));
  field("torque_clip_fraction", num(s.torque_clip_fraction));
  field("torque_correlation", num(s.torque_correlation));
  field("attitude_error_rms_rad", num(s.attitude_error_rms_rad));
  field("max_z_extent_m", num(s.max_z_extent_m));
  field("max_bound_excursion_m", num(s.max_bound_excursion_m));
  field("max_bound_excursion_t_s", num(s.max_bound_excursion_t_s));
  {
    std::string c = "{";
    bool first = true;
    for (const auto& kv : s.compute) {
      const ComputeStats& st = kv.second;
      c += (first ? "" : ", ") + str(kv.first) + ": {\"calls\": " + std::to_string(st.calls) +
           ", \"total_s\": " + num(st.total_s) +
           ", \"mean_ms\": " + num(st.calls ? 1e3 * st.total_s / static_cast<double>(st.calls) : 0.0) +
           ", \"max_ms\": " + num(1e3 * st.max_s) + "}";
      first = false;
    }
    field("compute", c + "}");
  }
  std::string plans = "[";
  for (size_t i = 0; i < s.plans.size(); ++i) {
    const PlanRecord& p = s.plans[i];
    plans += std::string(i ? "," : "") + "\n" + in + "  {\"t\": " + num(p.t_s) + ", \"status\": " + str(p.status) +
             ", \"gamma\": " + vec(p.gamma) + ", \"theta_hat\": " + vec(p.theta_hat) +
             ", \"prior_variance\": " + vec(p.prior_variance) +
             ", \"predicted_variance\": " + vec(p.predicted_variance) +
             ", \"achieved_variance\": " + vec(p.achieved_variance) + ", \"flown_variance\": " + vec(p.flown_variance) + ", \"achieved_at_s\": " + num(p.achieved_at_s) +
             ", \"complete\": " + (p.complete ? "true" : "false") + ", \"flown_steps\": " + std::to_string(p.flown_steps) +
             ", \"predicted_part_variance\": " + vec(p.predicted_part_variance) +
             ", \"from_plan\": " + (p.from_plan ? "true" : "false") + ", \"iterations\": " + std::to_string(p.iterations) +
             ", \"solve_time_s\": " + num(p.solve_time_s) + ", \"torque_correlation\": " + num(p.torque_correlation) +
             ", \"force_limit_ratio\": " + num(p.force_limit_ratio) +
             ", \"plan_min_clearance_m\": " + num(p.plan_min_clearance_m) +
             ", \"relaxed_nodes\": " + std::to_string(p.relaxed_nodes) +
             ", \"terminal_brake_reserve_m\": " + num(p.terminal_brake_reserve_m) +
             ", \"fallback_solver\": " + (p.fallback_solver ? "true" : "false") +
             "}";
  }
  plans += s.plans.empty() ? "]" : "\n" + in + "]";
  field("plans", plans, true);
  o << end << "}";
  return o.str();
}

std::string toJson(const std::vector<RunSummary>& runs) {
  std::string o = "[";
  for (size_t i = 0; i < runs.size(); ++i) o += std::string(i ? ",\n  " : "\n  ") + toJson(runs[i], 2);
  return o + (runs.empty() ? "]\n" : "\n]\n");
}

namespace {
std::string point3(const model::Vec3& p) { return "[" + num(p.x()) + ", " + num(p.y()) + ", " + num(p.z()) + "]"; }
std::string paths(const std::vector<RunGeometry::Path>& v) {
  std::string o = "[";
  for (size_t i = 0; i < v.size(); ++i) {
    o += std::string(i ? ",\n  " : "\n  ") + "{\"t\": " + num(v[i].t_s) + ", \"points\": [";
    for (size_t k = 0; k < v[i].points.size(); ++k) o += (k ? ", " : "") + point3(v[i].points[k]);
    o += "]}";
  }
  return o + "]";
}
}  // namespace

std::string geometryJson(const RunGeometry& g) {
  std::string o = "{\"obstacles\": [";
  for (size_t i = 0; i < g.obstacles.size(); ++i) {
    const model::Ellipsoid& e = g.obstacles[i].ellipsoid;
    const Eigen::Quaterniond q(e.world_R_ellipsoid);
    o += std::string(i ? ",\n  " : "\n  ") + "{\"t\": " + num(g.obstacles[i].t_s) + ", \"id\": " + str(e.id) +
         ", \"center\": " + point3(e.center_world) + ", \"semi_axes\": " + point3(e.semi_axes) +
         ", \"orientation_xyzw\": [" + num(q.x()) + ", " + num(q.y()) + ", " + num(q.z()) + ", " + num(q.w()) + "]}";
  }
  o += "],\n\"global_plans\": " + paths(g.global_plans) + ",\n\"local_plans\": " + paths(g.local_plans) +
       ",\n\"tube_z\": [";
  for (size_t i = 0; i < g.tube_z.size(); ++i) {
    o += std::string(i ? ",\n  " : "\n  ") + "{\"t\": " + num(g.tube_z[i].t_s) +
         ", \"mass_sigma_kg\": " + num(g.tube_z[i].mass_sigma_kg) + ", \"vertices\": [";
    for (size_t k = 0; k < g.tube_z[i].vertices.size(); ++k) {
      o += std::string(k ? ", " : "") + "[" + num(g.tube_z[i].vertices[k].x()) + ", " + num(g.tube_z[i].vertices[k].y()) + "]";
    }
    o += "]}";
  }
  return o + "]}\n";
}

void writeFileAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    if (!f) throw std::runtime_error("cannot write '" + tmp + "'");
    f << text;
    f.flush();
    if (!f) throw std::runtime_error("write to '" + tmp + "' failed");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) throw std::runtime_error("cannot rename '" + tmp + "' to '" + path + "'");
}

}  // namespace mission
}  // namespace rattle
