// Hand-held and driving generators: bounds, speeds, rates, determinism, option validation.
#include "simulator/motion/trajectory_generators.h"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstring>
#include <stdexcept>

namespace esvio::sim {
namespace {

using core::Vec3;

TEST(HandheldTrajectory, StaysInBoxWithinSpeedAndRates) {
  HandheldOptions o;
  o.duration = 30.0;
  const Vec3 lo = o.box_center - 0.5 * o.box_size, hi = o.box_center + 0.5 * o.box_size;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Se3Spline s = handheldTrajectory(o, seed);
    EXPECT_DOUBLE_EQ(s.t0(), 0.0);
    EXPECT_GE(s.t1(), o.duration);
    double vmin = 1e9, vmax = 0, wmax = 0, wsum = 0, amax = 0, pitch_max = 0;
    int n = 0;
    for (double t = s.t0(); t <= s.t1(); t += 0.01, ++n) {
      const Kinematics k = s.evaluate(t);
      for (int a = 0; a < 3; ++a) {
        ASSERT_GE(k.T_ItoG.p[a], lo[a] - 1e-12) << "seed " << seed << " t " << t;
        ASSERT_LE(k.T_ItoG.p[a], hi[a] + 1e-12) << "seed " << seed << " t " << t;
      }
      vmin = std::min(vmin, k.v_IinG.norm());
      vmax = std::max(vmax, k.v_IinG.norm());
      wmax = std::max(wmax, k.w_IinI.norm());
      wsum += k.w_IinI.norm();
      amax = std::max(amax, k.a_IinG.norm());
      // The look axis stays near horizontal: it looks at the walls, not floor or ceiling.
      const Vec3 look_G = k.T_ItoG.q * o.look_axis_in_I;
      pitch_max = std::max(pitch_max, std::abs(std::asin(std::clamp(look_G.z(), -1.0, 1.0))));
    }
    const double wmean = wsum / n;
    std::printf("handheld seed %d: |v| in [%.2f, %.2f] m/s, |w| mean %.2f max %.2f rad/s, "
                "|a| max %.1f m/s^2, look elevation max %.2f rad\n",
                static_cast<int>(seed), vmin, vmax, wmean, wmax, amax, pitch_max);
    EXPECT_LE(vmax, o.speed_max + 1e-9);
    EXPECT_GE(vmin, 0.2);  // never stops
    EXPECT_GT(wmean, 0.5);
    EXPECT_LT(wmean, 1.5);
    EXPECT_LT(wmax, 4.0);
    EXPECT_LT(amax, 10.0);
    EXPECT_LT(pitch_max, o.max_pitch + 0.05);
  }
}

TEST(HandheldTrajectory, CustomAxesAndBox) {
  HandheldOptions o;
  o.box_center = Vec3(5, -2, 1);
  o.box_size = Vec3(1.0, 2.0, 0.5);
  o.look_axis_in_I = Vec3(1, 0, 0);  // x forward, z up body
  o.up_axis_in_I = Vec3(0, 0, 1);
  o.max_roll = 0.0;
  const Se3Spline s = handheldTrajectory(o, 9);
  for (double t = s.t0(); t <= s.t1(); t += 0.05) {
    const core::Pose T = s.pose(t);
    EXPECT_LE((T.p - o.box_center).cwiseAbs().cwiseQuotient(0.5 * o.box_size).maxCoeff(),
              1.0 + 1e-12);
    const Vec3 up_G = T.q * o.up_axis_in_I;
    EXPECT_GT(up_G.z(), std::cos(o.max_pitch + 0.05));  // up axis near vertical
  }
}

TEST(DrivingTrajectory, RoadBoundsSpeedsAndRates) {
  DrivingOptions o;
  o.duration = 60.0;
  for (std::uint64_t seed = 1; seed <= 6; ++seed) {
    const Se3Spline s = drivingTrajectory(o, seed);
    EXPECT_DOUBLE_EQ(s.t0(), 0.0);
    EXPECT_GE(s.t1(), o.duration);
    const core::Pose start = s.pose(0.0);
    EXPECT_LT(start.p.head<2>().norm(), 1e-2);
    double vmin = 1e9, vmax = 0, yaw_rate_max = 0, lat_max = 0, lon_max = 0, pitch_max = 0,
           roll_max = 0, dz_max = 0, slip_max = 0, dist = 0;
    Vec3 prev = start.p;
    for (double t = s.t0(); t <= s.t1(); t += 0.01) {
      const Kinematics k = s.evaluate(t);
      const core::Mat3 R = k.T_ItoG.R();
      const double speed = k.v_IinG.norm();
      vmin = std::min(vmin, speed);
      vmax = std::max(vmax, speed);
      dist += (k.T_ItoG.p - prev).norm();
      prev = k.T_ItoG.p;
      // world-frame yaw rate and horizontal accelerations along / across the heading
      const Vec3 w_G = R * k.w_IinI;
      yaw_rate_max = std::max(yaw_rate_max, std::abs(w_G.z()));
      const Vec3 fwd = Vec3(R(0, 0), R(1, 0), 0.0).normalized();
      const Vec3 left = Vec3(-fwd.y(), fwd.x(), 0.0);
      lat_max = std::max(lat_max, std::abs(k.a_IinG.dot(left)));
      lon_max = std::max(lon_max, std::abs(k.a_IinG.dot(fwd)));
      // Rz(yaw) Ry(pitch) Rx(roll): pitch = -asin(R20), roll = atan2(R21, R22)
      pitch_max = std::max(pitch_max, std::abs(std::asin(R(2, 0))));
      roll_max = std::max(roll_max, std::abs(std::atan2(R(2, 1), R(2, 2))));
      dz_max = std::max(dz_max, std::abs(k.T_ItoG.p.z() - o.imu_height));
      slip_max = std::max(slip_max, std::abs((R.transpose() * k.v_IinG).y()));
    }
    std::printf("driving seed %d: %.0f m, |v| in [%.2f, %.2f] m/s, yaw rate max %.3f rad/s, "
                "a_lat max %.2f, a_lon max %.2f m/s^2, pitch %.4f roll %.4f rad, dz %.4f m, "
                "lateral slip %.3f m/s\n",
                static_cast<int>(seed), dist, vmin, vmax, yaw_rate_max, lat_max, lon_max,
                pitch_max, roll_max, dz_max, slip_max);
    EXPECT_LE(vmax, o.speed_max + 1e-9);
    EXPECT_GE(vmin, 0.98 * o.speed_min);
    EXPECT_LE(dz_max, o.heave_amplitude + 1e-12);  // convex hull of the control heights
    EXPECT_LT(yaw_rate_max, 1.05 * o.max_yaw_rate);
    EXPECT_LT(lat_max, 1.1 * o.max_lateral_accel);
    EXPECT_LT(lon_max, 1.1 * o.max_longitudinal_accel);
    EXPECT_LT(pitch_max, 1.05 * o.max_pitch);
    EXPECT_LT(roll_max, 1.05 * o.max_roll);
    EXPECT_LT(slip_max, 0.1);  // body x stays along the velocity (no crabbing)
    EXPECT_GT(dist, o.duration * o.speed_min);
    EXPECT_LT(dist, o.duration * o.speed_max + 1.0);
  }
}

TEST(Generators, DeterministicGivenSeed) {
  auto same = [](const Se3Spline& a, const Se3Spline& b) {
    const auto pa = a.controlPoses(), pb = b.controlPoses();
    if (pa.size() != pb.size()) return false;
    for (std::size_t k = 0; k < pa.size(); ++k)
      if (std::memcmp(pa[k].p.data(), pb[k].p.data(), sizeof(double) * 3) != 0 ||
          std::memcmp(pa[k].q.coeffs().data(), pb[k].q.coeffs().data(), sizeof(double) * 4) != 0)
        return false;
    return true;
  };
  EXPECT_TRUE(same(handheldTrajectory({}, 42), handheldTrajectory({}, 42)));
  EXPECT_FALSE(same(handheldTrajectory({}, 42), handheldTrajectory({}, 43)));
  EXPECT_TRUE(same(drivingTrajectory({}, 42), drivingTrajectory({}, 42)));
  EXPECT_FALSE(same(drivingTrajectory({}, 42), drivingTrajectory({}, 43)));
}

TEST(Generators, ValidateNamesTheBadField) {
  HandheldOptions h;
  EXPECT_EQ(h.validate(), "");
  h.box_size.y() = -1.0;
  EXPECT_EQ(h.validate().rfind("box_size:", 0), 0u) << h.validate();
  try {
    handheldTrajectory(h, 1);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()).rfind("HandheldOptions.box_size:", 0), 0u) << e.what();
  }
  h = HandheldOptions{};
  h.up_axis_in_I = h.look_axis_in_I;
  EXPECT_EQ(h.validate().rfind("up_axis_in_I:", 0), 0u) << h.validate();
  h = HandheldOptions{};
  h.speed_max = 0.1;
  EXPECT_EQ(h.validate().rfind("speed_max:", 0), 0u) << h.validate();

  DrivingOptions d;
  EXPECT_EQ(d.validate(), "");
  d.speed_max = 3.0;
  EXPECT_EQ(d.validate().rfind("speed_max:", 0), 0u) << d.validate();
  d = DrivingOptions{};
  d.knot_dt = 0.0;
  EXPECT_EQ(d.validate().rfind("knot_dt:", 0), 0u) << d.validate();
  d = DrivingOptions{};
  d.max_pitch = std::nan("");
  EXPECT_EQ(d.validate().rfind("max_pitch:", 0), 0u) << d.validate();
  EXPECT_THROW(drivingTrajectory(d, 1), std::invalid_argument);
}

}  // namespace
}  // namespace esvio::sim
