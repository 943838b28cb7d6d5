#pragma once
// Noise after the fact (esvio_noise, issue 12): adds to an existing dataset directory
// (estimator/io/dataset.h; simulated clean or noisy, or a recording) the noise sources of the
// NoiseInjector that need no render, and writes a complete new dataset. Sweeps over noise levels
// and seeds then simulate (render) a scene once.
//
// Applied after the fact, through the same NoiseInjector as the Simulation:
//   shot noise at the uniform rate shot_rate_hz, leak, hot pixels, timestamp jitter, drops.
// Simulation-time only (they need the renders or the per-pixel generator state):
//   threshold_mismatch, threshold_noise, refractory_period, lowpass_cutoff_hz, C_pos / C_neg /
//   min_threshold / log_eps (EventGeneratorOptions), and shot_dark_gain (the shot rate's
//   dependence on the rendered intensity). loadPostNoiseSpec() refuses them when a YAML sets them
//   and lists them as not applied when they come from a preset.
//
// Equivalence with the Simulation: per camera, the injector is seeded as the Simulation seeds its
// own (PortableRng::mixSeed(seed, 20 + camera)), so the hot pixels of seed N are those esvio_sim
// --seed N gives; the other draws differ (the Simulation draws per render interval, this per
// chunk), so the two agree in distribution, not event by event (tests/post_noise).
//
// Streaming: per camera, the events are processed in chunks (t_k, t_k+1] of at most
// chunk_duration and, past chunk_events events, ended at the next millisecond boundary that keeps
// them under it (boundaries come from /ms_to_idx, so they cost no read). Chunk ends lie half a
// microsecond off the file's microsecond grid, so every stored event falls strictly inside one.
// Memory: the chunk's events (~60 bytes each while injected) plus the readers' /ms_to_idx (8
// bytes per millisecond of recording). Jitter is kept inside the chunk (NoiseInjector), so an
// event is moved to a chunk end when its jitter would cross it: a fraction ~0.8 sigma / T of the
// events (0.04 % at sigma = 50 us, T = 0.1 s; the Simulation clamps the same way at every
// render interval, 1-5 ms).
//
// Threads: HDF5 calls stay on the calling thread (Debian's HDF5 is not thread-safe); with
// threads = 2 the injection of chunk k runs on a worker while chunk k-1 is written and k+1 read.
// The output is the same bit for bit whatever the thread count.
#include <array>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_h5.h"
#include "simulator/events/event_label.h"
#include "simulator/events/noise_model.h"

namespace esvio::sim {

/// What a noise preset or YAML (noise_config.h format) asks esvio_noise to do.
struct PostNoiseSpec {
  std::string name;      ///< the preset or the file, as given
  NoiseOptions applied;  ///< the sources applied after the fact (shot_dark_gain = 0)
  /// Simulation-time-only settings that came from the preset (not written in the YAML) and are
  /// not applied: ("events.threshold_mismatch", 0.03), ("noise.shot_dark_gain", 1), ...
  std::vector<std::pair<std::string, double>> not_applied;
};

/// Reads a preset name or a noise YAML (loadNoiseConfig's format and errors). A YAML that sets a
/// simulation-time-only field to anything but the ideal pixel's value (events.*) or 0
/// (noise.shot_dark_gain) is refused with io::InputError naming the file and the key.
PostNoiseSpec loadPostNoiseSpec(const std::string& preset_or_file);

struct PostNoiseOptions {
  NoiseOptions noise;  ///< shot_dark_gain must be 0 (no intensity after the fact); seed ignored
  uint64_t seed = 1;   ///< per-camera injector seeds are derived from it (see above)
  double chunk_duration = 0.1;          ///< s, at most; whole milliseconds
  std::size_t chunk_events = 1u << 20;  ///< events per chunk and camera, at most (see above)
  io::H5Compression compression = io::H5Compression::kBlosc;  ///< as esvio_sim
  bool overwrite = false;  ///< replace an existing output directory (once the new one is complete)
  int threads = 2;         ///< 1 or 2
  /// Recorded in meta.yaml only: the preset or file, and what of it was not applied.
  std::string noise_name;
  std::vector<std::pair<std::string, double>> not_applied;

  /// Empty when valid, else "field: reason".
  std::string validate() const;
};

struct PostNoiseCameraStats {
  std::size_t events_in = 0, events_out = 0;
  std::array<std::size_t, kNumEventLabels> labels_in{}, labels_out{};
  bool had_labels = false;  ///< false: the input had no labels file; its events count as signal
  double t_begin = 0.0, t_end = 0.0;  ///< camera clock: noise was added over (t_begin, t_end]
  std::size_t chunks = 0, max_chunk_events = 0;  ///< input events of the largest chunk
  std::vector<uint32_t> hot_pixels;              ///< y * width + x of the injector's hot pixels
};

struct PostNoiseStats {
  std::array<PostNoiseCameraStats, 2> cam;
  double t_begin = 0.0, t_end = 0.0;  ///< the span in the IMU clock
};

/// One run of esvio_noise: open and check the input, then run() writes the output.
class PostNoise {
 public:
  /// Checks the input dataset: calib.yaml, events_*.h5, imu.csv present and readable,
  /// labels_*.h5 (optional) as long as the events, ground truth and meta.yaml (optional)
  /// readable. Throws io::InputError (one line, naming the file), std::invalid_argument for bad
  /// options.
  PostNoise(const std::string& in_dir, const PostNoiseOptions& options);
  ~PostNoise();
  PostNoise(const PostNoise&) = delete;
  PostNoise& operator=(const PostNoise&) = delete;

  /// Input events over both cameras (for progress), and the span noise is added over [s].
  std::size_t inputEvents() const;
  double spanDuration() const;

  /// Throws std::invalid_argument unless out_dir may receive the output: not the input, not
  /// inside it nor containing it, and not existing unless overwrite. run() checks it first.
  void checkOutput(const std::string& out_dir) const;

  /// Writes the new dataset into out_dir, atomically (out_dir + ".partial", renamed when
  /// complete): events and labels of both cameras rewritten, every other regular file of the
  /// input copied byte for byte (calib.yaml, imu.csv, imu_bias.csv, groundtruth.txt,
  /// gt_features.csv, gt_points.csv, ...; sub-folders such as preview/ are not copied: they show
  /// the input's events), meta.yaml rewritten (see simulator/README.md).
  /// `progress` is called after each chunk with the input events done so far.
  PostNoiseStats run(const std::string& out_dir,
                     const std::function<void(std::size_t events_done)>& progress = {});

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace esvio::sim
