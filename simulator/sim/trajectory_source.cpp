#include "simulator/sim/trajectory_source.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/motion/trajectory_generators.h"

namespace esvio::sim {

MotionRegion motionRegionOf(const render::Scene& scene) {
  core::Vec3 lo = core::Vec3::Constant(std::numeric_limits<double>::infinity());
  core::Vec3 hi = -lo;
  for (const render::SceneObject& o : scene.objects)
    for (const render::MeshPart& part : o.model.parts)
      for (const Eigen::Vector3f& v : part.positions) {
        const core::Vec3 x = o.T_MtoW * v.cast<double>().cwiseProduct(o.scale);
        lo = lo.cwiseMin(x);
        hi = hi.cwiseMax(x);
      }
  MotionRegion r;
  if (!lo.allFinite()) return r;
  const core::Vec3 ext = hi - lo;
  const core::Vec3 c = 0.5 * (lo + hi);
  for (int k = 0; k < 2; ++k) {
    const double margin = std::min(1.0, 0.25 * ext[k]);
    r.handheld_size[k] = std::max(0.1, ext[k] - 2.0 * margin);
  }
  r.handheld_center = core::Vec3(c.x(), c.y(), std::clamp(1.4, lo.z() + 0.3, hi.z() - 0.3));
  r.handheld_size.z() = std::min(0.6, std::max(0.1, 0.3 * ext.z()));
  r.road_start = core::Pose(core::Quat::Identity(), core::Vec3(lo.x() + 5.0, c.y(), lo.z()));
  r.max_road_length = ext.x() - 10.0;
  if (const render::SceneView* v = scene.findView("drive")) {
    const core::Vec3 p = v->T_CtoW.p;
    const core::Vec3 look = v->T_CtoW.R() * core::Vec3(0, 0, 1);
    const double yaw = std::atan2(look.y(), look.x());
    r.road_start = core::Pose(core::expQuat(core::Vec3(0, 0, yaw)), core::Vec3(p.x(), p.y(), 0.0));
    r.max_yaw_rate = 0.002;
    // Distance to the bounding box along the heading, less a 10 m stopping margin.
    const double cx = std::cos(yaw), cy = std::sin(yaw);
    double len = 1e9;
    if (std::abs(cx) > 1e-9) len = std::min(len, ((cx > 0 ? hi.x() : lo.x()) - p.x()) / cx);
    if (std::abs(cy) > 1e-9) len = std::min(len, ((cy > 0 ? hi.y() : lo.y()) - p.y()) / cy);
    r.max_road_length = len - 10.0;
  }
  return r;
}

namespace {
// A recording in millimetres (or with a wrong time unit) fits a spline as well as one in metres,
// and then synthesises an IMU of thousands of m/s^2 without a word. Limits far above any handheld,
// drone or car recording (10 g, 100 m/s; a handheld rig reaches ~2 g, a racing drone ~4 g) but
// far below what a 1000x unit error implies.
constexpr double kMaxPlausibleAccel = 100.0;  // m/s^2
constexpr double kMaxPlausibleSpeed = 100.0;  // m/s

void checkPlausible(const std::string& spec, const Se3Spline& s) {
  double vmax = 0.0, amax = 0.0;
  const int n = std::max(2, static_cast<int>(std::ceil((s.t1() - s.t0()) * 200.0)));
  for (int k = 0; k <= n; ++k) {
    const Kinematics kin = s.evaluate(s.t0() + (s.t1() - s.t0()) * k / n);
    vmax = std::max(vmax, kin.v_IinG.norm());
    amax = std::max(amax, kin.a_IinG.norm());
  }
  if (vmax > kMaxPlausibleSpeed || amax > kMaxPlausibleAccel) {
    char buf[256];
    std::snprintf(buf, sizeof(buf),
                  "implies speeds up to %.4g m/s and accelerations up to %.4g m/s^2 (limits %g m/s, "
                  "%g m/s^2): physically implausible; positions must be in metres and times in "
                  "seconds (millimetres?)",
                  vmax, amax, kMaxPlausibleSpeed, kMaxPlausibleAccel);
    throw io::InputError(spec, "", buf);
  }
}
}  // namespace

Se3Spline makeTrajectory(const std::string& spec, const MotionRegion& region,
                         const core::RigCalibration& rig, double duration, uint64_t seed,
                         const std::optional<core::Pose>& place) {
  const core::Pose P = place.value_or(core::Pose());
  if (spec == "handheld") {
    HandheldOptions o;
    o.box_center = region.handheld_center;
    o.box_size = region.handheld_size;
    o.duration = duration;
    // Look where the left camera looks: its optical axis and image-up in the IMU frame.
    const core::Mat3 R_CtoI = rig.cam[0].T_CtoI.R();
    o.look_axis_in_I = R_CtoI * core::Vec3(0, 0, 1);
    o.up_axis_in_I = R_CtoI * core::Vec3(0, -1, 0);
    Se3Spline s = handheldTrajectory(o, seed);
    return place ? s.transformed(P) : s;
  }
  if (spec == "driving") {
    DrivingOptions o;
    o.duration = duration;
    o.max_yaw_rate = std::min(o.max_yaw_rate, region.max_yaw_rate);
    if (o.speed_max * duration > region.max_road_length)
      throw std::invalid_argument("driving for " + std::to_string(duration) + " s at up to " +
                                  std::to_string(o.speed_max) + " m/s needs more road than the " +
                                  std::to_string(region.max_road_length) +
                                  " m this scene has ahead of its start: shorten --duration");
    return drivingTrajectory(o, seed).transformed(P * region.road_start);
  }
  // A recorded trajectory.
  core::Trajectory rec = io::readTrajectory(spec);
  if (rec.size() < 8) throw std::invalid_argument(spec + ": fewer than 8 poses");
  const double t0 = rec.front().t;
  core::Vec3 mean = core::Vec3::Zero();
  for (core::StampedPose& s : rec) {
    s.t -= t0;
    mean += s.T.p;
  }
  mean /= static_cast<double>(rec.size());
  if (rec.back().t < duration)
    throw std::invalid_argument(spec + ": lasts " + std::to_string(rec.back().t) +
                                " s, shorter than --duration " + std::to_string(duration));
  // 50 ms knots with light smoothing: keeps hand motion, removes mocap jitter (fit residuals of
  // the rpg and IJRR recordings are reported by tests/sim_motion).
  const Se3Spline fit = Se3Spline::fit(rec, 0.05, 1e-3);
  checkPlausible(spec, fit);
  const core::Pose centre(core::Quat::Identity(), region.handheld_center - mean);
  return fit.transformed(P * centre);
}

}  // namespace esvio::sim
