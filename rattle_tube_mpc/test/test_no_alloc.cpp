// The control step (tube MPC and attitude law) allocates nothing on the heap (fixed-capacity Eigen types only): counted by
// replacing the global operator new in this test binary.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <new>

#include "rattle/test_support/alloc_counter.h"
#include "rattle/model/rigid_body.h"
#include "rattle/tube_mpc/attitude_control.h"
#include "rattle/tube_mpc/tube_mpc.h"


using namespace rattle::tube_mpc;

TEST(NoAllocation, ControlStepDoesNotAllocate) {
  const TubeMpcSettings s = TubeMpcSettings::load(std::string(RATTLE_SOURCE_DIR) + "/config/tube_mpc.yaml");
  TubeMpc mpc(s, worldForceLimit(s, rattle::model::Vec3::Constant(0.15)));
  ASSERT_TRUE(mpc.offerEstimate(0.0, 9.6, 0.04));
  const Reference ref = Reference::hold(rattle::model::Vec3(0.2, -0.1, 0.05), s.horizon_steps);
  rattle::model::TransState x = rattle::model::TransState::Zero();
  StepResult r = mpc.step(0.0, x, ref);  // first step: cold start
  const unsigned long n0 = rattle::test_support::allocationCount();
  const AttitudeControlGains g = attitudeGains(s);
  AttitudeReference att_ref;
  att_ref.tau_body = rattle::model::Vec3(0.01, -0.005, 0.002);
  att_ref.omega_body = rattle::model::Vec3(0.05, 0.0, -0.02);
  rattle::model::Vec3 tau_sum = rattle::model::Vec3::Zero();
  for (int k = 1; k < 200; ++k) {
    r = mpc.step(k * s.dt_s, x, ref);
    x = rattle::model::DoubleIntegrator::step(x, r.force_world, 9.6, s.dt_s);
    const Eigen::Quaterniond q(Eigen::AngleAxisd(1e-3 * k, rattle::model::Vec3::UnitZ()));
    tau_sum += attitudeControl(g, q, rattle::model::Vec3(0.04, 0.01, 0.0), att_ref,
                               rattle::model::Vec3(0.15, 0.14, 0.16), rattle::model::Vec3::Constant(0.015))
                   .tau_body;
  }
  EXPECT_EQ(rattle::test_support::allocationCount() - n0, 0u);
  // The counter itself works: a tube update (polygon vertices) does allocate.
  const unsigned long n1 = rattle::test_support::allocationCount();
  mpc.applyEstimate(100.0, 9.6, 0.01);
  EXPECT_GT(rattle::test_support::allocationCount() - n1, 0u);
  EXPECT_EQ(r.status, StepStatus::kOk);
  EXPECT_GT(tau_sum.norm(), 0.0);  // the attitude law ran
  EXPECT_LT((x.head<3>() - rattle::model::Vec3(0.2, -0.1, 0.05)).norm(), 0.02);  // it did control
}
