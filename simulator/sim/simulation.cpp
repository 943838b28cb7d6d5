#include "simulator/sim/simulation.h"

#include <Eigen/LU>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <future>
#include <limits>
#include <stdexcept>
#include <thread>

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

SimulationOptions baselineOptions(SimulationOptions o) {
  o.interpolation = Interpolation::kLinear;
  o.sampling.max_pixel_motion = 0.5;
  o.sampling.max_log_change = 0.5;
  o.render.supersampling = 2;
  o.render.separate_depth_pass = false;
  o.render.fine_resampling = false;
  o.render.textures = render::RendererOptions::TextureStorage::kSrgb8;
  o.render.draw_order = render::RendererOptions::DrawOrder::kAsLoaded;
  o.render.texture_footprint_px = 0.0;
  return o;
}

std::string SimulationOptions::validate() const {
  if (std::string e = rig.validate(); !e.empty()) return "rig." + e;
  if (threads < 1 || threads > 2) return "threads: must be 1 or 2";
  if (!(mc_render_pixel_motion >= 0.0) || !std::isfinite(mc_render_pixel_motion))
    return "mc_render_pixel_motion: must be > 0 (or 0: automatic)";
  if (!(mc_min_rate_hz >= 0.0) || !std::isfinite(mc_min_rate_hz))
    return "mc_min_rate_hz: must be > 0 (or 0: automatic)";
  if (!(mc_sample_pixel_motion >= 0.0) || !std::isfinite(mc_sample_pixel_motion))
    return "mc_sample_pixel_motion: must be > 0 (or 0: automatic)";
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
// Per pixel: normalised undistorted coordinates and the Jacobian d(pixel)/d(normalised), the
// inverse of the central-difference derivative of the undistortion map (one-sided at the border).
// Used to turn a displacement of normalised coordinates into pixels: exact to first order, and
// the displacements between renders are a few pixels.
void precomputeRays(const core::CameraModel& cam, cv::Mat* xn, cv::Mat* J) {
  const int w = cam.width(), h = cam.height();
  const float nan = std::numeric_limits<float>::quiet_NaN();
  xn->create(h, w, CV_32FC2);
  J->create(h, w, CV_32FC4);
  std::vector<core::Vec2> n(static_cast<size_t>(w) * h);
  std::vector<char> ok(n.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      ok[i] = cam.undistort(core::Vec2(x, y), &n[i]) && n[i].allFinite();
      xn->at<cv::Vec2f>(y, x) =
          ok[i] ? cv::Vec2f(static_cast<float>(n[i].x()), static_cast<float>(n[i].y()))
                : cv::Vec2f(nan, nan);
    }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int xa = std::max(x - 1, 0), xb = std::min(x + 1, w - 1);
      const int ya = std::max(y - 1, 0), yb = std::min(y + 1, h - 1);
      const size_t ia = static_cast<size_t>(y) * w + xa, ib = static_cast<size_t>(y) * w + xb;
      const size_t ja = static_cast<size_t>(ya) * w + x, jb = static_cast<size_t>(yb) * w + x;
      cv::Vec4f& out = J->at<cv::Vec4f>(y, x);
      if (!(ok[ia] && ok[ib] && ok[ja] && ok[jb]) || xb == xa || yb == ya) {
        out = cv::Vec4f(nan, nan, nan, nan);
        continue;
      }
      core::Mat22 A;  // columns: d(xn)/du, d(xn)/dv
      A.col(0) = (n[ib] - n[ia]) / (xb - xa);
      A.col(1) = (n[jb] - n[ja]) / (yb - ya);
      const core::Mat22 Ji = A.inverse();
      out = cv::Vec4f(static_cast<float>(Ji(0, 0)), static_cast<float>(Ji(0, 1)),
                      static_cast<float>(Ji(1, 0)), static_cast<float>(Ji(1, 1)));
    }
}

