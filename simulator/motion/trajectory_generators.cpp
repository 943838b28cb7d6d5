#include "simulator/motion/trajectory_generators.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "simulator/motion/portable_rng.h"

namespace esvio::sim {

using core::Mat3;
using core::Pose;
using core::Vec3;

namespace {

constexpr double kPi = std::numbers::pi;

bool positive(double v) { return std::isfinite(v) && v > 0.0; }
bool nonNegative(double v) { return std::isfinite(v) && v >= 0.0; }

Mat3 rotZ(double a) { return Eigen::AngleAxisd(a, Vec3::UnitZ()).toRotationMatrix(); }
Mat3 rotY(double a) { return Eigen::AngleAxisd(a, Vec3::UnitY()).toRotationMatrix(); }
Mat3 rotX(double a) { return Eigen::AngleAxisd(a, Vec3::UnitX()).toRotationMatrix(); }

/// A smooth bounded random signal f(t) = sum_i A_i sin(w_i t + phi_i), |f| <= sum_i A_i = bound,
/// |f'| <= bound * max w_i. Frequencies uniform in [w_lo, w_hi] rad/s.
struct SineSum {
  std::array<double, 3> A{}, w{}, phi{};
  SineSum() = default;
  SineSum(PortableRng& rng, double bound, double w_lo, double w_hi) {
    std::array<double, 3> weight{};
    double total = 0.0;
    for (auto& x : weight) total += (x = rng.uniform(0.5, 1.5));
    for (int i = 0; i < 3; ++i) {
      A[i] = bound * weight[i] / total;
      w[i] = rng.uniform(w_lo, w_hi);
      phi[i] = rng.uniform(0.0, 2.0 * kPi);
    }
  }
  double value(double t) const {
    double f = 0.0;
    for (int i = 0; i < 3; ++i) f += A[i] * std::sin(w[i] * t + phi[i]);
    return f;
  }
  double derivative(double t) const {
    double f = 0.0;
    for (int i = 0; i < 3; ++i) f += A[i] * w[i] * std::cos(w[i] * t + phi[i]);
    return f;
  }
};

std::size_t numSegments(double duration, double dt) {
  return std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(duration / dt - 1e-9)));
}

}  // namespace

// ------------------------------------------------------------------------------------------------
std::string HandheldOptions::validate() const {
  if (!box_center.allFinite()) return "box_center: must be finite";
  if (!box_size.allFinite() || (box_size.array() <= 0.0).any())
    return "box_size: every component must be finite and > 0";
  if (!positive(duration)) return "duration: must be finite and > 0";
  if (!positive(speed_min)) return "speed_min: must be finite and > 0";
  if (!positive(speed_max) || speed_max < speed_min) return "speed_max: must be >= speed_min";
  if (!positive(max_turn_rate)) return "max_turn_rate: must be finite and > 0";
  if (!nonNegative(angular_speed)) return "angular_speed: must be finite and >= 0";
  if (!nonNegative(max_pitch) || max_pitch > 1.4) return "max_pitch: must be in [0, 1.4] rad";
  if (!nonNegative(max_roll) || max_roll > 1.4) return "max_roll: must be in [0, 1.4] rad";
  if (!positive(knot_dt) || knot_dt > 1.0) return "knot_dt: must be in (0, 1] s";
  if (!look_axis_in_I.allFinite() || look_axis_in_I.norm() < 1e-9)
    return "look_axis_in_I: must be a finite non-zero vector";
  if (!up_axis_in_I.allFinite() || up_axis_in_I.norm() < 1e-9)
    return "up_axis_in_I: must be a finite non-zero vector";
  if (look_axis_in_I.normalized().cross(up_axis_in_I.normalized()).norm() < 0.1)
    return "up_axis_in_I: must not be (nearly) parallel to look_axis_in_I";
  return "";
}

