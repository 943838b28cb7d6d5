// FaultMonitor (estimator/msckf/fault_monitor.h): the featureless clock and the motion bounds on
// hand-made states, each bound just inside and just outside.
#include <gtest/gtest.h>

#include "estimator/core/so3.h"
#include "estimator/msckf/fault_monitor.h"

using namespace esvio;
using msckf::FaultMonitor;
using msckf::FaultOptions;
using msckf::ImuState;

namespace {

ImuState at(double t, const core::Vec3& p = core::Vec3::Zero(),
            const core::Vec3& v = core::Vec3::Zero(), double yaw = 0.0) {
  ImuState x;
  x.t = t;
  x.p_IinG = p;
  x.v_IinG = v;
  x.q_ItoG = core::Quat(core::expSO3(core::Vec3(0, 0, yaw)));
  return x;
}

}  // namespace

TEST(FaultMonitor, FeaturelessStretchIsAFaultPastTheBoundOnly) {
  FaultOptions o;
  o.max_featureless_time = 1.0;
  FaultMonitor m(o);
  EXPECT_EQ(m.checkFeatures(5.0, 0), "");  // not started: nothing to say
  m.start(at(10.0));
  EXPECT_EQ(m.checkFeatures(10.5, 0), "");
  EXPECT_EQ(m.checkFeatures(11.0, 0), "");  // exactly the bound: still fine
  const std::string why = m.checkFeatures(11.25, 0);
  EXPECT_EQ(why, "no features for 1.250 s (bound msckf.faults.max_featureless_time 1.000 s)");
  // A frame with features restarts the clock; frames that do not come count as blind time.
  m.start(at(20.0));
  EXPECT_EQ(m.checkFeatures(20.9, 3), "");
  EXPECT_EQ(m.checkFeatures(21.8, 0), "");
  EXPECT_NE(m.checkFeatures(22.0, 5), "");  // 1.1 s since 20.9, though this frame has features
  // 0 = never.
  o.max_featureless_time = 0.0;
  FaultMonitor never(o);
  never.start(at(0.0));
  EXPECT_EQ(never.checkFeatures(1e4, 0), "");
}

TEST(FaultMonitor, MotionBeyondTheBoundsIsAPoseJump) {
  FaultOptions o;
  o.max_speed = 10.0;
  o.max_angular_rate = 5.0;
  o.position_slack = 0.1;
  o.rotation_slack = 0.05;
  FaultMonitor m(o);
  m.start(at(0.0));
  // 0.1 s: up to 10 * 0.1 + 0.1 = 1.1 m and 5 * 0.1 + 0.05 = 0.55 rad.
  EXPECT_EQ(m.checkMotion(at(0.1, {1.05, 0, 0}, {9, 0, 0}, 0.5)), "");
  const std::string far = m.checkMotion(at(0.2, {2.2, 0, 0}, {9, 0, 0}, 0.5));
  EXPECT_EQ(far.rfind("pose jump: moved 1.15 m in 0.100 s", 0), 0u) << far;
  // A rejected state is no reference: the next check is against the last plausible one.
  EXPECT_EQ(m.checkMotion(at(0.2, {2.0, 0, 0}, {9, 0, 0}, 0.5)), "");
  const std::string turn = m.checkMotion(at(0.3, {2.5, 0, 0}, {9, 0, 0}, 1.2));
  EXPECT_EQ(turn.rfind("pose jump: turned 0.7 rad in 0.100 s", 0), 0u) << turn;
  const std::string fast = m.checkMotion(at(0.3, {2.5, 0, 0}, {0, 10.5, 0}, 0.5));
  EXPECT_EQ(fast, "pose jump: velocity 10.5 m/s (bound msckf.faults.max_speed 10)");
  EXPECT_EQ(m.checkMotion(at(0.3, {2.5, 0, 0}, {0, 9.5, 0}, 0.5)), "");
}

TEST(FaultMonitor, OptionsOutsideTheirRangeNameTheField) {
  FaultOptions o;
  EXPECT_EQ(o.validate(), "");
  o.max_speed = 0.0;
  EXPECT_EQ(o.validate(), "max_speed: must be in [0.001, 1e4] m/s");
  o = {};
  o.max_featureless_time = -1.0;
  EXPECT_EQ(o.validate(), "max_featureless_time: must be in [0, 3600] s (0 = never)");
  o = {};
  o.rotation_slack = 4.0;
  EXPECT_EQ(o.validate(), "rotation_slack: must be in [0, pi] rad");
}