void checkOptionsAndRange(const SimulationOptions& opt, const Se3Spline& traj) {
  if (std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("SimulationOptions." + e);
  const double t0 = opt.t_start, t1 = opt.t_start + opt.duration;
  if (!traj.contains(t0) || !traj.contains(t1))
    throw std::invalid_argument("Simulation: trajectory covers [" + std::to_string(traj.t0()) +
                                ", " + std::to_string(traj.t1()) + "] s, not [" +
                                std::to_string(t0) + ", " + std::to_string(t1) + "]");
}

ImuSynthesizer imuSynthesizer(const SimulationOptions& opt) {
  ImuSynthOptions imu = opt.imu;
  imu.noise = opt.rig.imu;
  imu.seed = deriveSeed(opt.seed, 100);
  return ImuSynthesizer(imu);
}

ImuSynthResult synthesizeImu(const SimulationOptions& opt, const Se3Spline& traj) {
  return imuSynthesizer(opt).synthesize(traj, opt.t_start, opt.t_start + opt.duration);
}
}  // namespace

ImuSynthResult simulateImu(const SimulationOptions& options, const Se3Spline& trajectory) {
  checkOptionsAndRange(options, trajectory);
  return synthesizeImu(options, trajectory);
}

Simulation::Simulation(const SimulationOptions& options, const render::Scene& scene,
                       Se3Spline trajectory)
    : opt_(options), traj_(std::move(trajectory)), sampler_([&] {
        AdaptiveSamplingOptions s = options.sampling;
        if (options.interpolation == Interpolation::kMotionCompensated) {
          s.max_pixel_motion = options.warpRenderPixelMotion();
          s.min_rate_hz = options.warpMinRateHz();
        }
        return s;
      }()) {
  checkOptionsAndRange(opt_, traj_);
  t_ = opt_.t_start;
  t_end_ = opt_.t_start + opt_.duration;
  gl_ = std::make_shared<render::GlContext>();
  render::RendererOptions ro = opt_.render;
  // The warp reads the image at sub-pixel shifts (EventGenerator::stepWarped, H0 / H1).
  ro.half_pixel_intensity = opt_.usesHalfPixels();
  renderer_ = std::make_unique<render::Renderer>(gl_, scene, ro);
  // bench_sim_events, 1 s office / VGA and 2 s desk / 240 x 180 windows, finishing on the workers
  // against this thread: VGA 8.44-8.48 s against 7.90-8.05 s, 240 x 180 2.38-2.39 s against
  // 2.60-2.65 s. The bound lies between the two sensors (43 k and 307 k pixels).
  constexpr int kFinishOnWorkersMaxPixels = 100000;
  finish_on_workers_ = true;
  for (const core::CameraCalibration& c : opt_.rig.cam)
    finish_on_workers_ =
        finish_on_workers_ && c.model.width() * c.model.height() <= kFinishOnWorkersMaxPixels;
  imu_ = std::make_unique<ImuStream>(imuSynthesizer(opt_), traj_, opt_.t_start,
                                     opt_.t_start + opt_.duration);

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
            ok ? cv::Vec2f(static_cast<float>(xn.x()), static_cast<float>(xn.y()))
               : cv::Vec2f(nan, nan);
      }
    noise_[i] = std::make_unique<NoiseInjector>(cam.width(), cam.height(), nz);
    last_[i] = renderer_->render(cameraPose(i, t_), cam);
    gen_[i]->reset(last_[i].intensity, t_ - td);
    if (opt_.interpolation == Interpolation::kMotionCompensated) {
      precomputeRays(cam, &xn_[i], &J_[i]);
      EventGenerator::logImage(last_[i].intensity, opt_.events.log_eps, &log_last_[i]);
      if (!last_[i].intensity_half.empty())
        EventGenerator::logImage(last_[i].intensity_half, opt_.events.log_eps, &log_half_last_[i]);
    }
  }
}

Simulation::~Simulation() = default;

core::Pose Simulation::cameraPose(int i, double tau) const {
  return traj_.pose(tau) * opt_.rig.cam[i].T_CtoI;
}

double Simulation::maxPixelSpeed(double tau,
                                 const std::array<render::RenderResult, 2>& last) const {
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
        const double xd =
            (x * v.z() - v.x()) * inv_z + x * y * w.x() - (1 + x * x) * w.y() + y * w.z();
        const double yd =
            (y * v.z() - v.y()) * inv_z + (1 + y * y) * w.x() - x * y * w.y() - x * w.z();
        best = std::max(best, xd * xd + yd * yd);
      }
    }
    speed = std::max(speed, f * std::sqrt(best));
  }
  return speed;
}