Se3Spline handheldTrajectory(const HandheldOptions& o, std::uint64_t seed) {
  if (const std::string e = o.validate(); !e.empty())
    throw std::invalid_argument("HandheldOptions." + e);
  PortableRng rng(PortableRng::mixSeed(seed, 11));
  const double dt = o.knot_dt;
  const std::size_t N = numSegments(o.duration, dt) + 3;
  const Vec3 half = 0.5 * o.box_size;
  const Vec3 lo = o.box_center - half, hi = o.box_center + half;

  // ---- position: steer towards random targets at a random, never-zero speed ----
  // Control differences are speed_k * dt * dir_k with speed_k in [speed_min, speed_max] and dir_k
  // turning by <= max_turn_rate * dt per knot: |v(t)| <= speed_max exactly (convex combination),
  // and |v(t)| >= speed_min * cos(2 max_turn_rate dt) before the final fit-into-box squash.
  const Vec3 target_half = 0.35 * o.box_size;
  auto randomTarget = [&]() {
    const double x = rng.uniform(-1.0, 1.0), y = rng.uniform(-1.0, 1.0), z = rng.uniform(-1.0, 1.0);
    return Vec3(o.box_center + Vec3(x, y, z).cwiseProduct(target_half));
  };
  const double switch_radius = std::max(0.1, 0.15 * o.box_size.head<2>().minCoeff());
  const Vec3 wall_margin = 0.25 * o.box_size;

  std::vector<Vec3> c(N);
  c[0] = o.box_center;
  {
    const double x = rng.uniform(-0.5, 0.5), y = rng.uniform(-0.5, 0.5), z = rng.uniform(-0.5, 0.5);
    c[0] += Vec3(x, y, z).cwiseProduct(target_half);
  }
  const double heading0 = rng.uniform(0.0, 2.0 * kPi);
  Vec3 dir(std::cos(heading0), std::sin(heading0), 0.0);
  Vec3 target = randomTarget();
  double time_on_target = 0.0;
  const double speed_mid = 0.5 * (o.speed_min + o.speed_max);
  const double speed_half = 0.5 * (o.speed_max - o.speed_min);
  const double a_speed = std::exp(-dt / 2.0);  // speed OU process, 2 s correlation time
  double x_speed = rng.normal();
  const double max_turn = o.max_turn_rate * dt;
  for (std::size_t k = 0; k + 1 < N; ++k) {
    const double speed = speed_mid + speed_half * std::tanh(x_speed);
    x_speed = a_speed * x_speed + std::sqrt(1.0 - a_speed * a_speed) * rng.normal();
    if ((target - c[k]).norm() < switch_radius || time_on_target > 6.0) {
      target = randomTarget();
      time_on_target = 0.0;
    }
    time_on_target += dt;
    Vec3 desired = (target - c[k]).normalized();
    for (int a = 0; a < 3; ++a) {  // soft walls: push inwards inside the margin
      const double m = wall_margin[a];
      const double dl = c[k][a] - lo[a], dh = hi[a] - c[k][a];
      if (dl < m) desired[a] += 3.0 * std::pow((m - dl) / m, 2);
      if (dh < m) desired[a] -= 3.0 * std::pow((m - dh) / m, 2);
    }
    if (desired.norm() > 1e-12) {
      desired.normalize();
      const Vec3 axis = dir.cross(desired);
      const double angle = std::atan2(axis.norm(), dir.dot(desired));
      if (angle > 1e-12) {
        const Vec3 ax = axis.norm() > 1e-12 ? Vec3(axis.normalized()) : Vec3::UnitZ();
        dir = Eigen::AngleAxisd(std::min(angle, max_turn), ax) * dir;
        dir.normalize();
      }
    }
    c[k + 1] = c[k] + speed * dt * dir;
  }
  // Hard guarantee: fit the control polygon into the box shrunk by 1 mm (shift, or scale about
  // its own extent if larger); the spline lies in the control points' convex hull.
  for (int a = 0; a < 3; ++a) {
    const double lo_a = lo[a] + std::min(1e-3, 0.25 * o.box_size[a]);
    const double hi_a = hi[a] - std::min(1e-3, 0.25 * o.box_size[a]);
    double cmin = c[0][a], cmax = c[0][a];
    for (const auto& ck : c) cmin = std::min(cmin, ck[a]), cmax = std::max(cmax, ck[a]);
    if (cmax - cmin > hi_a - lo_a) {
      const double scale = (hi_a - lo_a) / (cmax - cmin);
      for (auto& ck : c) ck[a] = lo_a + (ck[a] - cmin) * scale;
    } else if (cmin < lo_a) {
      for (auto& ck : c) ck[a] += lo_a - cmin;
    } else if (cmax > hi_a) {
      for (auto& ck : c) ck[a] -= cmax - hi_a;
    }
  }

  // ---- orientation: look frame L (x forward, y left, z up) = Rz(yaw) Ry(pitch) Rx(roll) ----
  // yaw rate = r0 + sum B_i cos(w_i t + phi_i): RMS 0.8 * angular_speed with a constant part so
  // the camera sweeps round the room; pitch / roll are bounded sine sums.
  const double Om = o.angular_speed;
  const double r0 = rng.sign() * 0.3 * Om;
  const double B = std::sqrt(2.0 * (0.64 - 0.09) / 3.0) * Om;
  std::array<double, 3> wy{}, py{};
  for (int i = 0; i < 3; ++i) {
    wy[i] = rng.uniform(0.6, 2.5) * std::max(Om, 0.1);
    py[i] = rng.uniform(0.0, 2.0 * kPi);
  }
  const double yaw0 = rng.uniform(0.0, 2.0 * kPi);
  const SineSum pitch(rng, 0.9 * o.max_pitch, 1.5 * std::max(Om, 0.1), 4.0 * std::max(Om, 0.1));
  const SineSum roll(rng, 0.9 * o.max_roll, 1.0 * std::max(Om, 0.1), 3.0 * std::max(Om, 0.1));

  // R_ItoL from the look / up axes expressed in I: columns of R_LtoI are x_L, y_L, z_L in I.
  const Vec3 xL = o.look_axis_in_I.normalized();
  const Vec3 zL = (o.up_axis_in_I - o.up_axis_in_I.dot(xL) * xL).normalized();
  Mat3 R_LtoI;
  R_LtoI.col(0) = xL;
  R_LtoI.col(1) = zL.cross(xL);
  R_LtoI.col(2) = zL;
  const Mat3 R_ItoL = R_LtoI.transpose();

  std::vector<Pose> poses(N);
  for (std::size_t k = 0; k < N; ++k) {
    const double t = (static_cast<double>(k) - 1.0) * dt;  // control point k is centred here
    double yaw = yaw0 + r0 * t;
    for (int i = 0; i < 3; ++i) yaw += B / wy[i] * (std::sin(wy[i] * t + py[i]) - std::sin(py[i]));
    const Mat3 R_LtoG = rotZ(yaw) * rotY(pitch.value(t)) * rotX(roll.value(t));
    poses[k] = Pose(Mat3(R_LtoG * R_ItoL), c[k]);
  }
  return Se3Spline::fromControlPoses(0.0, dt, poses);
}

