#pragma once
// The Simulation facade: scene + rig + trajectory + noise -> a time-ordered stream of stereo
// events (with ground-truth labels) and IMU samples, pulled by the consumer one render interval at
// a time. The dataset writer (dataset_writer.h) and in-process estimators consume the same stream.
//
// Per interval (t_k, t_k+1]: both cameras are rendered at t_k+1 (they share render times), each
// camera's EventGenerator turns the change of log intensity into events, its NoiseInjector adds
// labelled noise, and the IMU samples with stamps in (t_k, t_k+1] are attached. The next interval
// is chosen by the AdaptiveSampler from the log-intensity rate of the last interval and the largest
// image speed of the visible scene points (the motion field of the last render's depth under the
// current camera twist, see maxPixelSpeed in simulation.cpp).
//
// Interpolation between renders (SimulationOptions::interpolation):
//  kLinear             today's ESIM path: each pixel's log intensity is linear in time between two
//                      renders, so renders must be sampling.max_pixel_motion (0.5 px) apart.
//  kMotionCompensated  renders are mc_render_pixel_motion (default 12 px with half-pixel images
//                      and curved paths, 8 px with straight ones, else 4 px) apart; in between,
//                      each
//                      pixel's log intensity is predicted by warping both renders along the motion
//                      field (depth of each render + the known trajectory), sampled every
//                      mc_sample_pixel_motion of that pixel's own image motion and linear in
//                      time between those samples (EventGenerator::stepWarped). Static scenes under
//                      static lighting change intensity only through motion, so the log-change
//                      bound of the sampler is not applied to renders in this mode.
//
// Clocks: events are stamped in the camera clock t_cam = tau - timeshift_cam_imu for a render at
// true time tau (Kalibr: t_imu = t_cam + timeshift); the IMU and ground truth are in the IMU clock.
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "estimator/core/events.h"
#include "estimator/core/imu.h"
#include "estimator/core/rig.h"
#include "simulator/events/adaptive_sampler.h"
#include "simulator/events/event_generator.h"
#include "simulator/events/noise_model.h"
#include "simulator/motion/imu_synthesizer.h"
#include "simulator/motion/se3_spline.h"
#include "simulator/render/renderer.h"

namespace esvio::sim {

enum class Interpolation { kLinear, kMotionCompensated };

struct SimulationOptions {
  core::RigCalibration rig;
  /// kLinear stays the default: kMotionCompensated renders 10-15x less (the bundled scenes,
  /// simulator/README.md) but its events are measurably
  /// less exact (simulator/README.md, fidelity table); opt in with esvio_sim --interpolation warp.
  Interpolation interpolation = Interpolation::kLinear;
  /// kMotionCompensated: largest image motion [px] between two renders (the adaptive sampler's
  /// pixel-motion bound for renders).
  /// 0 = automatic: 12 px when the half-pixel images are warped (usesHalfPixels()) along curved
  /// paths (warp_curved_paths), 8 px along straight ones, else 4 px (simulator/README.md: with
  /// half-pixel images the events of renders 8 px apart are closer to the dense reference than
  /// those of renders 4 px apart without; curved paths 12 px apart are as close as straight ones
  /// 8 px apart, "Curved warp paths").
  double mc_render_pixel_motion = 0.0;
  /// kMotionCompensated: renders per second at least (sampling.min_rate_hz is the linear mode's).
  /// 0 = automatic: 50 Hz with half-pixel images (100 Hz until later on 2026-12-25, when the
  /// textures' footprint became 0.75 px: render::RendererOptions::texture_footprint_px;
  /// simulator/README.md, "A render floor of 50 Hz"), else 200 Hz.
  double mc_min_rate_hz = 0.0;
  /// kMotionCompensated: image motion [px] of a pixel between two of its warped samples
  /// (EventGenerator::stepWarped's sample_px). 0 = automatic: with half-pixel images 0.33 px
  /// along curved paths (chosen on the desk / rpg seed 1: median timestamp error 0.142 -> 0.146
  /// ms against 0.25 px, 0.182 at 0.5 px; simulator/README.md, "Curved warp paths") and 0.25 px
  /// along straight ones (the default before 2026-12-25 (night): 0.205 -> 0.169 ms against
  /// 0.5 px; "Images that converge in the supersampling"); else sampling.max_pixel_motion
  /// (0.5 px, the only spacing before 2026-12-25).
  double mc_sample_pixel_motion = 0.0;
  /// kMotionCompensated: warp the renders' half-pixel images (RendererOptions::
  /// half_pixel_intensity; needs an even supersampling, else the output images are warped).
  bool warp_half_pixel = true;
  /// kMotionCompensated: warp along each surface's curved image path (a parabola through its
  /// positions at both renders and at mid-interval) instead of the straight chord between the
  /// renders (EventGenerator::stepWarped's c0 / c1; false: the path before 2026-12-25 (night)).
  /// The chord's error grows with the square of the interval, so it mattered most at the render
  /// floor: office / vector seed 1, 0.1 s from t0 + 0.5 s, median timestamp error 0.267 / 0.291
  /// -> 0.196 / 0.217 ms; and it lets renders be 12 px and samples 0.33 px apart at the
  /// straight warp's fidelity with 8 px and 0.25 px (simulator/README.md, "Curved warp paths").
  bool warp_curved_paths = true;
  double t_start = 0.0;    ///< s, IMU clock; must lie in the trajectory's range
  double duration = 10.0;  ///< s
  EventGeneratorOptions events;
  NoiseOptions noise;
  AdaptiveSamplingOptions sampling;
  ImuSynthOptions imu;
  render::RendererOptions render;
  /// 1 or 2: with 2, one camera's events are made while the other camera is rendered (linear
  /// interpolation), or both cameras' events while the next interval is rendered
  /// (motion-compensated: render ahead). The output does not depend on it.
  int threads = 2;
  /// Seed of everything random; per-camera and per-source streams are derived from it.
  uint64_t seed = 1;

