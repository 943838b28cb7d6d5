// esvio_run: runs the odometry (event front-end -> MSCKF) on a dataset directory and writes the
// estimated trajectory as TUM (t tx ty tz qx qy qz qw, T_ItoG, IMU clock), which evo and
// esvio_eval read, or a whole output folder.
//
//   esvio_run --dataset DIR --out traj.tum|OUTDIR [--features events|gt] [--config options.yaml]
//             [--init auto|groundtruth] [--stats stats.json] [--max-duration S] [--quiet]
//             [--map-points on|off] [--selection voxel|sequential] [--management voxel_aware|none]
//             [--set KEY=VALUE ...]
//
// --out ending in .tum or .txt is the trajectory file alone (as before); anything else is an
// output folder (created if missing, its parent must exist) that receives trajectory.txt,
// timing.csv, map.ply, summary.json and, with map points on, map_points.csv
// (tools/esvio_run/run_outputs.h).
// --features gt runs the filter on the simulator's gt_features.csv instead of the front-end.
// --init groundtruth (test-only) starts the filter at the ground-truth state of the first frame
// (estimator/pipeline/ground_truth_init.h); auto leaves initialisation to the Msckf.
// --set KEY=VALUE sets one option by its config key (estimator/pipeline/options_table.h), after
// --config and the other flags. Command-line values override the config file's. Progress goes to
// stderr, the summary to stdout. Bad input (missing files, malformed lines, unknown config keys,
// out-of-order times) exits 1 with one line on stderr and writes nothing; the outputs are written
// atomically (temp + rename) only after a complete run.
//
// Exit status (run_outputs.h, Outcome): 0 complete; 3 complete with faults (input-fault warnings,
// or filter resets at IMU gaps, divergences, pose jumps or featureless stretches after which it
// initialised again); 1 failed: an error (nothing written), or the run ended on a fault (the
// filter was reset and never initialised again: the outputs are written, the trajectory stops at
// the fault); 2 a malformed command line.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/dataset_runner.h"
#include "estimator/pipeline/odometry.h"
#include "estimator/pipeline/options_table.h"
#include "estimator/pipeline/pipeline_config.h"
#include "tools/common/cli.h"
#include "tools/common/progress_line.h"
#include "tools/esvio_run/run_outputs.h"

using namespace esvio;
namespace fs = std::filesystem;

namespace {

// One line on stderr, rewritten at most twice a second (as esvio_sim's).
void showProgress(tools::ProgressLine& line, const pipeline::Odometry& odo, double done,
                  double total, bool force = false) {
  const std::optional<double> wall = line.due(force);
  if (!wall) return;
  const double rt = *wall > 0 ? done / *wall : 0.0;
  const auto& st = odo.stats();
  if (std::isfinite(total) && total > 0) {
    const double eta = rt > 0 ? (total - done) / rt : 0.0;
    line.draw("%s %6.2f/%.2f s data | %6llu frames | %s | %5.2fx real time | ETA %s ",
              tools::progressBar(done / total).c_str(), done, total,
              static_cast<unsigned long long>(st.frames), st.initialized ? "running " : "init... ",
              rt, tools::clockTime(eta).c_str());
  } else {
    line.draw("%6.2f s data | %6llu frames | %s | %5.2fx real time ", done,
              static_cast<unsigned long long>(st.frames), st.initialized ? "running " : "init... ",
              rt);
  }
}

// The folder the output goes to must exist: checked before the run, not after an hour of it.
void checkOutputPath(const std::string& opt, const std::string& path) {
  const fs::path p(path);
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir))
    throw std::invalid_argument(opt + ": folder '" + dir.string() + "' does not exist");
  if (fs::is_directory(p)) throw std::invalid_argument(opt + ": '" + path + "' is a folder");
}

// --out FILE.tum / FILE.txt is the trajectory alone; anything else is an output folder.
bool isTrajectoryFile(const std::string& path) {
  const std::string ext = fs::path(path).extension().string();
  return ext == ".tum" || ext == ".txt";
}

