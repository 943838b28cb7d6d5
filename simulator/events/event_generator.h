#pragma once
// Per-pixel event generation from log intensity, as an ideal DVS pixel plus the non-idealities
// that are properties of the pixel itself (threshold mismatch, threshold noise, refractory period,
// photoreceptor bandwidth). Background noise lives in NoiseInjector.
//
// Model (ESIM, Rebecq et al. 2018; v2e, Hu et al. 2021): L = log(eps + I). Each pixel keeps a
// reference level L_ref. Between two renders at t0 and t1 the log intensity is taken as linear in
// time; every time it crosses L_ref + C+ (or L_ref - C-), an event of polarity +1 (-1) is emitted at
// the interpolated crossing time and L_ref moves to the crossed level. A large change gives several
// events in one interval. Invariant after every step: L_ref - C- < L(t1) < L_ref + C+.
#include <opencv2/core.hpp>

#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/events.h"

namespace esvio::sim {

struct EventGeneratorOptions {
  double C_pos = 0.2;                 ///< nominal ON contrast threshold (log units)
  double C_neg = 0.2;                 ///< nominal OFF contrast threshold (log units)
  double threshold_mismatch = 0.0;    ///< std of the frozen per-pixel thresholds (log units)
  double threshold_noise = 0.0;       ///< std of a fresh per-event threshold perturbation
  double min_threshold = 0.01;        ///< thresholds are clamped to at least this
  double refractory_period = 0.0;     ///< s; crossings closer than this to the last event are lost
  /// eps in L = log(eps + I), I linear in [0, 1]. 0.02 keeps the darkest texels (I ~ 0) from
  /// turning rendering noise into event storms, as the lin-log response of real pixels does.
  double log_eps = 0.02;
  /// Photoreceptor low-pass cut-off [Hz] at full intensity I = 1; it scales with intensity
  /// (fc(I) = lowpass_cutoff_hz * max(I, 0.05)), as in v2e. 0 disables the filter.
  double lowpass_cutoff_hz = 0.0;
  uint64_t seed = 1;
  /// stepWarped: evaluate a warped sample only when a bound from its lookups' pixel ranges says
  /// it may leave the threshold band (or a crossing needs it as the start of its segment).
  /// Exact: the events are the same bit for bit (tests/sim_events); false samples every one, the
  /// path before 2026-12-24 (bench_sim_events keeps it as a baseline). Not used with the
  /// low-pass filter, whose state needs every sample.
  bool warp_sample_bounds = true;

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

class EventGenerator {
 public:
  EventGenerator(int width, int height, const EventGeneratorOptions& options);

  /// Starts (or restarts) the pixels at intensity image I (CV_32FC1, linear, width x height) at
  /// time t: the references are set to the current log intensity, no events.
  void reset(const cv::Mat& intensity, double t);

  /// Advances to the render at time t > last time and appends the events in (t_last, t] to
  /// `out`, sorted by time (ties by pixel index, so the order is deterministic).
  /// Throws std::invalid_argument for a wrong image size/type or non-increasing t.
  void step(const cv::Mat& intensity, double t, core::EventArray* out);

  /// Motion-compensated step to time t (the render interval (t_, t]). Log intensities L0 (render
  /// at t_) and L1 (render at t), CV_32FC1 from logImage(); displacement fields d0 (CV_32FC2,
  /// where the surface seen at each pixel at t_ is at time t, minus the pixel) and d1 (the pixel
  /// minus where the surface seen at it at time t was at t_). Pixel x at fraction a of the
  /// interval sees
  ///   L(x, a) = (1 - a) L0(x - a d0(x)) + a L1(x + (1 - a) d1(x))
  /// (bicubic lookups clamped to the four nearest pixels; exact at a = 0 and 1; each term is the
  /// render nearest in time warped along the motion, the blend hides occlusion seams). It is
  /// sampled n = ceil(max(|d0|, |d1|) / sample_px) times (at most max_samples) per pixel and is
  /// linear in time between samples, as in step(). The
  /// pixel state must be that of L0 (after reset()/step()/stepWarped() on the render at t_).
  /// `intensity1` drives the low-pass cut-off. Output as step().
  ///
  /// H0, H1 (optional, both or neither): the log of the renders' half-pixel images
  /// (render::RenderResult::intensity_half, (2 height - 1) x (2 width - 1)). With them the warped
  /// lookups read the pixel-sized box average at the shifted position from the half-pixel grid
  /// instead of interpolating L0 / L1, whose pixels are already box averages: a cubic through
  /// box-filtered samples loses the texture between them, so that warped pixels fire fewer and
  /// later events the further renders are apart (simulator/README.md, fidelity).
  ///
  /// c0, c1 (optional, both or neither, CV_32FC2): the paths' curvature. A surface's image path
  /// over an interval is not straight when the camera turns or changes speed, and a long interval
  /// (the render floor on slow motions) makes the chord's error a timestamp error. With them the
  /// lookups follow the parabola through the surface's positions at both ends and at mid-interval:
  ///   L(x, a) = (1 - a) L0(x - a d0 - a (1 - a) c0) + a L1(x + (1 - a) d1 + a (1 - a) c1)
  /// with c = 4 (m - d / 2), m the displacement to mid-interval (Simulation::displacementField).
  /// Without them (or with zero fields) the paths are the straight ones above, bit for bit.
  void stepWarped(const cv::Mat& L0, const cv::Mat& d0, const cv::Mat& L1, const cv::Mat& d1,
                  const cv::Mat& intensity1, double sample_px, int max_samples, double t,
                  core::EventArray* out, const cv::Mat* H0 = nullptr, const cv::Mat* H1 = nullptr,
                  const cv::Mat* c0 = nullptr, const cv::Mat* c1 = nullptr);