float Simulation::displacementField(int i, double tau_from, double tau_to, const cv::Mat& depth,
                                    cv::Mat* d, cv::Mat* c) const {
  // The surface point seen at pixel x (normalised ray r = (xn, 1), depth Z) at tau_from is
  // P = Z r in that camera frame and T_rel P = R P + p in the camera frame at tau_to; dividing by
  // Z (a homogeneous point, so Z = inf is the point at infinity): q = R r + p / Z, and the new
  // normalised coordinates are q.xy / q.z. Their difference to xn is taken to pixels with the
  // per-pixel Jacobian.
  const core::Pose T_rel = cameraPose(i, tau_to).inverse() * cameraPose(i, tau_from);
  const Eigen::Matrix3f R = T_rel.R().cast<float>();
  const Eigen::Vector3f p = T_rel.p.cast<float>();
  // The mid-interval pose only for the curvature (identity otherwise, unused).
  const core::Pose T_mid =
      c ? cameraPose(i, 0.5 * (tau_from + tau_to)).inverse() * cameraPose(i, tau_from)
        : core::Pose();
  const Eigen::Matrix3f Rm = T_mid.R().cast<float>();
  const Eigen::Vector3f pm = T_mid.p.cast<float>();
  const int w = depth.cols, h = depth.rows;
  d->create(h, w, CV_32FC2);
  if (c) c->create(h, w, CV_32FC2);
  // Displacement of ray r at inverse depth inv_z under (R, p), in pixels; false where the point
  // is behind (or at) the camera or the result is not finite.
  auto displace = [&](const Eigen::Matrix3f& R, const Eigen::Vector3f& p, float rx, float ry,
                      float inv_z, const cv::Vec4f& J, float* dx, float* dy) {
    const float qx = R(0, 0) * rx + R(0, 1) * ry + R(0, 2) + p.x() * inv_z;
    const float qy = R(1, 0) * rx + R(1, 1) * ry + R(1, 2) + p.y() * inv_z;
    const float qz = R(2, 0) * rx + R(2, 1) * ry + R(2, 2) + p.z() * inv_z;
    *dx = *dy = 0.0f;
    if (!(qz > 1e-3f)) return false;
    const float ux = qx / qz - rx, uy = qy / qz - ry;
    *dx = J[0] * ux + J[1] * uy;
    *dy = J[2] * ux + J[3] * uy;
    if (std::isfinite(*dx) && std::isfinite(*dy)) return true;
    *dx = *dy = 0.0f;
    return false;
  };
  float best = 0.0f;
#if defined(__SSE2__)
  // Four pixels at a time: displace()'s float operations in its order per lane, its branches as
  // masks (a masked lane is +0, as displace() writes), so the fields are the scalar loop's bit
  // for bit; the largest squared length is exact in any order.
  struct Lanes {
    __m128 R[9], p[3];
  };
  auto lanes = [](const Eigen::Matrix3f& R, const Eigen::Vector3f& p) {
    Lanes l;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) l.R[3 * r + k] = _mm_set1_ps(R(r, k));
      l.p[r] = _mm_set1_ps(p(r));
    }
    return l;
  };
  const Lanes A = lanes(R, p), M = lanes(Rm, pm);
  const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), qz_min = _mm_set1_ps(1e-3f),
               inf = _mm_set1_ps(std::numeric_limits<float>::infinity()),
               abs_mask = _mm_castsi128_ps(_mm_set1_epi32(0x7fffffff)), four = _mm_set1_ps(4.0f),
               half = _mm_set1_ps(0.5f);
  __m128 best4 = zero;
  // Returns the mask of known lanes; *dx, *dy zero elsewhere.
  auto displace4 = [&](const Lanes& L, __m128 rx, __m128 ry, __m128 inv_z, const __m128* J,
                       __m128* dx, __m128* dy) {
    auto row = [&](int r) {
      return _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(L.R[3 * r], rx),
                                              _mm_mul_ps(L.R[3 * r + 1], ry)),
                                   L.R[3 * r + 2]),
                        _mm_mul_ps(L.p[r], inv_z));
    };
    const __m128 qx = row(0), qy = row(1), qz = row(2);
    const __m128 ux = _mm_sub_ps(_mm_div_ps(qx, qz), rx), uy = _mm_sub_ps(_mm_div_ps(qy, qz), ry);
    const __m128 vx = _mm_add_ps(_mm_mul_ps(J[0], ux), _mm_mul_ps(J[1], uy));
    const __m128 vy = _mm_add_ps(_mm_mul_ps(J[2], ux), _mm_mul_ps(J[3], uy));
    const __m128 known =
        _mm_and_ps(_mm_cmpgt_ps(qz, qz_min),
                   _mm_and_ps(_mm_cmplt_ps(_mm_and_ps(vx, abs_mask), inf),
                              _mm_cmplt_ps(_mm_and_ps(vy, abs_mask), inf)));
    *dx = _mm_and_ps(known, vx);
    *dy = _mm_and_ps(known, vy);
    return known;
  };