// ------------------------------------------------------------------------------------------------
std::string DrivingOptions::validate() const {
  if (!positive(duration) || duration > 1e5) return "duration: must be in (0, 1e5] s";
  if (!positive(speed_min)) return "speed_min: must be finite and > 0";
  if (!positive(speed_max) || speed_max < speed_min) return "speed_max: must be >= speed_min";
  if (!positive(max_yaw_rate)) return "max_yaw_rate: must be finite and > 0";
  if (!positive(max_lateral_accel)) return "max_lateral_accel: must be finite and > 0";
  if (!positive(max_longitudinal_accel)) return "max_longitudinal_accel: must be finite and > 0";
  if (!std::isfinite(imu_height)) return "imu_height: must be finite";
  if (!nonNegative(heave_amplitude)) return "heave_amplitude: must be finite and >= 0";
  if (!nonNegative(max_pitch) || max_pitch > 0.5) return "max_pitch: must be in [0, 0.5] rad";
  if (!nonNegative(max_roll) || max_roll > 0.5) return "max_roll: must be in [0, 0.5] rad";
  if (!positive(knot_dt) || knot_dt > 1.0) return "knot_dt: must be in (0, 1] s";
  return "";
}

Se3Spline drivingTrajectory(const DrivingOptions& o, std::uint64_t seed) {
  if (const std::string e = o.validate(); !e.empty())
    throw std::invalid_argument("DrivingOptions." + e);
  PortableRng rng(PortableRng::mixSeed(seed, 21));
  const double dt = o.knot_dt;
  const std::size_t N = numSegments(o.duration, dt) + 3;
  const double t_first = -dt, t_last = (static_cast<double>(N) - 2.0) * dt;

  // ---- speed: v = mid + half * S(t), |S| <= 1, so v in [speed_min, speed_max]; the sine
  // frequencies are capped so that |dv/dt| <= max_longitudinal_accel. ----
  const double v_mid = 0.5 * (o.speed_min + o.speed_max);
  const double v_half = 0.5 * (o.speed_max - o.speed_min);
  const double w_cap = v_half > 0.0 ? std::min(1.0, o.max_longitudinal_accel / v_half) : 1.0;
  const SineSum S(rng, 1.0, 0.3 * w_cap, w_cap);
  auto speed = [&](double t) { return v_mid + v_half * S.value(t); };
  auto longAccel = [&](double t) { return v_half * S.derivative(t); };

  // ---- road: straights and raised-cosine turns; curvature kappa(t) [1/m], yaw rate = kappa v ----
  struct Turn {
    double start, length, kappa_peak;
  };
  std::vector<Turn> turns;
  for (double t = t_first + rng.uniform(1.0, 4.0); t < t_last;) {
    const double len = rng.uniform(4.0, 9.0);
    const double angle = rng.sign() * rng.uniform(0.3, 1.6);
    // kappa_peak from the turn angle: angle = kappa_peak * int bump(t) v(t) dt (midpoint rule).
    double integral = 0.0, v_peak = 0.0;
    constexpr int kSteps = 400;
    for (int m = 0; m < kSteps; ++m) {
      const double tau = (m + 0.5) / kSteps;
      const double v = speed(t + tau * len);
      integral += 0.5 * (1.0 - std::cos(2.0 * kPi * tau)) * v * len / kSteps;
      v_peak = std::max(v_peak, v);
    }
    v_peak = std::max(v_peak, speed(t + len));
    const double kappa_max =
        std::min(o.max_yaw_rate / v_peak, o.max_lateral_accel / (v_peak * v_peak));
    const double kappa = std::clamp(angle / integral, -kappa_max, kappa_max);
    turns.push_back({t, len, kappa});
    t += len + rng.uniform(3.0, 8.0);
  }
  auto curvature = [&](double t) {
    for (const auto& tr : turns)
      if (t >= tr.start && t <= tr.start + tr.length)
        return tr.kappa_peak * 0.5 * (1.0 - std::cos(2.0 * kPi * (t - tr.start) / tr.length));
    return 0.0;
  };

  // ---- suspension and road roughness ----
  const double k_pitch = 0.6 * o.max_pitch / o.max_longitudinal_accel;  // nose dives on braking
  const double k_roll = 0.6 * o.max_roll / o.max_lateral_accel;         // rolls out of the turn
  const SineSum rough_pitch(rng, 0.4 * o.max_pitch, 2.0 * kPi * 0.8, 2.0 * kPi * 2.0);
  const SineSum rough_roll(rng, 0.4 * o.max_roll, 2.0 * kPi * 0.8, 2.0 * kPi * 2.0);
  const SineSum heave(rng, o.heave_amplitude, 2.0 * kPi * 1.0, 2.0 * kPi * 2.0);

  // ---- integrate the planar path (midpoint rule, 20 sub-steps per knot) ----
  std::vector<Pose> poses(N);
  double x = 0.0, y = 0.0, yaw = 0.0;
  // Start exactly at the origin heading +x at t = 0: integrate the first knot interval backwards.
  {
    constexpr int kSub = 20;
    const double h = dt / kSub;
    for (int m = 0; m < kSub; ++m) {
      const double tm = -(m + 0.5) * h;
      const double v = speed(tm);
      const double yaw_m = yaw - 0.5 * h * curvature(tm) * v;
      x -= h * v * std::cos(yaw_m);
      y -= h * v * std::sin(yaw_m);
      yaw -= h * curvature(tm) * v;
    }
  }
  for (std::size_t k = 0; k < N; ++k) {
    const double t = t_first + static_cast<double>(k) * dt;
    const double v = speed(t);
    const double a_long = longAccel(t);
    const double a_lat = curvature(t) * v * v;
    const double pitch = -k_pitch * a_long + rough_pitch.value(t);
    const double roll = k_roll * a_lat + rough_roll.value(t);
    const double z = o.imu_height + heave.value(t);
    poses[k] = Pose(Mat3(rotZ(yaw) * rotY(pitch) * rotX(roll)), Vec3(x, y, z));
    if (k + 1 == N) break;
    constexpr int kSub = 20;
    const double h = dt / kSub;
    for (int m = 0; m < kSub; ++m) {
      const double tm = t + (m + 0.5) * h;
      const double vm = speed(tm);
      const double yaw_m = yaw + 0.5 * h * curvature(tm) * vm;
      x += h * vm * std::cos(yaw_m);
      y += h * vm * std::sin(yaw_m);
      yaw += h * curvature(tm) * vm;
    }
  }
  return Se3Spline::fromControlPoses(0.0, dt, poses);
}

}  // namespace esvio::sim