  std::string validate() const;
  /// kMotionCompensated with warp_half_pixel and an even supersampling.
  bool usesHalfPixels() const {
    // The renderer makes half-pixel images of a distorted camera only with fine resampling.
    return interpolation == Interpolation::kMotionCompensated && warp_half_pixel &&
           render.supersampling % 2 == 0 && render.fine_resampling;
  }
  /// mc_render_pixel_motion, mc_min_rate_hz and mc_sample_pixel_motion with 0 resolved.
  double warpRenderPixelMotion() const {
    if (mc_render_pixel_motion > 0.0) return mc_render_pixel_motion;
    return usesHalfPixels() ? (warp_curved_paths ? 12.0 : 8.0) : 4.0;
  }
  double warpMinRateHz() const {
    return mc_min_rate_hz > 0.0 ? mc_min_rate_hz : usesHalfPixels() ? 50.0 : 200.0;
  }
  double warpSamplePixelMotion() const {
    return mc_sample_pixel_motion > 0.0 ? mc_sample_pixel_motion
           : usesHalfPixels()           ? (warp_curved_paths ? 0.33 : 0.25)
                                        : sampling.max_pixel_motion;
  }
};

/// Today's (pre-issue-12) code path, kept as the baseline of the benchmarks and the fidelity
/// report: linear interpolation, renders every 0.5 px, supersampling 2 in a single render pass.
SimulationOptions baselineOptions(SimulationOptions options);

/// One render interval of the stream.
struct SimPacket {
  double t_begin = 0.0, t_end = 0.0;           ///< IMU clock, (t_begin, t_end]
  std::array<core::EventArray, 2> events;      ///< left, right; camera clock, sorted
  std::array<std::vector<uint8_t>, 2> labels;  ///< one EventLabel per event
  std::vector<core::ImuSample> imu;            ///< stamps in (t_begin, t_end]
  std::vector<ImuBias> imu_bias;               ///< ground-truth bias per IMU sample
  /// The renders at t_end (linear intensity, depth), for previews and ground truth.
  std::array<render::RenderResult, 2> render;
};

/// The IMU stream (samples and their ground-truth biases) a Simulation with these options emits
/// on `trajectory` over [t_start, t_start + duration], without a renderer: for datasets that need
/// no events (esvio_sim --no-events). Throws std::invalid_argument like the Simulation.
ImuSynthResult simulateImu(const SimulationOptions& options, const Se3Spline& trajectory);

class Simulation {
 public:
  /// `trajectory` is T_ItoW of the IMU/body over time (W = the scene's world frame, z up).
  /// The scene must outlive the Simulation only until the constructor returns (meshes are
  /// uploaded). Throws std::invalid_argument naming a bad option, or if the trajectory does not
  /// cover [t_start, t_start + duration].
  Simulation(const SimulationOptions& options, const render::Scene& scene, Se3Spline trajectory);
  ~Simulation();

