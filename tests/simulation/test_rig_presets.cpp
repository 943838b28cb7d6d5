#include <gtest/gtest.h>

#include "simulator/sim/rig_presets.h"

using namespace esvio;

TEST(RigPresets, ResolutionBaselineAndValidity) {
  struct Expect {
    const char* name;
    int w, h;
    double baseline;
  };
  for (const Expect& e : {Expect{"vector", 640, 480, 0.17}, Expect{"dsec", 640, 480, 0.599},
                          Expect{"rpg", 240, 180, 0.148}}) {
    core::RigCalibration rig;
    ASSERT_TRUE(sim::rigPreset(e.name, &rig)) << e.name;
    EXPECT_EQ(rig.validate(), "") << e.name;
    EXPECT_EQ(rig.cam[0].model.width(), e.w) << e.name;
    EXPECT_EQ(rig.cam[1].model.height(), e.h) << e.name;
    EXPECT_NEAR(rig.baseline(), e.baseline, 1e-3) << e.name;
    // The right camera sits to the right: x of the left centre seen from the right is negative.
    EXPECT_LT(rig.T_C0toC1().p.x(), -0.1) << e.name;
  }
  core::RigCalibration rig;
  EXPECT_FALSE(sim::rigPreset("kinect", &rig));
}

TEST(RigPresets, VectorBodyFrameLooksForward) {
  core::RigCalibration rig;
  ASSERT_TRUE(sim::rigPreset("vector", &rig));
  // Optical axis along body +x, image down along body -z (VECtor's T_b_c).
  EXPECT_LT((rig.cam[0].T_CtoI.R() * core::Vec3(0, 0, 1) - core::Vec3(1, 0, 0)).norm(), 1e-12);
  EXPECT_LT((rig.cam[0].T_CtoI.R() * core::Vec3(0, 1, 0) - core::Vec3(0, 0, -1)).norm(), 1e-12);
}
