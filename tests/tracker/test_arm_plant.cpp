// The mock robot's arm: rigid-body motion from the model alone. Gravity compensation keeps it
// still, no torque lets it fall, a limit stops a joint, the holding torque brings it back.

#include <gtest/gtest.h>

#include "common/panda_model.hpp"
#include "narrate/core/error.hpp"
#include "narrate/tracker/arm_plant.hpp"

namespace narrate::tracker {
namespace {

using narrate::testing::panda_model;

Eigen::VectorXd ready() { return narrate::testing::panda_ready(); }

TEST(ArmPlant, GravityCompensationKeepsTheArmStillAndNoTorqueLetsItFall) {
  const RobotModel m = panda_model();
  ArmPlant still(m, ready()), falling(m, ready());
  for (int k = 0; k < 1000; ++k) {
    still.step(m.gravity(still.q()), 0.001);
    falling.step(JointVector::Zero(7), 0.001);
  }
  EXPECT_LT((still.q() - ready()).norm(), 1e-9);
  EXPECT_LT(still.qd().norm(), 1e-9);
  EXPECT_GT((falling.q() - ready()).norm(), 0.1) << "a second without torque: the arm sags";
  EXPECT_LT(falling.tcp().translation().z(), still.tcp().translation().z());
  EXPECT_TRUE(still.tcp().isApprox(m.forward(ready()), 1e-12));
}

TEST(ArmPlant, AJointThatReachesItsLimitStopsThere) {
  const RobotModel m = panda_model();
  Eigen::VectorXd q0 = ready();
  q0(0) = m.limits()[0].upper - 0.01;
  ArmPlant plant(m, q0);
  for (int k = 0; k < 200; ++k) {  // joint 1 pushed against its limit, the others held up
    JointVector tau = m.gravity(plant.q());
    tau(0) += 10.0;
    plant.step(tau, 0.001);
  }
  EXPECT_EQ(plant.q()(0), m.limits()[0].upper);
  EXPECT_EQ(plant.qd()(0), 0.0);
}

TEST(ArmPlant, TheHoldingTorqueBringsTheArmBackToItsPosture) {
  const RobotModel m = panda_model();
  ArmPlant plant(m, ready());
  const JointVector held = plant.q();
  JointVector tau;
  for (int k = 0; k < 100; ++k) {  // pushed for 0.1 s
    plant.holding_torque(held, tau);
    tau(1) += 15.0;
    plant.step(tau, 0.001);
  }
  EXPECT_GT((plant.q() - held).norm(), 1e-3) << "the premise: the push moved it";
  for (int k = 0; k < 1000; ++k) {
    plant.holding_torque(held, tau);
    plant.step(tau, 0.001);
  }
  EXPECT_LT((plant.q() - held).norm(), 1e-5);
}

TEST(ArmPlant, AStartPostureOfTheWrongSizeOrNotFiniteIsRefused) {
  const RobotModel m = panda_model();
  EXPECT_THROW(ArmPlant(m, Eigen::VectorXd::Zero(6)), InputError);
  Eigen::VectorXd q = ready();
  q(2) = std::nan("");
  EXPECT_THROW(ArmPlant(m, q), InputError);
}

}  // namespace
}  // namespace narrate::tracker