  /// stepWarped in three parts, so that a caller can spread one step's rows over threads
  /// (Simulation with threads = 2). beginWarped takes stepWarped's arguments but `out`, and
  /// splits the rows into `bands` bands of (nearly) equal height, one band when
  /// rowsIndependent() is false; the images passed must live until endWarped. `l0_is_last_l1`:
  /// the caller promises that L0 (and H0) are the very images passed as L1 (H1) at the last step,
  /// unchanged since; their pixel ranges are then taken over instead of made again (the same
  /// values; also checked by address). warpBand(b) runs
  /// band b: bands of one step may run concurrently with each other (they write disjoint pixels
  /// and their own buffers), nothing else of this generator may. endWarped appends the step's
  /// events to `out` as stepWarped does. Events, pixel state and statistics are stepWarped's bit
  /// for bit, whatever the number of bands and the order they run in. warpBand / endWarped throw
  /// std::logic_error when called out of turn.
  void beginWarped(const cv::Mat& L0, const cv::Mat& d0, const cv::Mat& L1, const cv::Mat& d1,
                   const cv::Mat& intensity1, double sample_px, int max_samples, double t,
                   int bands, const cv::Mat* H0 = nullptr, const cv::Mat* H1 = nullptr,
                   const cv::Mat* c0 = nullptr, const cv::Mat* c1 = nullptr,
                   bool l0_is_last_l1 = false);
  int warpBands() const;  ///< bands of the step begun (0 when none is)
  void warpBand(int b);
  void endWarped(core::EventArray* out);
  /// Pixels are independent within a step unless per-event threshold noise is on: its draws come
  /// from one random generator in pixel order.
  bool rowsIndependent() const { return opt_.threshold_noise <= 0.0; }

  /// L = log(log_eps + max(I, 0)) in single precision (cv::log: SIMD polynomial; measured error
  /// against std::log in double < 1e-6 log units on [0, 1], test LogImageMatchesStdLog), i.e.
  /// five orders of magnitude below any contrast threshold. Computed in place in *L (its buffer
  /// is reused when its size and type fit); throws std::invalid_argument when *L shares the
  /// input's data.
  static void logImage(const cv::Mat& intensity, double log_eps, cv::Mat* L);

  double time() const { return t_; }
  bool initialized() const { return initialized_; }
  /// Frozen per-pixel thresholds (CV_64FC1), for tests and for integrating events back.
  const cv::Mat& thresholdPos() const { return C_pos_; }
  const cv::Mat& thresholdNeg() const { return C_neg_; }
  /// The log intensity the pixels currently see (after the low-pass filter), CV_64FC1.
  const cv::Mat& logIntensity() const { return L_; }
  const cv::Mat& reference() const { return L_ref_; }

  /// stepWarped's intermediate samples (a < 1) since construction: how many the pixels took and
  /// how many of them were evaluated (the rest were bounded inside the band:
  /// EventGeneratorOptions::warp_sample_bounds).
  struct WarpStats {
    uint64_t samples = 0;
    uint64_t evaluated = 0;
  };
  const WarpStats& warpStats() const { return warp_stats_; }