#endif
  for (int y = 0; y < h; ++y) {
    const float* z = depth.ptr<float>(y);
    const cv::Vec2f* xn = xn_[i].ptr<cv::Vec2f>(y);
    const cv::Vec4f* J = J_[i].ptr<cv::Vec4f>(y);
    cv::Vec2f* out = d->ptr<cv::Vec2f>(y);
    cv::Vec2f* out_c = c ? c->ptr<cv::Vec2f>(y) : nullptr;
    int x = 0;
#if defined(__SSE2__)
    for (; x + 3 < w; x += 4) {
      const __m128 zz = _mm_loadu_ps(z + x);
      const __m128 inv_z = _mm_and_ps(_mm_cmpgt_ps(zz, zero), _mm_div_ps(one, zz));
      const float* r = &xn[x][0];
      const __m128 r01 = _mm_loadu_ps(r), r23 = _mm_loadu_ps(r + 4);
      const __m128 rx = _mm_shuffle_ps(r01, r23, _MM_SHUFFLE(2, 0, 2, 0));
      const __m128 ry = _mm_shuffle_ps(r01, r23, _MM_SHUFFLE(3, 1, 3, 1));
      __m128 Jl[4] = {_mm_loadu_ps(&J[x][0]), _mm_loadu_ps(&J[x + 1][0]),
                      _mm_loadu_ps(&J[x + 2][0]), _mm_loadu_ps(&J[x + 3][0])};
      _MM_TRANSPOSE4_PS(Jl[0], Jl[1], Jl[2], Jl[3]);
      __m128 dx, dy;
      const __m128 known = displace4(A, rx, ry, inv_z, Jl, &dx, &dy);
      float* o = &out[x][0];
      _mm_storeu_ps(o, _mm_unpacklo_ps(dx, dy));
      _mm_storeu_ps(o + 4, _mm_unpackhi_ps(dx, dy));
      best4 = _mm_max_ps(best4, _mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)));
      if (out_c) {
        __m128 mx, my;
        const __m128 both = _mm_and_ps(known, displace4(M, rx, ry, inv_z, Jl, &mx, &my));
        const __m128 cx = _mm_and_ps(both, _mm_mul_ps(four, _mm_sub_ps(mx, _mm_mul_ps(half, dx))));
        const __m128 cy = _mm_and_ps(both, _mm_mul_ps(four, _mm_sub_ps(my, _mm_mul_ps(half, dy))));
        float* oc = &out_c[x][0];
        _mm_storeu_ps(oc, _mm_unpacklo_ps(cx, cy));
        _mm_storeu_ps(oc + 4, _mm_unpackhi_ps(cx, cy));
      }
    }
