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

Simulation::Simulation(const SimulationOptions& options, const render::Scene& scene,
                       Se3Spline trajectory)
    : opt_(options), traj_(std::move(trajectory)), sampler_(options.sampling) {
  if (std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("SimulationOptions." + e);
  t_ = opt_.t_start;
  t_end_ = opt_.t_start + opt_.duration;
  if (!traj_.contains(t_) || !traj_.contains(t_end_))
    throw std::invalid_argument("Simulation: trajectory covers [" + std::to_string(traj_.t0()) +
                                ", " + std::to_string(traj_.t1()) + "] s, not [" +
                                std::to_string(t_) + ", " + std::to_string(t_end_) + "]");
  gl_ = std::make_shared<render::GlContext>();
  renderer_ = std::make_unique<render::Renderer>(gl_, scene, opt_.render);

  ImuSynthOptions imu = opt_.imu;
  imu.noise = opt_.rig.imu;
  imu.seed = deriveSeed(opt_.seed, 100);
  imu_ = ImuSynthesizer(imu).synthesize(traj_, t_, t_end_);

  const double td = opt_.rig.timeshift_cam_imu;
  for (int i = 0; i < 2; ++i) {
    const core::CameraModel& cam = opt_.rig.cam[i].model;
    EventGeneratorOptions ev = opt_.events;
    ev.seed = deriveSeed(opt_.seed, 10 + i);
    NoiseOptions nz = opt_.noise;
    nz.seed = deriveSeed(opt_.seed, 20 + i);
    gen_[i] = std::make_unique<EventGenerator>(cam.width(), cam.height(), ev);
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
  // Image motion of a point at depth Z and normalised coordinates (x, y) under camera twist
  // (v, w): the rotational part is bounded by |w| (1 + x^2 + y^2) and the translational part by
  // |v| sqrt(1 + x^2 + y^2) / Z; both scaled by the focal length.
  const Kinematics k = traj_.evaluate(tau);
  double speed = 0.0;
  for (int i = 0; i < 2; ++i) {
    const core::CameraCalibration& c = opt_.rig.cam[i];
    const core::Mat3 R_ItoC = c.T_CtoI.R().transpose();
    const core::Vec3 w_C = R_ItoC * k.w_IinI;
    const core::Vec3 v_C =
        R_ItoC * (k.T_ItoG.R().transpose() * k.v_IinG + k.w_IinI.cross(c.T_CtoI.p));
    const core::Vec4& F = c.model.intrinsics();
    double r2 = 0.0;
    for (double u : {0.0, static_cast<double>(c.model.width() - 1)})
      for (double v : {0.0, static_cast<double>(c.model.height() - 1)})
        r2 = std::max(r2, std::pow((u - F[2]) / F[0], 2) + std::pow((v - F[3]) / F[1], 2));
    double z_min = std::numeric_limits<double>::infinity();
    if (!last[i].depth.empty()) cv::minMaxLoc(last[i].depth, &z_min, nullptr);
    z_min = std::max(std::isfinite(z_min) ? z_min : 1e3, 0.05);
    const double f = std::max(F[0], F[1]);
    speed = std::max(speed, f * (w_C.norm() * (1.0 + r2) + v_C.norm() * std::sqrt(1.0 + r2) / z_min));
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