  /// Produces the next interval; false once t_start + duration is reached.
  bool next(SimPacket* packet);

  double time() const { return t_; }
  double tEnd() const { return t_end_; }
  const Se3Spline& trajectory() const { return traj_; }
  const SimulationOptions& options() const { return opt_; }
  /// Pose of camera i (OpenCV axes) in the world at true time tau.
  core::Pose cameraPose(int i, double tau) const;

 private:
  double maxPixelSpeed(double tau, const std::array<render::RenderResult, 2>& last) const;
  /// End of the render interval that starts at t_from after the renders `last` (the adaptive
  /// sampler's step, clipped to the end without a sliver).
  double intervalEnd(double t_from, const std::array<render::RenderResult, 2>& last,
                     double log_rate) const;
  /// Image displacement [px] of the surface seen at each pixel of camera i's render at tau_from
  /// (depth) to where it projects at tau_to (CV_32FC2; 0 where unknown). Returns the largest norm.
  /// With `c`, also the curvature of that surface's path: c = 4 (m - d / 2), m its displacement
  /// to (tau_from + tau_to) / 2, so that x + s d + s (1 - s) c passes through all three positions
  /// (s the fraction of the way to tau_to; 0 where m is unknown). d is the same either way.
  float displacementField(int i, double tau_from, double tau_to, const cv::Mat& depth, cv::Mat* d,
                          cv::Mat* c = nullptr) const;

  /// Normalised undistorted coordinates (x, y) of every kFlowStride-th pixel of each camera, for
  /// the motion-field bound; NaN where undistortion fails.
  static constexpr int kFlowStride = 4;
  /// Cap on warped samples per pixel and render interval: at least 64, and twice the samples of
  /// a pixel moving the renders' full spacing (12 px at 0.33 px: 74), so that a pixel may move
  /// twice as far as the sampler predicted before its samples thin out.
  static constexpr int kMinMaxWarpSamples = 64;
  int maxWarpSamples() const;
  /// Row bands per camera and interval that the two workers share (warp, threads = 2): enough
  /// that the last one to finish leaves the other core idle briefly, few enough that their
  /// bookkeeping is nothing (each band is a few thousand pixels even at 240 x 180).
  static constexpr int kWarpBands = 8;
  std::array<cv::Mat, 2> grid_xy_;
  /// Full resolution (kMotionCompensated): normalised coordinates (CV_32FC2) and the Jacobian
  /// d(pixel)/d(normalised) (CV_32FC4, row-major 2x2) of every pixel; NaN where undistortion fails.
  std::array<cv::Mat, 2> xn_, J_;
  std::array<cv::Mat, 2> log_last_;  ///< log intensity of last_ (CV_32FC1, kMotionCompensated)
  std::array<cv::Mat, 2> log_half_last_;  ///< log of last_'s intensity_half (may be empty)
  /// Per camera, kMotionCompensated: the interval's log images and displacement fields, reused
  /// from interval to interval (Simulation::next).
  struct WarpBuffers {
    cv::Mat L1, H1, d0, d1, c0, c1;
  };
  std::array<WarpBuffers, 2> warp_buffers_;

  SimulationOptions opt_;
  Se3Spline traj_;
  std::shared_ptr<render::GlContext> gl_;
  std::unique_ptr<render::Renderer> renderer_;
  std::array<std::unique_ptr<EventGenerator>, 2> gen_;
  std::array<std::unique_ptr<NoiseInjector>, 2> noise_;
  AdaptiveSampler sampler_;
  /// The IMU, synthesised as the simulation goes (a whole run's samples held ahead grew memory
  /// by 0.11 MB per simulated second).
  std::unique_ptr<ImuStream> imu_;
  std::array<render::RenderResult, 2> last_;
  double t_ = 0.0, t_end_ = 0.0;
  double last_log_rate_ = 0.0;
  /// Render ahead (motion-compensated, two threads): the next interval's end and renders.
  std::array<render::RenderResult, 2> ahead_;
  double ahead_t_ = 0.0;
  bool have_ahead_ = false;
  /// Render ahead: the next interval's views are finished by the event workers (sensors of at
  /// most 100 k pixels per camera) or by the GL thread. Only timing depends on it.
  bool finish_on_workers_ = false;
};

}  // namespace esvio::sim
