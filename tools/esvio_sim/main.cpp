// esvio_sim: simulates a stereo event camera + IMU moving through a mesh scene and writes a
// dataset directory (see estimator/io/dataset.h and README.md). With --no-events it renders
// nothing and writes the events and labels files empty: the IMU, ground truth and --gt-features
// tracks are those of the full simulation with the same options, bit for bit.
#include <CLI/CLI.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <optional>
#include <sstream>

#include "estimator/core/output_version.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/gt_features_csv.h"
#include "estimator/io/input_error.h"
#include "simulator/events/event_label.h"
#include "simulator/sim/dataset_writer.h"
#include "simulator/sim/gt_features.h"
#include "simulator/sim/noise_config.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/simulation.h"
#include "simulator/sim/trajectory_source.h"
#include "tools/common/cli.h"
#include "tools/common/progress_line.h"

using namespace esvio;
namespace fs = std::filesystem;

namespace {

std::optional<core::Pose> parsePlace(const std::string& s) {
  if (s.empty()) return std::nullopt;
  std::stringstream ss(s);
  double v[4];
  char comma;
  for (int i = 0; i < 4; ++i) {
    if (!(ss >> v[i]))
      throw std::invalid_argument("--place: expected x,y,z,yaw_deg, got '" + s + "'");
    if (i < 3 && !(ss >> comma && comma == ','))
      throw std::invalid_argument("--place: expected x,y,z,yaw_deg, got '" + s + "'");
  }
  return core::Pose(core::expQuat(core::Vec3(0, 0, v[3] * M_PI / 180.0)),
                    core::Vec3(v[0], v[1], v[2]));
}

// One line on stderr, rewritten at most twice a second.
void showProgress(tools::ProgressLine& line, double t0, double t1, double t, size_t events,
                  bool force = false) {
  const std::optional<double> wall = line.due(force);
  if (!wall) return;
  const double frac = (t - t0) / (t1 - t0);
  const double eta = frac > 0 ? *wall * (1.0 - frac) / frac : 0.0;
  line.draw("%s %6.2f/%.2f s simulated | %7.3f Mev/s | %5.2fx real time | ETA %s ",
            tools::progressBar(frac).c_str(), t - t0, t1 - t0,
            *wall > 0 ? events / *wall / 1e6 : 0.0, *wall > 0 ? (t - t0) / *wall : 0.0,
            tools::clockTime(eta).c_str());
}

/// --no-events: what the Simulation's packets would carry but the events, in one packet: the IMU
/// samples (and their ground-truth biases) stamped in [t_start, t_start + duration].
sim::SimPacket imuOnlyPacket(const sim::SimulationOptions& opt, const sim::Se3Spline& traj) {
  const double t_end = opt.t_start + opt.duration;
  const sim::ImuSynthResult imu = sim::simulateImu(opt, traj);
  sim::SimPacket packet;
  packet.t_begin = opt.t_start;
  packet.t_end = t_end;
  for (size_t k = 0; k < imu.samples.size(); ++k)
    if (imu.samples[k].t >= opt.t_start && imu.samples[k].t <= t_end) {
      packet.imu.push_back(imu.samples[k]);
      packet.imu_bias.push_back(imu.biases[k]);
    }
  return packet;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Simulate a stereo event camera + IMU in a mesh scene and write a dataset"};
  std::string scene_file, rig_spec = "vector", traj_spec = "handheld", noise_spec = "default";
  std::string out_dir, place_spec, compression = "blosc";
  double duration = 10.0, preview = 0.0;
  uint64_t seed = 1, trajectory_seed = 0;
  int supersampling = 2;
  double max_render_rate = 5000.0, min_render_rate = 0.0;  // 0: the interpolation's default
  double gt_feature_rate = 0.0, gt_pixel_noise = 0.0, gt_outliers = 0.0;
  bool gt_redetect = false;
  bool overwrite = false, quiet = false, no_events = false;
  std::string interpolation = "linear";
  double warp_render_px = sim::SimulationOptions{}.mc_render_pixel_motion;
  double warp_sample_px = sim::SimulationOptions{}.mc_sample_pixel_motion;
  app.add_option("--scene", scene_file, "scene YAML (scenes/<name>.yaml)")->required();
  app.add_option("--rig", rig_spec, "rig preset (vector, dsec, rpg) or calibration file")
      ->capture_default_str();
  app.add_option("--trajectory", traj_spec, "handheld, driving, or a .tum/.csv file")
      ->capture_default_str();
  app.add_option("--duration", duration, "simulated seconds")->capture_default_str();
  app.add_option("--noise", noise_spec, sim::noisePresetList() + ", or a noise .yaml")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed of every random source")->capture_default_str();
  // A sweep keeps one motion while the noise, IMU and event seeds vary (esvio_sweep).
  CLI::Option* trajectory_seed_opt =
      app.add_option("--trajectory-seed", trajectory_seed,
                     "seed of the handheld / driving generator only (default: --seed)");
  app.add_option("--out", out_dir, "dataset directory to create")->required();
  app.add_flag("--overwrite", overwrite, "replace an existing dataset directory");
  app.add_option("--place", place_spec, "x,y,z,yaw_deg: extra placement of the trajectory");
  app.add_option("--preview", preview, "write preview PNGs every this many seconds (0 = none)");
  app.add_option("--compression", compression, "h5 compression: none, gzip, blosc")
      ->capture_default_str();
  app.add_option("--supersampling", supersampling, "render anti-aliasing factor")
      ->capture_default_str();
  app.add_option("--max-render-rate", max_render_rate,
                 "cap on renders per second (adaptive sampling; cost vs event timing)")
      ->capture_default_str();
  {
    const sim::SimulationOptions d;
    char help[160];
    std::snprintf(help, sizeof(help),
                  "renders per second at least (default: %g with --interpolation linear; with "
                  "warp 50, or 200 at an odd --supersampling)",
                  d.sampling.min_rate_hz);
    app.add_option("--min-render-rate", min_render_rate, help);
  }
  app.add_option(
         "--interpolation", interpolation,
         "between renders: linear (ESIM, renders every 0.5 px) or warp (motion-compensated, "
         "renders every --warp-render-px, at least 50 per second at an even --supersampling; "
         "10-15x fewer renders on the bundled scenes, see simulator/README.md)")
      ->capture_default_str();
  CLI::Option* warp_render_opt =
      app.add_option("--warp-render-px", warp_render_px,
                     "with --interpolation warp: px between renders (default 12; 8 with "
                     "--warp-straight-paths; 4 at an odd --supersampling, where there are no "
                     "half-pixel images to warp)");
  CLI::Option* warp_sample_opt = app.add_option(
      "--warp-sample-px", warp_sample_px,
      "with --interpolation warp: a pixel's own image motion between two of its "
      "warped samples [px] (default 0.33; 0.25 with --warp-straight-paths; 0.5 at an "
      "odd --supersampling)");
  bool warp_straight_paths = false;
  CLI::Option* straight_opt = app.add_flag(
      "--warp-straight-paths", warp_straight_paths,
      "with --interpolation warp: warp along the straight chord between two renders, not along "
      "each surface's curved image path, with renders 8 px and samples 0.25 px apart by default "
      "(the warp before 2026-12-25 (night))");
  app.add_option("--gt-features", gt_feature_rate,
                 "also write ground-truth feature tracks at this rate [Hz] (gt_features.csv)");
  app.add_option("--gt-pixel-noise", gt_pixel_noise, "pixel noise of those tracks [px]");
  app.add_flag("--gt-redetect", gt_redetect,
               "those tracks take up known points again where they are visible (ids come back "
               "when the camera returns, as a repeatable corner detector's would)");
  app.add_option("--gt-outliers", gt_outliers,
                 "share of those tracks chosen to go wrong: each slides 3-10 px off its point in "
                 "one camera at a random later frame (20 % per frame; a short track may end "
                 "first) and stays off (uv_true keeps the truth)");
  app.add_flag("--no-events", no_events,
               "no rendering and no events (events_*.h5 and labels_*.h5 are written empty): for "
               "datasets that need only the IMU, the ground truth and --gt-features");
  app.add_flag("--quiet", quiet, "no progress bar");
  const tools::CliOptions cli{.tool = "esvio_sim"};
  return tools::runCli(app, argc, argv, cli, [&] {
    // Checked here so the error names the flag, not the option struct it ends up in.
    if (!(duration > 0.0) || !std::isfinite(duration)) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "--duration: must be > 0 (got %g)", duration);
      throw std::invalid_argument(buf);
    }
    if (!(gt_outliers >= 0.0 && gt_outliers <= 1.0)) {
      char buf[96];
      std::snprintf(buf, sizeof(buf), "--gt-outliers: must be in [0, 1] (got %g)", gt_outliers);
      throw std::invalid_argument(buf);
    }
    if (gt_outliers > 0.0 && !(gt_feature_rate > 0.0))
      throw std::invalid_argument("--gt-outliers: needs --gt-features");
    if (gt_redetect && !(gt_feature_rate > 0.0))
      throw std::invalid_argument("--gt-redetect: needs --gt-features");
    sim::SimulationOptions opt;
    opt.rig = sim::rigFromSpec(rig_spec);
    const sim::NoiseConfig noise = sim::loadNoiseConfig(noise_spec);
    opt.events = noise.events;
    opt.noise = noise.noise;
    opt.duration = duration;
    opt.seed = seed;
    opt.render.supersampling = supersampling;
    opt.sampling.max_rate_hz = max_render_rate;
    if (interpolation == "warp")
      opt.interpolation = sim::Interpolation::kMotionCompensated;
    else if (interpolation != "linear")
      throw std::invalid_argument("--interpolation: expected linear or warp, got '" +
                                  interpolation + "'");
    const bool warp = opt.interpolation == sim::Interpolation::kMotionCompensated;
    // The warp's spacings mean nothing to the linear mode: refused, not ignored.
    for (const CLI::Option* o : {warp_render_opt, warp_sample_opt, straight_opt})
      if (!warp && o->count() > 0)
        throw std::invalid_argument(o->get_name() +
                                    ": only with --interpolation warp (the linear mode renders "
                                    "every 0.5 px of motion and has no warped samples)");
    if (min_render_rate != 0.0)
      (warp ? opt.mc_min_rate_hz : opt.sampling.min_rate_hz) = min_render_rate;
    opt.mc_render_pixel_motion = warp_render_px;
    opt.mc_sample_pixel_motion = warp_sample_px;
    opt.warp_curved_paths = !warp_straight_paths;
    // What was used, for meta.yaml (0 = automatic resolved).
    min_render_rate = warp ? opt.warpMinRateHz() : opt.sampling.min_rate_hz;
    warp_render_px = opt.warpRenderPixelMotion();
    warp_sample_px = opt.warpSamplePixelMotion();
    sim::DatasetWriterOptions wo;
    wo.overwrite = overwrite;
    wo.preview_interval = preview;
    wo.compression = io::parseH5Compression(compression, "--compression");
    if (fs::exists(out_dir) && !overwrite)
      throw std::invalid_argument(out_dir + ": already exists (pass --overwrite to replace it)");

    const render::Scene scene = render::Scene::load(scene_file);
    const sim::MotionRegion region = sim::motionRegionOf(scene);
    if (trajectory_seed_opt->count() == 0) trajectory_seed = seed;
    sim::Se3Spline traj = sim::makeTrajectory(traj_spec, region, opt.rig, duration, trajectory_seed,
                                              parsePlace(place_spec));
    opt.t_start = traj.t0();
    // Computed as the Simulation computes its end, so both modes write the same stamps.
    const double t_end = opt.t_start + opt.duration;
    std::optional<sim::Simulation> simulation;
    if (!no_events) simulation.emplace(opt, scene, traj);
    const sim::SimPacket imu_only = no_events ? imuOnlyPacket(opt, traj) : sim::SimPacket{};
    sim::DatasetWriter writer(out_dir, opt.rig, wo);

    tools::ProgressLine progress;
    size_t events = 0, renders = 0;
    std::array<std::array<size_t, sim::kNumEventLabels>, 2> by_label{};
    if (simulation) {
      sim::SimPacket packet;
      while (simulation->next(&packet)) {
        writer.write(packet);
        ++renders;
        for (int i = 0; i < 2; ++i) {
          events += packet.events[i].size();
          for (uint8_t l : packet.labels[i]) by_label[i][l]++;
        }
        if (!quiet) showProgress(progress, opt.t_start, t_end, packet.t_end, events);
      }
      if (!quiet) {
        showProgress(progress, opt.t_start, t_end, t_end, events, true);
        progress.finish();
      }
    } else {
      writer.write(imu_only);
    }

    io::MetaMap meta;
    meta["generator"] = std::string("esvio_sim");
    meta["scene"] = scene_file;
    meta["rig"] = rig_spec;
    meta["trajectory"] = traj_spec;
    meta["duration"] = duration;
    meta["seed"] = static_cast<int64_t>(seed);
    if (trajectory_seed_opt->count() > 0)
      meta["trajectory_seed"] = static_cast<int64_t>(trajectory_seed);
    meta["noise.name"] = noise_spec;
    meta["noise.events.C_pos"] = opt.events.C_pos;
    meta["noise.events.C_neg"] = opt.events.C_neg;
    meta["noise.events.threshold_mismatch"] = opt.events.threshold_mismatch;
    meta["noise.events.threshold_noise"] = opt.events.threshold_noise;
    meta["noise.events.refractory_period"] = opt.events.refractory_period;
    meta["noise.events.lowpass_cutoff_hz"] = opt.events.lowpass_cutoff_hz;
    meta["noise.background.shot_rate_hz"] = opt.noise.shot_rate_hz;
    meta["noise.background.shot_dark_gain"] = opt.noise.shot_dark_gain;
    meta["noise.background.leak_rate_hz"] = opt.noise.leak_rate_hz;
    meta["noise.background.hot_pixel_fraction"] = opt.noise.hot_pixel_fraction;
    meta["noise.background.hot_pixel_rate_hz"] = opt.noise.hot_pixel_rate_hz;
    meta["noise.background.timestamp_jitter"] = opt.noise.timestamp_jitter;
    meta["noise.background.drop_probability"] = opt.noise.drop_probability;
    meta["render.supersampling"] = static_cast<int64_t>(supersampling);
    meta["render.max_rate_hz"] = max_render_rate;
    meta["render.min_rate_hz"] = min_render_rate;
    meta["render.interpolation"] = interpolation;
    // How the renderer stored the textures and resampled the lens: both change the images
    // (simulator/README.md), so datasets made before and after can be told apart.
    meta["render.textures"] = std::string(render::toString(opt.render.textures));
    meta["render.fine_resampling"] = opt.render.fine_resampling;
    // The draw order decides exact depth ties between parts (a few pixels in some views).
    meta["render.draw_order"] = std::string(render::toString(opt.render.draw_order));
    meta["render.texture_footprint_px"] = opt.render.texture_footprint_px;
    meta["simulator.output_version"] = std::string(core::kSimulatorOutputVersion);
    if (interpolation == "warp") {
      meta["render.warp_render_px"] = warp_render_px;
      meta["render.warp_sample_px"] = warp_sample_px;
      meta["render.warp_curved_paths"] = opt.warp_curved_paths;
    }
    meta["stats.renders"] = static_cast<int64_t>(renders);
    meta["stats.imu_samples"] = static_cast<int64_t>(writer.imuCount());
    if (no_events) meta["no_events"] = true;
    for (int i = 0; i < 2; ++i) {
      const std::string cam = i == 0 ? "left" : "right";
      meta["stats.events_" + cam] = static_cast<int64_t>(writer.eventCount(i));
      for (int l = 0; l < sim::kNumEventLabels; ++l)
        meta["stats.labels_" + cam + "." + sim::toString(static_cast<sim::EventLabel>(l))] =
            static_cast<int64_t>(by_label[i][l]);
    }
    if (gt_feature_rate > 0.0) {
      // Tracks of 3D points on the meshes, seen by both cameras (occlusion-aware); see
      // simulator/sim/gt_features.h; the file format is estimator/io/gt_features_csv.h.
      sim::GtFeatureOptions fo;
      fo.rate = gt_feature_rate;
      fo.pixel_noise = gt_pixel_noise;
      fo.redetect = gt_redetect;
      fo.seed = seed;
      sim::GtFeatureTracker tracker(opt.rig, scene, fo);
      auto frames = tracker.run(traj, opt.t_start, t_end);
      if (gt_outliers > 0.0) {
        sim::GtCorruptionOptions co;
        co.fraction = gt_outliers;
        co.seed = seed;
        const sim::GtCorruptionStats cs = sim::corruptGtTracks(&frames, opt.rig, fo.border, co);
        meta["gt_features.outliers.fraction"] = gt_outliers;
        meta["gt_features.outliers.offset_px"] = "3-10, one camera, from a random frame on";
        meta["stats.gt_outliers.tracks"] = static_cast<int64_t>(cs.corrupted_tracks);
        meta["stats.gt_outliers.slid_tracks"] = static_cast<int64_t>(cs.slid_tracks);
        meta["stats.gt_outliers.all_tracks"] = static_cast<int64_t>(cs.tracks);
        meta["stats.gt_outliers.observations"] = static_cast<int64_t>(cs.corrupted_observations);
        meta["stats.gt_outliers.dropped"] = static_cast<int64_t>(cs.dropped_observations);
      }
      size_t n_obs = 0;
      for (const auto& f : frames) n_obs += f.obs.size();
      io::writeGtFeaturesCsv(writer.partialPath("gt_features.csv"), frames);
      char line[256];
      std::string pts = "id,x,y,z\n";
      for (const auto& [id, p] : tracker.points()) {
        std::snprintf(line, sizeof(line), "%llu,%.9g,%.9g,%.9g\n",
                      static_cast<unsigned long long>(id), p.x(), p.y(), p.z());
        pts += line;
      }
      writer.addFile("gt_points.csv", pts);
      meta["stats.gt_feature_observations"] = static_cast<int64_t>(n_obs);
      meta["gt_features.rate"] = gt_feature_rate;
      meta["gt_features.pixel_noise"] = gt_pixel_noise;
      if (gt_redetect) {
        meta["gt_features.redetect"] = true;
        meta["stats.gt_redetected_tracks"] = static_cast<int64_t>(tracker.redetected());
      }
    }
    writer.finish(traj, opt.t_start, t_end, meta);

    const double wall = progress.elapsed();
    std::printf("wrote %s: %.2f s simulated in %.1f s (%.2fx real time), %zu renders\n",
                out_dir.c_str(), duration, wall, duration / wall, renders);
    for (int i = 0; i < 2; ++i) {
      std::printf("  %-5s %10zu events:", i == 0 ? "left" : "right", writer.eventCount(i));
      for (int l = 0; l < sim::kNumEventLabels; ++l)
        std::printf(" %s %zu", sim::toString(static_cast<sim::EventLabel>(l)).c_str(),
                    by_label[i][l]);
      std::printf("\n");
    }
    std::printf("  imu   %10zu samples\n", writer.imuCount());
    return 0;
  });
}