// An output folder: its parent must exist and it must not be a file. It is created only when the
// run has something to write.
void checkOutputDir(const std::string& path) {
  fs::path p = fs::path(path).lexically_normal();
  if (!p.has_filename()) p = p.parent_path();  // "run/" is the folder run
  const fs::path parent = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(parent))
    throw std::invalid_argument("--out: folder '" + parent.string() + "' does not exist");
  if (fs::exists(p) && !fs::is_directory(p))
    throw std::invalid_argument("--out: '" + path +
                                "' exists and is not a folder (a trajectory file must end in .tum "
                                "or .txt)");
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Run the event-based stereo VIO on a dataset directory and write a TUM trajectory",
               "esvio_run"};
  std::string dataset, out, features_name, config, init_name, stats_path;
  std::string map_points_name, selection_name, management_name;
  std::vector<std::string> sets;
  double max_duration = 0.0;
  bool quiet = false;
  app.add_option("--dataset", dataset, "dataset directory (esvio_sim output or converted recording)")
      ->required();
  app.add_option("--out", out,
                 "FILE.tum or FILE.txt: the estimated trajectory alone (TUM, T_ItoG, IMU clock); "
                 "anything else: an output folder with trajectory.txt, timing.csv, map.ply and "
                 "summary.json")
      ->required();
  app.add_option("--features", features_name,
                 "events (front-end on events_*.h5) | gt (gt_features.csv of a simulation); "
                 "default: the config's, else events");
  app.add_option("--config", config, "YAML options (keys as in estimator/pipeline/pipeline_config.h)");
  app.add_option("--init", init_name,
                 "auto (the filter's own initialisation) | groundtruth (test-only: start at the "
                 "ground truth); default: the config's, else auto");
  app.add_option("--stats", stats_path, "also write timing and counters as JSON here");
  CLI::Option* max_duration_opt =
      app.add_option("--max-duration", max_duration, "only the first this many seconds of data");
  app.add_flag("--quiet", quiet, "no progress line");
  app.add_option("--map-points", map_points_name,
                 "on | off: the voxel map and the update with map points (msckf.map_points.enabled)");
  app.add_option("--selection", selection_name,
                 "voxel | sequential: map-point selection (msckf.map_points.selection.mode)");
  app.add_option("--management", management_name,
                 "voxel_aware | none: map-point management (msckf.map_points.management.enabled)");
  app.add_option("--set", sets,
                 "KEY=VALUE: one option by its config key, applied last (repeatable), e.g. "
                 "msckf.updater.threads=2; the keys are listed in estimator/pipeline/README.md");
  app.footer(
      "Exit status: 0 complete; 3 complete with faults (input-fault warnings, or filter resets "
      "after IMU gaps, divergences, pose jumps or featureless stretches, recovered); 1 failed (an "
      "error: nothing written; or the run ended on a fault: outputs written, the trajectory stops "
      "at the fault); 2 bad command line.");
  return tools::runCli(app, argc, argv, {.tool = "esvio_run"}, [&] {
    const bool out_dir = !isTrajectoryFile(out);
    if (out_dir) {
      checkOutputDir(out);
      while (out.size() > 1 && out.back() == '/') out.pop_back();  // "run/" names the folder run
    } else {
      checkOutputPath("--out", out);
    }
    if (!stats_path.empty()) checkOutputPath("--stats", stats_path);
    // KEY=VALUE -> the option; the key and the value's type are checked before any file is read.
    auto applySets = [&](pipeline::PipelineOptions* o, pipeline::RunnerOptions* r) {
      for (const std::string& kv : sets) {
        const std::size_t eq = kv.find('=');
        if (eq == std::string::npos)
          throw std::invalid_argument("--set '" + kv + "': expected KEY=VALUE");
        const std::string key = kv.substr(0, eq);
        if (const std::string e = pipeline::setOption(key, kv.substr(eq + 1), o, r); !e.empty())
          throw std::invalid_argument("--set " + key + ": " + e);
      }
    };
    {
      pipeline::PipelineOptions probe;
      pipeline::RunnerOptions rprobe;
      applySets(&probe, &rprobe);
    }

    const core::RigCalibration rig = pipeline::readDatasetRig(dataset);
    pipeline::PipelineOptions opt = pipeline::PipelineOptions::defaultsFor(rig);
    pipeline::RunnerOptions ropt;
    if (!config.empty()) pipeline::applyConfigFile(config, &opt, &ropt);
    if (!features_name.empty() && !pipeline::parseFeatureSource(features_name, &opt.features))
      throw std::invalid_argument("--features: expected events or gt, got '" + features_name + "'");
    if (!init_name.empty() && !pipeline::parseInitMode(init_name, &opt.init))
      throw std::invalid_argument("--init: expected auto or groundtruth, got '" + init_name + "'");
    if (max_duration_opt->count() > 0) ropt.max_duration = max_duration;
    msckf::MapPointOptions& mp = opt.msckf.map_points;
    if (!map_points_name.empty()) {
      if (map_points_name != "on" && map_points_name != "off")
        throw std::invalid_argument("--map-points: expected on or off, got '" + map_points_name +
                                    "'");
      mp.enabled = map_points_name == "on";
    }
    if (!selection_name.empty() && !msckf::parseSelectionMode(selection_name, &mp.selection.mode))
      throw std::invalid_argument("--selection: expected voxel or sequential, got '" +
                                  selection_name + "'");
    if (!management_name.empty()) {
      if (management_name != "voxel_aware" && management_name != "none")
        throw std::invalid_argument("--management: expected voxel_aware or none, got '" +
                                    management_name + "'");
      mp.management.enabled = management_name == "voxel_aware";
    }
    applySets(&opt, &ropt);
    const std::string where = config.empty() ? (sets.empty() ? "options" : "--set")
                                             : (sets.empty() ? config : config + " / --set");
    if (const std::string e = opt.validate(); !e.empty())
      throw std::invalid_argument(where + ": " + e);
    if (const std::string e = ropt.validate(); !e.empty())
      throw std::invalid_argument((max_duration_opt->count() > 0 ? "--max-duration / " : "") +
                                  where + ": runner." + e);

    pipeline::DatasetRunner runner(dataset, rig, opt, ropt);
    // The ground truth of summary.json's ATE, read before the run so that a bad file is said
    // up front; it only costs the ATE, never the run.
    core::Trajectory gt;
    std::string gt_note;
    if (out_dir) {
      const std::string gt_path = runner.paths().groundtruth;
      if (!fs::is_regular_file(gt_path)) {
        gt_note = gt_path + ": no such file";
      } else {
        try {
          gt = io::readTrajectory(gt_path, io::TrajectoryFormat::kTum);
          if (gt.empty()) gt_note = gt_path + ": no poses";
        } catch (const io::InputError& e) {
          gt_note = e.what();
          std::fprintf(stderr, "esvio_run: warning: %s (no ATE in summary.json)\n", e.what());
        }
      }
    }
    // Faults in the input that still leave something to run on: said before the run, counted
    // in --stats.
    for (const std::string& w : runner.inputFaults().warnings)
      std::fprintf(stderr, "esvio_run: warning: %s\n", w.c_str());
    // An output folder gets map_points.csv with every map point of the run, so the points that
    // left the map are kept (~100 bytes each; only with map points on).
    if (out_dir) opt.msckf.map_points.keep_history = true;
    pipeline::Odometry odo(rig, opt);
    tools::run::FeatureCounts feature_counts;
    tools::run::TrackBirths births;
    odo.setFrameObserver([&](double, const std::vector<msckf::FeatureObservation>& obs) {
      feature_counts.add(obs);
      if (out_dir && mp.enabled) births.add(obs);
    });
    tools::ProgressLine progress;
    runner.run(odo, [&](double done, double total) {
      if (!quiet) showProgress(progress, odo, done, total);
    });
    const double wall = progress.elapsed();
    if (progress.open()) {
      const double done = odo.stats().have_data ? odo.stats().t_last - odo.stats().t_first : 0.0;
      showProgress(progress, odo, done, done, true);
      progress.finish();
    }

    const pipeline::OdometryStats& st = odo.stats();
    const msckf::MsckfStats& fs_ = odo.filter().stats();
    const core::Trajectory& traj = odo.trajectory();
    if (traj.empty()) {
      if (st.initialized)
        throw std::runtime_error("no pose estimated: the filter initialised at t " +
                                 std::to_string(st.t_init) + " but processed none of the " +
                                 std::to_string(st.frames) +
                                 " frames (does the IMU cover them?)");
      throw std::runtime_error(
          "no pose estimated: the filter never initialised on " + std::to_string(st.frames) +
          " frames" +
          (opt.init == pipeline::InitMode::kAuto
               ? " (msckf.initializer.mode " +
                     std::string(msckf::toString(opt.msckf.initializer.mode)) +
                     "; last attempt: " +
                     (odo.filter().lastInitFailure().empty() ? std::string("none")
                                                             : odo.filter().lastInitFailure()) +
                     ")"
               : std::string(" (the ground truth does not cover the frames?)")));
    }
    const tools::run::Status status =
        tools::run::runStatus(runner.inputFaults(), odo.filter().stats(),
                              odo.filter().initialized(), odo.faultWarnings());
    const std::string traj_path = out_dir ? (fs::path(out) / "trajectory.txt").string() : out;
    if (out_dir) fs::create_directories(out);
    io::writeTumTrajectory(traj_path, traj);

    const double data_s = st.have_data ? st.t_last - st.t_first : 0.0;
    const double rtf = wall > 0 ? data_s / wall : 0.0;
    const pipeline::ModuleTiming& tm = odo.timing();
    const bool events = opt.features == pipeline::FeatureSource::kEvents;
    std::printf("esvio_run: %s -> %s (%s features, init %s)\n", dataset.c_str(), traj_path.c_str(),
                pipeline::toString(opt.features), pipeline::toString(opt.init));
    std::printf("  frames %llu (to filter %llu, filtered %llu, before init %llu), poses %zu\n",
                static_cast<unsigned long long>(st.frames),
                static_cast<unsigned long long>(st.frames_to_filter),
                static_cast<unsigned long long>(st.frames_filtered),
                static_cast<unsigned long long>(st.frames_before_init), traj.size());
    std::printf("  observations %llu, features used %llu (chi2-rejected %llu, "
                "triangulation-rejected %llu), updates %llu, keyframes %llu\n",
                static_cast<unsigned long long>(st.observations),
                static_cast<unsigned long long>(fs_.features_used),
                static_cast<unsigned long long>(fs_.features_rejected_chi2),
                static_cast<unsigned long long>(fs_.features_rejected_triangulation),
                static_cast<unsigned long long>(fs_.updates),
                static_cast<unsigned long long>(fs_.keyframes));
    std::printf("  initialised at t %.3f s (%.3f s after the data start, %s)\n", st.t_init,
                st.t_init - st.t_first,
                opt.init == pipeline::InitMode::kGroundTruth ? "ground truth"
                                                             : msckf::toString(fs_.init_method));
    // The paper's Table III: per-module time per frame.
    std::printf("  timing per frame [ms]      mean   median      p99\n");
    auto row = [](const char* name, const std::vector<double>& v) {
      std::printf("  %-24s %7.3f  %7.3f  %7.3f\n", name, tools::run::mean(v), tools::run::median(v),
                  tools::run::percentile(v, 0.99));
    };
    if (events) {
      row("(a) event processing", tm.events_ms);
      row("(b) tracking", tm.tracking_ms);
    }
    row("(c) MSCKF odometry", tm.filter_ms);
    row("(d) voxel map", tm.voxel_ms);
    {
      std::vector<double> total;
      for (const pipeline::ModuleTiming::Frame& f : tm.frames)
        total.push_back(f.events_ms + f.tracking_ms + f.filter_ms + f.voxel_ms);
      row("total", total);
    }
    const msckf::MapPointSystem* maps = odo.filter().mapPoints();
    if (maps) {
      const msckf::MapPointStats& ms = maps->stats();
      std::printf("  map points: %zu in the map at the end, %llu registered, %llu refused by "
                  "management, %llu used in updates (%llu chi2-rejected), selection %s, "
                  "management %s\n",
                  maps->map().size(), static_cast<unsigned long long>(ms.registered),
                  static_cast<unsigned long long>(ms.initialized - ms.registered),
                  static_cast<unsigned long long>(ms.points_used),
                  static_cast<unsigned long long>(ms.points_rejected_chi2),
                  msckf::toString(mp.selection.mode),
                  mp.management.enabled ? "voxel_aware" : "none");
    }
    // Run-time sensor faults: one line per kind for the whole run (counted in --stats).
    for (const std::string& w : odo.faultWarnings())
      std::fprintf(stderr, "esvio_run: warning: %s\n", w.c_str());
    // One line per run on the resets: the last reason here, every one in summary.json / --stats.
    if (fs_.resets > 0 && status.outcome != tools::run::Outcome::kFailed) {
      const std::string featureless =
          fs_.featureless > 0 ? ", no features " + std::to_string(fs_.featureless) : "";
      std::fprintf(stderr,
                   "esvio_run: warning: the filter reset %llu time(s) (IMU gaps %llu, divergences "
                   "%llu%s) and initialised again; last: %s\n",
                   static_cast<unsigned long long>(fs_.resets),
                   static_cast<unsigned long long>(fs_.imu_gaps),
                   static_cast<unsigned long long>(fs_.divergences), featureless.c_str(),
                   fs_.last_fault.c_str());
    }
    std::printf("  %.2f s of data in %.2f s wall (%.2f s reading files): %.2fx real time\n",
                data_s, wall, runner.readSeconds(), rtf);

    if (!stats_path.empty()) {
      nlohmann::json j;
      j["dataset"] = dataset;
      j["out"] = out;
      j["features"] = pipeline::toString(opt.features);
      j["init"] = pipeline::toString(opt.init);
      j["frames"] = st.frames;
      j["frames_to_filter"] = st.frames_to_filter;
      j["frames_filtered"] = st.frames_filtered;
      j["frames_before_init"] = st.frames_before_init;
      j["poses"] = traj.size();
      j["observations"] = st.observations;
      j["events"] = {st.events[0], st.events[1]};
      j["imu_samples"] = st.imu_samples;
      j["initialized"] = st.initialized;
      j["t_init"] = st.t_init;
      j["init_delay_s"] = st.t_init - st.t_first;
      j["init_method"] = opt.init == pipeline::InitMode::kGroundTruth
                             ? std::string("groundtruth")
                             : std::string(msckf::toString(fs_.init_method));
      j["data_duration_s"] = data_s;
      j["wall_s"] = wall;
      j["read_s"] = runner.readSeconds();
      j["real_time_factor"] = rtf;
      j["timing"] = {{"events", tools::run::timingJson(tm.events_ms, tm.events_total_s)},
                     {"tracking", tools::run::timingJson(tm.tracking_ms, tm.tracking_total_s)},
                     {"filter", tools::run::timingJson(tm.filter_ms, tm.filter_total_s)},
                     {"voxel_map", tools::run::timingJson(tm.voxel_ms, tm.voxel_total_s)}};
      if (maps) {
        const msckf::MapPointStats& ms = maps->stats();
        const voxelmap::ManagementStats& g = ms.management;
        j["map_points"] = {{"map_size", maps->map().size()},
                           {"voxels", maps->map().numVoxels()},
                           {"init_candidates", ms.init_candidates},
                           {"init_rejected_triangulation", ms.init_rejected_triangulation},
                           {"init_rejected_chi2", ms.init_rejected_chi2},
                           {"initialized", ms.initialized},
                           {"registered", ms.registered},
                           {"marginalized_lost", ms.marginalized_lost},
                           {"removed_gate", ms.removed_gate},
                           {"removed_evicted", ms.removed_evicted},
                           {"evicted_dormant", ms.evicted_dormant},
                           {"reobserved", ms.reobserved},
                           {"dormant", ms.dormant},
                           {"updates", ms.updates},
                           {"points_used", ms.points_used},
                           {"points_rejected_chi2", ms.points_rejected_chi2},
                           {"management",
                            {{"candidates", g.candidates},
                             {"accepted", g.accepted},
                             {"rejected_temporal", g.rejected_temporal},
                             {"rejected_proximity", g.rejected_proximity},
                             {"rejected_capacity", g.rejected_capacity},
                             {"replaced", g.replaced}}}};
      }
      j["msckf"] = tools::run::msckfJson(fs_);
      j["input_faults"] = tools::run::inputFaultsJson(runner.inputFaults());
      j["run_faults"] = tools::run::runFaultsJson(st, odo.faultWarnings());
      nlohmann::json cfg = nlohmann::json::object();
      for (const auto& [k, v] : pipeline::configValues(opt, ropt)) cfg[k] = v;
      j["options"] = cfg;
      j["status"] = tools::run::toString(status.outcome);
      io::writeTextFileAtomically(stats_path, j.dump(2) + "\n");
    }
    if (out_dir) {
      const fs::path d(out);
      io::writeTextFileAtomically((d / "timing.csv").string(), tools::run::timingCsv(tm));
      io::writeTextFileAtomically((d / "map.ply").string(),
                                  tools::run::mapPly(maps ? &maps->map() : nullptr));
      if (maps) {
        const msckf::State& state = odo.filter().state();
        io::writeTextFileAtomically(
            (d / "map_points.csv").string(),
            tools::run::mapPointsCsv(*maps, {state.imu.t, state.imu.T_ItoG()}, births));
      } else {
        fs::remove(d / "map_points.csv");  // an earlier run's, into the same folder
      }
      tools::run::SummaryInputs si;
      si.dataset = dataset;
      si.options = &opt;
      si.odometry = &odo;
      si.runner = &runner;
      si.features = &feature_counts;
      si.groundtruth = &gt;
      si.groundtruth_note = gt_note;
      si.status = status;
      si.wall_s = wall;
      nlohmann::json summary = tools::run::summaryJson(si);
      // Map purity against the true points of ground-truth tracks, when the dataset has them
      // (esvio_sim --gt-features); a bad file costs only this number.
      const fs::path gt_points = fs::path(dataset) / "gt_points.csv";
      if (maps && opt.features == pipeline::FeatureSource::kGtFeatures && !gt.empty() &&
          fs::is_regular_file(gt_points)) {
        try {
          const msckf::State& state = odo.filter().state();
          summary["map_purity_gt_points"] =
              tools::run::gtPointPurityJson(*maps, {state.imu.t, state.imu.T_ItoG()}, gt,
                                            tools::run::readGtPointsCsv(gt_points.string()));
        } catch (const io::InputError& e) {
          std::fprintf(stderr, "esvio_run: warning: %s (no map purity in summary.json)\n",
                       e.what());
        }
      }
      io::writeTextFileAtomically((d / "summary.json").string(), summary.dump(2) + "\n");
      const nlohmann::json& ate = summary["ate"];
      if (ate.is_object())
        for (const char* a : {"se3", "posyaw"})
          if (ate[a].contains("rmse_m"))
            std::printf("  ATE %-6s %.4f m (%.3f %% of %.2f m, %zu poses)\n", a,
                        ate[a]["rmse_m"].get<double>(), ate[a]["percent_of_path"].get<double>(),
                        ate[a]["gt_path_length_m"].get<double>(),
                        ate[a]["matched"].get<std::size_t>());
      if (const auto mp = summary.find("map_purity_gt_points");
          mp != summary.end() && mp->contains("purity"))
        std::printf(
            "  map purity %.3f (%lld of %lld map points within max(2 cm, 1 %% of "
            "distance) of their true points; error median %.4f m)\n",
            (*mp)["purity"].get<double>(), (*mp)["within"].get<long long>(),
            (*mp)["evaluated"].get<long long>(), (*mp)["error_median_m"].get<double>());
      std::printf("  wrote %s/{trajectory.txt,timing.csv,map.ply,%ssummary.json}\n", out.c_str(),
                  maps ? "map_points.csv," : "");
    }
    if (status.outcome == tools::run::Outcome::kFailed)
      std::fprintf(stderr, "esvio_run: error: %s (the trajectory so far is in %s)\n",
                   status.reason.c_str(), traj_path.c_str());
    return static_cast<int>(status.outcome);
  });
}
