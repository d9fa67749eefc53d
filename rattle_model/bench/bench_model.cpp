// Timing of the shared model's hot functions: dynamics with Jacobians, one RK4 step with its
// Jacobians (what the NMPC and the EKF call per stage / per sample) and the exact clearance.
#include <chrono>
#include <cstdio>
#include <random>
#include <vector>

#include "rattle/test_support/bench_json.h"
#include "rattle/model/rigid_body.h"
#include "rattle/model/world.h"

using namespace rattle::model;
using namespace rattle::test_support;
using Clock = std::chrono::steady_clock;

template <typename F>
std::vector<double> timeNs(F&& f, int reps, int inner) {
  std::vector<double> t;
  t.reserve(reps);
  for (int r = 0; r < reps; ++r) {
    const auto t0 = Clock::now();
    for (int i = 0; i < inner; ++i) f(i);
    t.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / inner);
  }
  return t;
}

int main() {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 0.1);
  std::vector<State> xs(256);
  for (auto& x : xs) {
    for (int i = 0; i < kNx; ++i) x(i) = n(rng);
    normalizeQuat(x);
  }
  const Theta th = RigidBodyParams().theta();
  Input u;
  u << 0.1, -0.05, 0.02, 0.01, -0.005, 0.002;
  StateJac A;
  InputJac B;
  ThetaJac G;
  volatile double sink = 0.0;
  BenchEntries e;
  auto dyn = timeNs([&](int i) { sink = sink + dynamics(xs[i & 255], u, th, Vec3::Zero(), &A, &B, &G)(3); }, 200, 1000);
  e["model/dynamics_with_jacobians"] = {{"median_ns", percentile(dyn, 50)}, {"p99_ns", percentile(dyn, 99)}};
  auto rk = timeNs([&](int i) { sink = sink + rk4Step(xs[i & 255], u, th, 0.3, Vec3::Zero(), &A, &B, &G)(3); }, 200, 200);
  e["model/rk4_step_with_jacobians"] = {{"median_ns", percentile(rk, 50)}, {"p99_ns", percentile(rk, 99)}};
  Ellipsoid el;
  el.center_world = Vec3(10.3, -8.5, 4.9);
  el.semi_axes = Vec3(0.5, 0.05, 2.0);
  std::uniform_real_distribution<double> up(-1.0, 1.0);
  std::vector<Vec3> ps(256);
  for (auto& p : ps) p = el.center_world + Vec3(up(rng), up(rng), up(rng));
  auto sd = timeNs([&](int i) { sink = sink + signedDistance(el, ps[i & 255]); }, 200, 1000);
  e["model/sphere_ellipsoid_clearance"] = {{"median_ns", percentile(sd, 50)}, {"p99_ns", percentile(sd, 99)}};
  for (const auto& kv : e) {
    std::printf("%-36s median %8.1f ns   p99 %8.1f ns\n", kv.first.c_str(), kv.second.at("median_ns"),
                kv.second.at("p99_ns"));
  }
  return writeBenchJson(e, "model") ? 0 : 1;
}