 private:
  void checkImage(const cv::Mat& intensity) const;
  /// Appends pending_ sorted by time (the step's interval is (t_, t_end]).
  void emitPending(double t_end, core::EventArray* out);
  struct Pending {
    double t;
    uint32_t pixel;
    int8_t p;
  };
  /// Events of pixel i while its log intensity goes linearly from L0 at t0 to L1 at t0 + dt,
  /// appended to `pending`.
  void crossings(int i, double L0, double L1, double t0, double dt, std::vector<Pending>& pending);
  double drawThreshold(double frozen);

  int width_, height_;
  EventGeneratorOptions opt_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  cv::Mat C_pos_, C_neg_;      ///< frozen thresholds
  cv::Mat cur_pos_, cur_neg_;  ///< thresholds for the next crossing (frozen + per-event noise)
  cv::Mat L_;              ///< log intensity at t_ (filtered)
  cv::Mat L_ref_;          ///< reference levels
  std::vector<double> t_last_event_;
  double t_ = 0.0;
  bool initialized_ = false;
  WarpStats warp_stats_;
  cv::Mat block_range_[2];  ///< stepWarped's 2 x 2 lookup ranges (lo, hi), reused buffers
  cv::Mat pixel_range_[4];             ///< stepWarped's per-pixel 3 x 3 half-pixel ranges, reused
  /// stepWarped's window ranges, reused: both renders' ranges merged (lo, hi), and per level
  /// (window radius level_radius_[l], at most kMaxWindowLevels) their lo and hi over the window.
  static constexpr int kMaxWindowLevels = 8;
  cv::Mat window_src_[2];
  cv::Mat window_range_[2 * kMaxWindowLevels];
  int level_radius_[kMaxWindowLevels] = {};
  /// The image the side-1 ranges (block_range_[1]; pixel_range_[2, 3]) were made from at the last
  /// step, for beginWarped's take-over; null when they were not made.
  const void* ranges_of_ = nullptr;
  const void* pixel_ranges_of_ = nullptr;
  std::vector<float> block_rows_;
  std::vector<float> reach_buffer_;  ///< stepWarped's per-pixel reach along curved paths, reused

  std::vector<Pending> pending_;  ///< reused buffer for one step's events
  std::vector<Pending> sort_scratch_;  ///< emitPending's scratch
  std::vector<uint32_t> sort_count_;

  /// The step begun by beginWarped: its inputs and what the bands share (read-only to them).
  struct WarpJob {
    const float *L0, *L1, *d0, *d1, *c0, *c1, *H0, *H1, *I;
    const float *block0, *block1;
    const float* range_lo[kMaxWindowLevels];  ///< window ranges per level (beginWarped)
    const float* range_hi[kMaxWindowLevels];
    int level_of[66];  ///< the level to read for a radius 0 .. 65
    bool half, curved, lowpass, can_skip, bounds;
    int hw, hh, max_samples;
    float inv_step;
    double t0, dt, t;
    size_t n_cap;
    bool active;
  };
  struct WarpBand {
    int y0 = 0, y1 = 0;
    std::vector<Pending> pending;  ///< its events in pixel order
    std::vector<float> bounds;     ///< its per-pixel sample bounds, reused
    uint64_t samples = 0, evaluated = 0;
    bool done = false;
  };
  WarpJob job_{};
  std::vector<WarpBand> bands_;
};

}  // namespace esvio::sim

namespace esvio::sim {
/// Per-pixel non-idealities of the named noise presets (see noisePreset() in noise_model.h for
/// what each imitates): "clean" ideal pixels; "default" 3 % threshold mismatch, 0.1 ms refractory;
/// "noisy" 5 % mismatch, 2 % per-event noise, 1 ms refractory, 300 Hz photoreceptor cut-off;
/// "extreme" 8 % / 4 %, 2 ms, 100 Hz; "dvxplorer" as "default"; "prophesee_gen3" as "default"
/// with a 20 us refractory period. Thresholds stay at C = 0.2. False for an unknown name.
bool eventGeneratorPreset(const std::string& name, EventGeneratorOptions* out);
namespace detail {
/// Whether stepWarped's sample bounds take the AVX2 path (default: when the CPU has AVX2). Both
/// paths give the same bounds bit for bit, and bounds only decide which samples are evaluated,
/// so the events never depend on it; the switch is for tests and benchmarks. setWarpAvx2(true)
/// returns false (and changes nothing) on a CPU or build without it.
bool warpAvx2();
bool setWarpAvx2(bool on);
/// Whether stepWarped passes over pixels whose window ranges lie inside their band (default on;
/// exact, so off changes no event: for tests).
bool warpWindowSkip();
void setWarpWindowSkip(bool on);
}  // namespace detail

}  // namespace esvio::sim
