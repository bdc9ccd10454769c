// Walking skeleton over DDS: two real processes exchange Profile and ActuatorCommand in
// lockstep for 1000 samples; neither may see a sample lost, duplicated or out of order.

#include <gtest/gtest.h>

#include "cdlab/process/child_process.hpp"

using cdlab::orchestrator::ChildProcess;

TEST(IntegrationSkeleton, LockstepThousandSamplesNoLossNoDuplicateInOrder) {
  const std::string dir = CDLAB_BIN_DIR;
  const std::string domain = std::to_string(CDLAB_TEST_DOMAIN);
  ChildProcess controller("skeleton_controller",
                          {dir + "/skeleton_controller", "--domain", domain, "--samples", "1000"});
  ChildProcess plant("skeleton_plant",
                     {dir + "/skeleton_plant", "--domain", domain, "--samples", "1000"});
  const auto plant_rc = plant.wait(std::chrono::seconds(90));
  const auto controller_rc = controller.wait(std::chrono::seconds(10));
  ASSERT_TRUE(plant_rc.has_value()) << "plant double did not finish";
  ASSERT_TRUE(controller_rc.has_value()) << "controller double did not finish";
  EXPECT_EQ(*plant_rc, 0);
  EXPECT_EQ(*controller_rc, 0);
}
