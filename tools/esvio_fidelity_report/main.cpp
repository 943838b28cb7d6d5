// esvio_fidelity_report: simulates one scene, rig, motion and seed with the fast defaults, with
// today's baseline path (--baseline) and with the dense reference (denseReference() in
// simulator/sim/fidelity.h), and prints per camera: signal events, count difference, per-pixel
// count-map correlation and the timestamp error of matched events, plus each run's wall time.
// Exit code 0 whether or not the issue-12 bounds hold (it is a report); the bounds are printed.
#include <CLI/CLI.hpp>

#include <cstdio>
#include <filesystem>
#include <vector>

#include "estimator/io/text_parse.h"
#include "simulator/sim/fidelity.h"
#include "simulator/sim/noise_config.h"
#include "simulator/sim/rig_presets.h"
#include "simulator/sim/trajectory_source.h"
#include "tools/common/cli.h"
#include "tools/esvio_fidelity_report/track_fidelity.h"

using namespace esvio;

namespace {
void printRow(const char* name, const sim::RunRecord& run, const sim::RunRecord* ref,
              const core::RigCalibration& rig, double duration) {
  std::printf("%-9s renders %6zu  wall %8.2f s  rtf %7.4f", name, run.renders, run.wall_s,
              duration / run.wall_s);
  if (ref) std::printf("  speed-up vs reference %6.1fx", ref->wall_s / run.wall_s);
  std::printf("\n");
  if (!ref) {
    std::printf("          events L %zu R %zu\n", run.events[0].size(), run.events[1].size());
    return;
  }
  const auto f = sim::compareRuns(run, *ref, rig);
  for (int i = 0; i < 2; ++i)
    std::printf(
        "  cam %d: events %9zu (ref %9zu, %+6.2f %%)  map corr %.4f  matched %9zu  "
        "dt median %.3f ms  p90 %.3f ms\n",
        i, f[i].n_fast, f[i].n_ref, 100.0 * f[i].count_rel, f[i].map_corr, f[i].matched,
        1e3 * f[i].dt_median, 1e3 * f[i].dt_p90);
}
/// --track: the front-end's temporal error, track length and stereo precision on one run, and
/// the difference of its temporal error to the reference's.
void printTrackRow(const char* name, const frontend::truth::TrackQuality& q,
                   const frontend::truth::TrackQuality* ref) {
  std::printf(
      "  track %-9s temporal mean %.3f p50 %.3f p90 %.3f px (%zu samples)  length mean %.2f "
      "p50 %.0f  stereo precision %.3f ratio %.3f  features/frame %.1f  frames %zu",
      name, q.temporal_error.mean, q.temporal_error.p50, q.temporal_error.p90, q.temporal_error.n,
      q.track_length.mean, q.track_length.p50, q.stereo_precision, q.stereo_ratio,
      q.features_per_frame, q.frames);
  if (ref)
    std::printf("  temporal mean - reference %+.3f px",
                q.temporal_error.mean - ref->temporal_error.mean);
  std::printf("\n");
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Event fidelity of the fast simulator against a dense reference"};
  std::string scene_file, rig_spec = "rpg", traj_spec = "handheld", noise_spec = "default";
  double duration = 0.1, skip = 0.5;
  uint64_t seed = 1;
  bool baseline = false;
  int supersampling = 2;
  std::string interpolation = "warp";  // what is evaluated
  sim::SimulationOptions defaults;
  // 0: the mode's default. Several values (a list) are run one after the other against the one
  // reference, which is the run that costs.
  std::vector<double> render_px{defaults.mc_render_pixel_motion}, sample_px{0.0};
  app.add_option("--scene", scene_file, "scene YAML")->required();
  app.add_option("--rig", rig_spec, "rig preset or calibration file")->capture_default_str();
  app.add_option("--trajectory", traj_spec, "handheld, driving, or a file")->capture_default_str();
  app.add_option("--noise", noise_spec, "noise preset or YAML (signal events are compared)")
      ->capture_default_str();
  app.add_option("--duration", duration, "simulated seconds")->capture_default_str();
  app.add_option("--skip", skip, "seconds of trajectory skipped before the run")
      ->capture_default_str();
  app.add_option("--seed", seed, "seed")->capture_default_str();
  app.add_option("--supersampling", supersampling, "fast run: anti-aliasing factor")
      ->capture_default_str();
  app.add_option("--interpolation", interpolation, "fast run: warp or linear")
      ->capture_default_str();
  CLI::Option* render_px_opt =
      app.add_option(
             "--render-px", render_px,
             "fast run, warp: image motion between renders [px] (default 12 with half-pixel "
             "images and curved paths, 8 with straight ones, else 4); a comma-separated "
             "list runs each against the same reference")
          ->delimiter(',');
  app.add_option(
         "--sample-px", sample_px,
         "fast run: image motion between log-intensity samples [px] (linear: renders; "
         "default linear " +
             io::formatDouble(defaults.sampling.max_pixel_motion) +
             "; warp with half-pixel images 0.33 along curved paths, 0.25 along straight ones; "
             "else the linear value); a list as "
             "--render-px")
      ->delimiter(',');
  std::vector<std::string> paths{"curved"};
  CLI::Option* paths_opt =
      app.add_option("--paths", paths,
                     "fast run, warp: curved (each surface's image path, the default) or straight "
                     "(the chord between renders, the warp before 2026-12-25 (night)); a list as "
                     "--render-px")
          ->delimiter(',');
  double min_rate = 0.0;  // 0: the mode's default
  app.add_option("--min-rate", min_rate,
                 "fast run: renders per second at least (default: linear " +
                     io::formatDouble(defaults.sampling.min_rate_hz) +
                     ", warp 50 with half-pixel images, else 200)");
  double footprint = render::RendererOptions{}.texture_footprint_px;
  app.add_option("--texture-footprint", footprint,
                 "both runs: image-space footprint [output px] textures are filtered for "
                 "(RendererOptions::texture_footprint_px)")
      ->capture_default_str();
  bool no_half_pixel = false;
  app.add_flag("--no-half-pixel", no_half_pixel,
               "fast run, warp: warp the output images, not the renders' half-pixel images");
  app.add_flag("--baseline", baseline, "also run today's baseline path (linear, 0.5 px, ss2)");
  bool track = false;
  double frame_rate = 30.0;
  app.add_flag("--track", track,
               "also run the event front-end (defaults of esvio_track_report) on each run's signal "
               "events and score it against ground truth (needs a few frames: --duration >= 0.3)");
  app.add_option("--frame-rate", frame_rate, "--track: time-surface frames per second")
      ->capture_default_str();
  const tools::CliOptions cli{.tool = "esvio_fidelity_report"};
  return tools::runCli(app, argc, argv, cli, [&] {
    sim::SimulationOptions opt;
    opt.rig = sim::rigFromSpec(rig_spec);
    const sim::NoiseConfig noise = sim::loadNoiseConfig(noise_spec);
    opt.events = noise.events;
    opt.noise = noise.noise;
    opt.duration = duration;
    opt.seed = seed;
    opt.render.supersampling = supersampling;
    opt.render.texture_footprint_px = footprint;
    if (interpolation == "linear")
      opt.interpolation = sim::Interpolation::kLinear;
    else if (interpolation == "warp")
      opt.interpolation = sim::Interpolation::kMotionCompensated;
    else
      throw std::invalid_argument("--interpolation: warp or linear");
    if (min_rate != 0.0) {
      if (opt.interpolation == sim::Interpolation::kLinear)
        opt.sampling.min_rate_hz = min_rate;
      else
        opt.mc_min_rate_hz = min_rate;
    }
    opt.warp_half_pixel = !no_half_pixel;
    const render::Scene scene = render::Scene::load(scene_file);
    const sim::Se3Spline traj =
        sim::makeTrajectory(traj_spec, sim::motionRegionOf(scene), opt.rig, skip + duration, seed);
    opt.t_start = traj.t0() + skip;
    std::printf("scene %s rig %s trajectory %s noise %s seed %llu: %.3f s from t0 + %.2f s\n",
                scene_file.c_str(), rig_spec.c_str(), traj_spec.c_str(), noise_spec.c_str(),
                static_cast<unsigned long long>(seed), duration, skip);
    std::printf(
        "bounds (issue 12): count within 3 %%, map corr >= 0.95, dt median <= 0.2 ms, "
        "p90 <= 1 ms\n");
    frontend::EventFrontendOptions fo;
    fo.frame_rate = frame_rate;
    fo.tracker = frontend::StereoTrackerOptions::forImageWidth(opt.rig.cam[0].model.width());
    if (const std::string e = fo.validate(); !e.empty())
      throw std::invalid_argument("--frame-rate: " + e);
    // Every fast run's options, checked before the reference (the run that costs) is made.
    if (opt.interpolation == sim::Interpolation::kLinear && render_px_opt->count() > 0)
      throw std::invalid_argument("--render-px: only with --interpolation warp");
    if (opt.interpolation == sim::Interpolation::kLinear && paths_opt->count() > 0)
      throw std::invalid_argument("--paths: only with --interpolation warp");
    for (const std::string& p : paths)
      if (p != "curved" && p != "straight")
        throw std::invalid_argument("--paths: '" + p + "' is not curved or straight");
    std::vector<sim::SimulationOptions> fast_runs;
    for (const std::string& p : paths)
      for (const double rp : render_px)
        for (const double sp : sample_px) {
          sim::SimulationOptions o = opt;
          o.mc_render_pixel_motion = rp;
          o.warp_curved_paths = p == "curved";
          if (sp != 0.0)
            (o.interpolation == sim::Interpolation::kLinear ? o.sampling.max_pixel_motion
                                                            : o.mc_sample_pixel_motion) = sp;
          if (const std::string e = o.validate(); !e.empty())
            throw std::invalid_argument("--render-px / --sample-px: " + e);
          fast_runs.push_back(o);
        }
    const sim::RunRecord ref = sim::runAndRecord(sim::denseReference(opt), scene, traj);
    printRow("reference", ref, nullptr, opt.rig, duration);
    frontend::truth::TrackQuality q_ref;
    if (track) {
      q_ref = tools::trackRun(ref, opt.rig, scene, traj, fo);
      printTrackRow("reference", q_ref, nullptr);
    }
    for (const sim::SimulationOptions& o : fast_runs) {
      if (fast_runs.size() > 1)
        std::printf("render px %g, sample px %g%s:\n", o.warpRenderPixelMotion(),
                    o.interpolation == sim::Interpolation::kLinear ? o.sampling.max_pixel_motion
                                                                   : o.warpSamplePixelMotion(),
                    o.interpolation == sim::Interpolation::kLinear ? ""
                    : o.warp_curved_paths                          ? ", curved paths"
                                                                   : ", straight paths");
      const sim::RunRecord fast = sim::runAndRecord(o, scene, traj);
      printRow(interpolation.c_str(), fast, &ref, o.rig, duration);
      if (track)
        printTrackRow(interpolation.c_str(), tools::trackRun(fast, o.rig, scene, traj, fo), &q_ref);
    }
    if (baseline) {
      const sim::RunRecord base = sim::runAndRecord(sim::baselineOptions(opt), scene, traj);
      printRow("baseline", base, &ref, opt.rig, duration);
      if (track) printTrackRow("baseline", tools::trackRun(base, opt.rig, scene, traj, fo), &q_ref);
    }
    return 0;
  });
}
