#pragma once
// The sweep file of esvio_sweep (YAML): what to simulate, with which noise, and which estimator
// variants to run on it. Every sequence (scene x trajectory x rig) is run at every noise level
// with every seed and every variant. Example (all keys; only scenes, trajectories, rigs, noise,
// seeds and variants are required):
//
//   name: desk-noise                 # report title; [A-Za-z0-9_.-]
//   scenes: [desk]                   # a name: scenes/<name>.yaml searched from the sweep file's
//                                    # folder upwards, then from the working folder; or
//                                    # {name: room, file: path/room.yaml} (relative to this file)
//   trajectories:
//     - {motion: handheld, seed: 1, duration: 8}   # handheld | driving; seed of the generator
//   rigs: [rpg]                      # vector | dsec | rpg, or {name: small, file: calib.yaml}
//   noise:                           # in this order on the x axis of the plots
//     - clean                        # a preset: clean | default | noisy | extreme
//     - name: bg2                    # explicit rates on top of a preset (default: clean)
//       preset: default
//       background_rate_hz: 2.0      # shot noise [Hz per pixel]
//       hot_pixel_fraction: 1e-3     # share of pixels that are hot
//       threshold_mismatch: 0.05     # std of the per-pixel contrast thresholds (log units)
//       jitter_s: 2e-4               # std of the timestamp jitter [s]
//       # also: shot_dark_gain, leak_rate_hz, hot_pixel_rate_hz, drop_probability,
//       #       threshold_noise, refractory_period_s, lowpass_cutoff_hz
//   seeds: [1, 2, 3]                 # esvio_sim --seed (IMU, event and noise randomness)
//   variants:                        # built-in: full, no_voxel_selection, no_management,
//     - full                         # no_map_points; or your own:
//     - name: small_voxels
//       label: "0.15 m voxels"
//       base: full                   # start from a built-in variant's overrides (optional)
//       config: {msckf.map_points.map.voxel_size: 0.15}   # esvio_run --config keys
//   simulation:                      # esvio_sim options of every dataset
//     interpolation: warp            # linear | warp (default warp)
//     supersampling: 1               # default 1
//     max_render_rate: 5000          # Hz (default esvio_sim's)
//     min_render_rate: 200           # Hz (default esvio_sim's for the interpolation)
//     warp_render_px: 8              # px between renders (default esvio_sim's; warp only)
//     warp_sample_px: 0.25           # px between a pixel's warped samples (likewise)
//     warp_paths: curved             # curved | straight (esvio_sim --warp-straight-paths)
//   run:                             # esvio_run options of every job
//     features: events               # events | gt (gt needs gt_rate > 0 in simulation)
//     init: auto                     # auto | groundtruth
//     max_duration: 0                # s of data, 0 = all
//     config: {frontend.frame_rate: 30}   # overrides under every variant's
//   evaluation:
//     purity_abs_m: 0.02             # a map point is on a true surface within
//     purity_rel: 0.01               #   max(purity_abs_m, purity_rel * depth)
//     noise_support_radius_px: -1    # -1: from the detector (block_size/2 + smoothing/2 + 1)
//   report:
//     trajectory: {sequence: ..., noise: ..., seed: 1, variant: full}   # the plotted job
//
// Strict: an unknown key, a key given twice, a wrong type or an out-of-range value is an
// io::InputError "FILE:key.path: reason (line N)".
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

namespace esvio::tools::sweep {

/// Dotted esvio_run config key -> value text, in file order (later entries win).
using ConfigOverrides = std::vector<std::pair<std::string, std::string>>;

struct SceneSpec {
  std::string name;
  std::string file;  ///< absolute
};

struct TrajectorySpec {
  std::string motion;  ///< handheld | driving
  uint64_t seed = 1;
  double duration = 0.0;  ///< s
  /// "handheld-t1-8s": the motion, the seed, the duration.
  std::string name() const;
};

struct RigSpec {
  std::string name;
  std::string spec;  ///< a preset name, or an absolute calibration file path
};

/// A noise level: a preset plus explicit values. The fields are esvio_sim's noise YAML
/// (simulator/sim/noise_config.h): events.* are per-pixel properties applied while simulating,
/// noise.* the background sources.
struct NoiseLevel {
  std::string name;
  std::string preset = "clean";
  /// (esvio_sim noise-YAML key "events.X" or "noise.X", value), in file order.
  std::vector<std::pair<std::string, double>> values;
  /// The noise YAML esvio_sim reads (preset + values).
  std::string yaml() const;
  /// Every parameter in effect (the preset's with the values applied), by the sweep file's key
  /// names (background_rate_hz, ..., lowpass_cutoff_hz), in a fixed order.
  std::vector<std::pair<std::string, double>> effective() const;
};

struct Variant {
  std::string name;
  std::string label;  ///< column header of the report
  ConfigOverrides config;
  /// Whether this variant runs with the voxel map (msckf.map_points.enabled after the run's and
  /// the variant's overrides): only then map purity is measured.
  bool map_points = false;
};

/// The built-in variants (the paper's ablations of Table V): "full", "no_voxel_selection",
/// "no_management", "no_map_points". False for another name.
bool builtinVariant(const std::string& name, Variant* out);
const std::vector<std::string>& builtinVariantNames();

struct SimulationSettings {
  std::string interpolation = "warp";
  int supersampling = 1;
  double max_render_rate = 0.0;  ///< 0: esvio_sim's default
  double min_render_rate = 0.0;
  double warp_render_px = 0.0;  ///< 0: esvio_sim's default (--warp-render-px)
  double warp_sample_px = 0.0;  ///< 0: esvio_sim's default (--warp-sample-px)
  /// "curved" (esvio_sim's default) or "straight" (--warp-straight-paths, the warp before
  /// 2026-12-25 (night)).
  std::string warp_paths = "curved";
  double gt_rate = 0.0;  ///< > 0: --gt-features at this rate (for run.features gt)
};

struct RunSettings {
  std::string features = "events";
  std::string init = "auto";
  double max_duration = 0.0;
  ConfigOverrides config;
};

struct EvaluationSettings {
  double purity_abs_m = 0.02;
  double purity_rel = 0.01;
  int noise_support_radius_px = -1;
};

/// One job named by its fields (report.trajectory); empty fields: the default choice.
struct JobSelector {
  std::string sequence, noise, variant;
  int64_t seed = -1;
};

struct SweepSpec {
  std::string file;  ///< the sweep file as given
  std::string name;
  std::vector<SceneSpec> scenes;
  std::vector<TrajectorySpec> trajectories;
  std::vector<RigSpec> rigs;
  std::vector<NoiseLevel> noise;
  std::vector<uint64_t> seeds;
  std::vector<Variant> variants;
  SimulationSettings simulation;
  RunSettings run;
  EvaluationSettings evaluation;
  JobSelector report_trajectory;
};

/// Reads and validates a sweep file (see the top of this file).
SweepSpec loadSweepFile(const std::string& path);
/// The same from text; `name` stands for the file in errors, relative paths and scene names
/// resolve from `base_dir`.
SweepSpec parseSweepText(const std::string& yaml, const std::string& name,
                         const std::string& base_dir);

}  // namespace esvio::tools::sweep
