#include "simulator/sim/simulation.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace esvio::sim {

namespace {
// Independent seeds for each random stream from the one user seed (splitmix64 finaliser).
uint64_t deriveSeed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9E3779B97F4A7C15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
}  // namespace

std::string SimulationOptions::validate() const {
  if (std::string e = rig.validate(); !e.empty()) return "rig." + e;
  if (!std::isfinite(t_start)) return "t_start: not finite";
  if (!std::isfinite(duration) || duration <= 0.0) return "duration: must be > 0";
  if (std::string e = events.validate(); !e.empty()) return "events." + e;
  if (std::string e = noise.validate(); !e.empty()) return "noise." + e;
  if (std::string e = sampling.validate(); !e.empty()) return "sampling." + e;
  if (std::string e = imu.validate(); !e.empty()) return "imu." + e;
  if (std::string e = render.validate(); !e.empty()) return "render." + e;
  return "";
}

namespace {
void checkOptionsAndRange(const SimulationOptions& opt, const Se3Spline& traj) {
  if (std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("SimulationOptions." + e);
  const double t0 = opt.t_start, t1 = opt.t_start + opt.duration;
  if (!traj.contains(t0) || !traj.contains(t1))
    throw std::invalid_argument("Simulation: trajectory covers [" + std::to_string(traj.t0()) +
                                ", " + std::to_string(traj.t1()) + "] s, not [" +
                                std::to_string(t0) + ", " + std::to_string(t1) + "]");
}

ImuSynthResult synthesizeImu(const SimulationOptions& opt, const Se3Spline& traj) {
  ImuSynthOptions imu = opt.imu;
  imu.noise = opt.rig.imu;
  imu.seed = deriveSeed(opt.seed, 100);
  return ImuSynthesizer(imu).synthesize(traj, opt.t_start, opt.t_start + opt.duration);
}
}  // namespace

ImuSynthResult simulateImu(const SimulationOptions& options, const Se3Spline& trajectory) {
  checkOptionsAndRange(options, trajectory);
  return synthesizeImu(options, trajectory);
}

Simulation::Simulation(const SimulationOptions& options, const render::Scene& scene,
                       Se3Spline trajectory)
    : opt_(options), traj_(std::move(trajectory)), sampler_(options.sampling) {
  checkOptionsAndRange(opt_, traj_);
  t_ = opt_.t_start;
  t_end_ = opt_.t_start + opt_.duration;
  gl_ = std::make_shared<render::GlContext>();
  renderer_ = std::make_unique<render::Renderer>(gl_, scene, opt_.render);
  imu_ = synthesizeImu(opt_, traj_);

  const double td = opt_.rig.timeshift_cam_imu;
  for (int i = 0; i < 2; ++i) {
    const core::CameraModel& cam = opt_.rig.cam[i].model;
    EventGeneratorOptions ev = opt_.events;
    ev.seed = deriveSeed(opt_.seed, 10 + i);
    NoiseOptions nz = opt_.noise;
    nz.seed = deriveSeed(opt_.seed, 20 + i);
    gen_[i] = std::make_unique<EventGenerator>(cam.width(), cam.height(), ev);
    grid_xy_[i].create((cam.height() + kFlowStride - 1) / kFlowStride,
                       (cam.width() + kFlowStride - 1) / kFlowStride, CV_32FC2);
    for (int gy = 0; gy < grid_xy_[i].rows; ++gy)
      for (int gx = 0; gx < grid_xy_[i].cols; ++gx) {
        core::Vec2 xn;
        const bool ok = cam.undistort(core::Vec2(gx * kFlowStride, gy * kFlowStride), &xn);
        const float nan = std::numeric_limits<float>::quiet_NaN();
        grid_xy_[i].at<cv::Vec2f>(gy, gx) =
            ok ? cv::Vec2f(static_cast<float>(xn.x()), static_cast<float>(xn.y())) : cv::Vec2f(nan, nan);
      }
    noise_[i] = std::make_unique<NoiseInjector>(cam.width(), cam.height(), nz);
    last_[i] = renderer_->render(cameraPose(i, t_), cam);
    gen_[i]->reset(last_[i].intensity, t_ - td);
  }
}

Simulation::~Simulation() = default;

core::Pose Simulation::cameraPose(int i, double tau) const {
  return traj_.pose(tau) * opt_.rig.cam[i].T_CtoI;
}

double Simulation::maxPixelSpeed(double tau, const std::array<render::RenderResult, 2>& last) const {
  // Motion field of a static point at normalised (x, y) and depth Z under the camera twist
  // (v, w), both in the camera frame (the interaction matrix of image-based visual servoing):
  //   x' = (x vz - vx) / Z + x y wx - (1 + x^2) wy + y wz
  //   y' = (y vz - vy) / Z + (1 + y^2) wx - x y wy - x wz
  // scaled to pixels by the focal length (distortion changes it by a few percent at most here).
  // Evaluated on every kFlowStride-th pixel of the last render's depth.
  const Kinematics k = traj_.evaluate(tau);
  double speed = 0.0;
  for (int i = 0; i < 2; ++i) {
    const core::CameraCalibration& c = opt_.rig.cam[i];
    const core::Mat3 R_ItoC = c.T_CtoI.R().transpose();
    const core::Vec3 w = R_ItoC * k.w_IinI;
    const core::Vec3 v =
        R_ItoC * (k.T_ItoG.R().transpose() * k.v_IinG + k.w_IinI.cross(c.T_CtoI.p));
    const double f = std::max(c.model.intrinsics()[0], c.model.intrinsics()[1]);
    const cv::Mat& depth = last[i].depth;
    const cv::Mat& grid = grid_xy_[i];
    double best = 0.0;
    for (int gy = 0; gy < grid.rows; ++gy) {
      const cv::Vec2f* g = grid.ptr<cv::Vec2f>(gy);
      const float* z = depth.empty() ? nullptr : depth.ptr<float>(gy * kFlowStride);
      for (int gx = 0; gx < grid.cols; ++gx) {
        const double x = g[gx][0], y = g[gx][1];
        if (!std::isfinite(x)) continue;
        const double Z = z ? std::max(static_cast<double>(z[gx * kFlowStride]), 0.02) : 1e3;
        const double inv_z = std::isfinite(Z) ? 1.0 / Z : 0.0;
        const double xd = (x * v.z() - v.x()) * inv_z + x * y * w.x() - (1 + x * x) * w.y() + y * w.z();
        const double yd = (y * v.z() - v.y()) * inv_z + (1 + y * y) * w.x() - x * y * w.y() - x * w.z();
        best = std::max(best, xd * xd + yd * yd);
      }
    }
    speed = std::max(speed, f * std::sqrt(best));
  }
  return speed;
}

bool Simulation::next(SimPacket* packet) {
  if (t_ >= t_end_) return false;
  const double dt = sampler_.nextInterval(last_log_rate_, maxPixelSpeed(t_, last_));
  double t1 = t_ + dt;
  if (t1 > t_end_ - 0.25 * dt) t1 = t_end_;  // no sliver at the end
  const double td = opt_.rig.timeshift_cam_imu;

  packet->t_begin = t_;
  packet->t_end = t1;
  double log_rate = 0.0;
  for (int i = 0; i < 2; ++i) {
    const core::CameraModel& cam = opt_.rig.cam[i].model;
    render::RenderResult r = renderer_->render(cameraPose(i, t1), cam);
    const cv::Mat L_before = gen_[i]->logIntensity().clone();
    packet->events[i].clear();
    gen_[i]->step(r.intensity, t1 - td, &packet->events[i]);
    noise_[i]->apply(t_ - td, t1 - td, r.intensity, &packet->events[i], &packet->labels[i]);
    log_rate = std::max(log_rate, AdaptiveSampler::maxLogRate(L_before, gen_[i]->logIntensity(),
                                                              t1 - t_));
    last_[i] = r;
  }
  last_log_rate_ = log_rate;
  packet->render = last_;

  packet->imu.clear();
  packet->imu_bias.clear();
  const bool first = imu_next_ == 0;
  while (imu_next_ < imu_.samples.size()) {
    const double ts = imu_.samples[imu_next_].t;
    if (ts > t1) break;
    if (ts > t_ || (first && ts >= t_)) {
      packet->imu.push_back(imu_.samples[imu_next_]);
      packet->imu_bias.push_back(imu_.biases[imu_next_]);
    }
    ++imu_next_;
  }
  t_ = t1;
  return true;
}

}  // namespace esvio::sim