#endif
    for (; x < w; ++x) {
      const float inv_z = z[x] > 0.0f ? 1.0f / z[x] : 0.0f;  // 1 / inf = 0
      const float rx = xn[x][0], ry = xn[x][1];
      float dx, dy;
      const bool known = displace(R, p, rx, ry, inv_z, J[x], &dx, &dy);
      out[x] = cv::Vec2f(dx, dy);
      best = std::max(best, dx * dx + dy * dy);
      if (out_c) {
        float mx, my;
        out_c[x] = known && displace(Rm, pm, rx, ry, inv_z, J[x], &mx, &my)
                       ? cv::Vec2f(4.0f * (mx - 0.5f * dx), 4.0f * (my - 0.5f * dy))
                       : cv::Vec2f(0.0f, 0.0f);
      }
    }
  }
#if defined(__SSE2__)
  alignas(16) float b4[4];
  _mm_store_ps(b4, best4);
  for (const float b : b4) best = std::max(best, b);
#endif
  return std::sqrt(best);
}

int Simulation::maxWarpSamples() const {
  const double n = 2.0 * std::ceil(opt_.warpRenderPixelMotion() / opt_.warpSamplePixelMotion());
  return static_cast<int>(std::clamp(n, static_cast<double>(kMinMaxWarpSamples), 4096.0));
}

double Simulation::intervalEnd(double t_from, const std::array<render::RenderResult, 2>& last,
                               double log_rate) const {
  const double dt = sampler_.nextInterval(log_rate, maxPixelSpeed(t_from, last));
  const double t1 = t_from + dt;
  return t1 > t_end_ - 0.25 * dt ? t_end_ : t1;  // no sliver at the end
}

bool Simulation::next(SimPacket* packet) {
  if (t_ >= t_end_) return false;
  // With motion-compensated interpolation the next interval depends on the renders only (not on
  // the events: no log-rate bound), so with two threads the renders of the next interval are
  // made while this one's events are generated (render ahead), and each call's events run on the
  // worker. Same renders, same event generator calls in the same order: the same stream.
  const bool render_ahead =
      opt_.threads > 1 && opt_.interpolation == Interpolation::kMotionCompensated;
  std::array<render::RenderResult, 2> r;
  double t1;
  bool rendered = false;
  if (have_ahead_) {
    t1 = ahead_t_;
    r = std::move(ahead_);
    ahead_ = {};
    have_ahead_ = false;
    rendered = true;
  } else {
    t1 = intervalEnd(t_, last_, last_log_rate_);
  }
  const double td = opt_.rig.timeshift_cam_imu;

  packet->t_begin = t_;
  packet->t_end = t1;
  // Per camera: events (+ noise) of the interval from the renders at t_ and t1. The cameras share
  // nothing but read-only options, so with threads = 2 camera 0's events are made on a worker
  // while camera 1 is rendered (the GL context stays on this thread); the output is the same
  // bit for bit whatever the thread count.
  std::array<double, 2> log_rate{0.0, 0.0};
  const bool warp = opt_.interpolation == Interpolation::kMotionCompensated;
  // With the warp a camera's events are three parts: warpBegin (images, fields, the step begun),
  // its generator's row bands, warpEnd (the events, buffers swapped, noise). events() runs them
  // in a row; with two threads the workers share the bands of both cameras (below).
  auto warpBegin = [&](int i, int bands) {
    packet->events[i].clear();
    // The interval's images go to buffers kept per camera (warp_buffers_): at VGA they are
    // megabytes each, and fresh ones every interval cost page faults (about 7 % of a run).
    WarpBuffers& b = warp_buffers_[i];
    EventGenerator::logImage(r[i].intensity, opt_.events.log_eps, &b.L1);
    // d0: where what pixel x shows at t_ is at t1, minus x; d1: x minus where what it shows at
    // t1 was at t_ (the negated field of the render at t1 mapped back to t_).
    // With curved paths, c0 / c1 the curvature of the same paths (d1's negated with it: the
    // path from t1 back to t_ seen as one from t_ to t1).
    const bool curved = opt_.warp_curved_paths;
    displacementField(i, t_, t1, last_[i].depth, &b.d0, curved ? &b.c0 : nullptr);
    displacementField(i, t1, t_, r[i].depth, &b.d1, curved ? &b.c1 : nullptr);
    b.d1 *= -1.0;  // exact, in place
    if (curved) b.c1 *= -1.0;
    const bool half = !r[i].intensity_half.empty() && !log_half_last_[i].empty();
    if (half)
      EventGenerator::logImage(r[i].intensity_half, opt_.events.log_eps, &b.H1);
    else
      b.H1.release();
    gen_[i]->beginWarped(log_last_[i], b.d0, b.L1, b.d1, r[i].intensity,
                         opt_.warpSamplePixelMotion(), maxWarpSamples(), t1 - td, bands,
                         half ? &log_half_last_[i] : nullptr, half ? &b.H1 : nullptr,
                         curved ? &b.c0 : nullptr, curved ? &b.c1 : nullptr,
                         /*l0_is_last_l1=*/true);
  };
  auto warpEnd = [&](int i) {
    WarpBuffers& b = warp_buffers_[i];
    gen_[i]->endWarped(&packet->events[i]);
    // L1 / H1 swap with log_last_ / log_half_last_, whose old images are not needed now.
    std::swap(log_last_[i], b.L1);
    std::swap(log_half_last_[i], b.H1);
    noise_[i]->apply(t_ - td, t1 - td, r[i].intensity, &packet->events[i], &packet->labels[i]);
  };
  auto events = [&](int i) {
    packet->events[i].clear();
    if (warp) {
      warpBegin(i, 1);
      gen_[i]->warpBand(0);
      warpEnd(i);
      return;
    }
    const cv::Mat L_before = gen_[i]->logIntensity().clone();
    gen_[i]->step(r[i].intensity, t1 - td, &packet->events[i]);
    log_rate[i] = AdaptiveSampler::maxLogRate(L_before, gen_[i]->logIntensity(), t1 - t_);
    noise_[i]->apply(t_ - td, t1 - td, r[i].intensity, &packet->events[i], &packet->labels[i]);
  };
  if (render_ahead) {
    if (!rendered)
      for (int i = 0; i < 2; ++i)
        r[i] = renderer_->render(cameraPose(i, t1), opt_.rig.cam[i].model);
    // One worker per camera: the cameras share nothing (each worker writes its own generator,
    // noise source, log_last_[i] and packet->events[i]). This thread draws the next interval's
    // views (GL stays here). On small sensors the views are then finished (Renderer::finish: box
    // averages, lens resampling, depth) by their camera's worker after its events: llvmpipe
    // leaves a core idle during small draws, and finishing there takes that work off the draws,
    // the critical path. At VGA both cores are busy rasterising and the workers' events are as
    // long as the draws, so the views are finished here, where their read-back is in cache
    // (finish_on_workers_; measured in simulator/README.md, cost). finish() is pure: who runs it
    // changes no output bit.
    std::array<render::Renderer::Drawn, 2> drawn;
    std::array<std::promise<bool>, 2> drawn_ready;  // false: no view to finish
    std::array<std::future<bool>, 2> drawn_wait;
    std::array<bool, 2> signalled{false, false};
    for (int i = 0; i < 2; ++i) drawn_wait[i] = drawn_ready[i].get_future();
    auto signal = [&](int i, bool ready) {
      if (signalled[i]) return;
      drawn_ready[i].set_value(ready);
      signalled[i] = true;
    };
    // The workers share the row bands of both cameras' steps (EventGenerator::warpBand): each
    // begins its camera's step, runs its bands, then takes those of the other camera's step that
    // are left; whoever ends a camera's last band ends that step (events, noise). The cameras'
    // loads differ (one sees more texture or motion: 5.1 against 4.6 s of events per simulated
    // second on the office / VGA bench), and without sharing the lighter one's core idled.
    // Bands write disjoint pixels and a step ends after all its bands, so the stream is the same
    // bit for bit (one band per step with per-event threshold noise: rowsIndependent()).
    std::array<std::atomic<int>, 2> next_band{0, 0}, bands_done{0, 0};
    std::array<std::atomic<int>, 2> begun{0, 0};  // 1: begun (bands_of set), 2: failed
    std::array<int, 2> bands_of{0, 0};
    auto runBands = [&](int c) {
      for (;;) {
        const int b = next_band[c].fetch_add(1);
        if (b >= bands_of[c]) return;
        gen_[c]->warpBand(b);
        if (bands_done[c].fetch_add(1) + 1 == bands_of[c]) warpEnd(c);
      }
    };
    std::array<std::exception_ptr, 2> worker_error;
    std::array<std::thread, 2> worker;
    for (int i = 0; i < 2; ++i)
      worker[i] = std::thread([&, i] {
        try {
          try {
            warpBegin(i, kWarpBands);
            bands_of[i] = gen_[i]->warpBands();
          } catch (...) {
            begun[i].store(2);
            begun[i].notify_all();
            throw;
          }
          begun[i].store(1);
          begun[i].notify_all();
          runBands(i);
          const int o = 1 - i;
          begun[o].wait(0);
          if (begun[o].load() == 1) runBands(o);
          if (drawn_wait[i].get()) ahead_[i] = renderer_->finish(std::move(drawn[i]));
        } catch (...) {
          worker_error[i] = std::current_exception();
        }
      });
    try {
      if (t1 < t_end_) {
        // The workers read r, last_ and log_last_: the next views go to drawn, then ahead_.
        ahead_t_ = intervalEnd(t1, r, 0.0);
        for (int i = 0; i < 2; ++i) {
          drawn[i] = renderer_->draw(cameraPose(i, ahead_t_), opt_.rig.cam[i].model);
          if (finish_on_workers_) {
            signal(i, true);
          } else {
            ahead_[i] = renderer_->finish(std::move(drawn[i]));
            signal(i, false);
          }
        }
        have_ahead_ = true;
      }
    } catch (...) {
      for (int i = 0; i < 2; ++i) signal(i, false);
      for (std::thread& w : worker) w.join();
      have_ahead_ = false;
      throw;
    }
    for (int i = 0; i < 2; ++i) signal(i, false);
    // Its draws done, this thread takes bands too: the workers' events are the longer part at
    // VGA (4.9 against 4.3 s per simulated second on the office bench), and the core it would
    // leave idle until they end is the one llvmpipe drew on.
    try {
      for (int c = 0; c < 2; ++c) {
        begun[c].wait(0);
        if (begun[c].load() == 1) runBands(c);
      }
    } catch (...) {
      for (std::thread& w : worker) w.join();
      have_ahead_ = false;
      throw;
    }
    for (std::thread& w : worker) w.join();
    if (worker_error[0] || worker_error[1]) {
      // A worker may have left its view of the next interval unfinished: no render-ahead.
      have_ahead_ = false;
      ahead_ = {};
    }
    for (const std::exception_ptr& e : worker_error)
      if (e) std::rethrow_exception(e);
  } else if (opt_.threads > 1) {
    r[0] = renderer_->render(cameraPose(0, t1), opt_.rig.cam[0].model);
    std::exception_ptr worker_error;
    std::thread worker([&] {
      try {
        events(0);
      } catch (...) {
        worker_error = std::current_exception();
      }
    });
    try {
      r[1] = renderer_->render(cameraPose(1, t1), opt_.rig.cam[1].model);
      events(1);
    } catch (...) {
      worker.join();
      throw;
    }
    worker.join();
    if (worker_error) std::rethrow_exception(worker_error);
  } else {
    r[0] = renderer_->render(cameraPose(0, t1), opt_.rig.cam[0].model);
    events(0);
    r[1] = renderer_->render(cameraPose(1, t1), opt_.rig.cam[1].model);
    events(1);
  }
  last_ = r;
  const double log_rate_max = std::max(log_rate[0], log_rate[1]);
  last_log_rate_ = log_rate_max;
  packet->render = last_;

  packet->imu.clear();
  packet->imu_bias.clear();
  const bool first = imu_->given() == 0;
  core::ImuSample s;
  ImuBias b;
  while (!imu_->done() && imu_->nextTime() <= t1) {
    imu_->next(&s, &b);
    if (s.t > t_ || (first && s.t >= t_)) {
      packet->imu.push_back(s);
      packet->imu_bias.push_back(b);
    }
  }
  t_ = t1;
  return true;
}

}  // namespace esvio::sim
