#include "tools/esvio_sweep/job_runner.h"

#include <signal.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "estimator/core/output_version.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/text_parse.h"
#include "estimator/io/trajectory_io.h"
#include "simulator/render/scene.h"
#include "tools/esvio_sweep/map_purity.h"
#include "tools/esvio_sweep/process.h"

namespace fs = std::filesystem;

namespace esvio::tools::sweep {

std::string Paths::datasetRoot() const {
  return datasets.empty() ? (fs::path(out) / "datasets").string() : datasets;
}
std::string Paths::datasetDir(const DatasetNode& d) const {
  return (fs::path(datasetRoot()) / d.key).string();
}
std::string Paths::datasetData(const DatasetNode& d) const {
  return (fs::path(datasetDir(d)) / "data").string();
}
std::string Paths::jobDir(const Job& j) const { return (fs::path(out) / "jobs" / j.id()).string(); }

namespace {

// {out}, {input}, {dir} of a node's arguments.
std::vector<std::string> substitute(const std::vector<std::string>& args, const std::string& out,
                                    const std::string& input, const std::string& dir) {
  std::vector<std::string> r;
  for (std::string a : args) {
    for (const auto& [key, value] :
         {std::pair<std::string, std::string>{"{out}", out}, {"{input}", input}, {"{dir}", dir}})
      for (std::size_t p; (p = a.find(key)) != std::string::npos;) a.replace(p, key.size(), value);
    r.push_back(a);
  }
  return r;
}

// A marker: absent -> false; the same recipe -> true; another -> error naming the file.
bool checkMarker(const std::string& marker, const std::string& recipe, const std::string& what) {
  if (!fs::exists(marker)) return false;
  if (readText(marker) != recipe)
    throw std::runtime_error(marker + ": " + what +
                             " was made from another sweep definition (the sweep file, or the "
                             "simulator's or estimator's output version, changed since); use "
                             "another --out folder, or delete this one");
  return true;
}

// The esvio_run config of a job: run.config, then the variant's, later keys winning; written as
// nested maps, keys sorted (deterministic).
std::string configYaml(const SweepSpec& s, const Variant& v) {
  std::map<std::string, std::string> merged;
  for (const ConfigOverrides* c : {&s.run.config, &v.config})
    for (const auto& [k, value] : *c) merged[k] = value;
  std::string out = "# esvio_sweep: run.config + variant " + v.name + "\n";
  std::vector<std::string> open;  // the map path written so far
  for (const auto& [key, value] : merged) {
    std::vector<std::string> parts;
    std::size_t start = 0;
    for (std::size_t dot; (dot = key.find('.', start)) != std::string::npos; start = dot + 1)
      parts.push_back(key.substr(start, dot - start));
    const std::string leaf = key.substr(start);
    std::size_t common = 0;
    while (common < open.size() && common < parts.size() && open[common] == parts[common]) ++common;
    open.resize(common);
    for (std::size_t i = common; i < parts.size(); ++i) {
      out += std::string(2 * i, ' ') + parts[i] + ":\n";
      open.push_back(parts[i]);
    }
    out += std::string(2 * parts.size(), ' ') + leaf + ": " + value + "\n";
  }
  return out;
}

std::vector<std::string> runArgs(const SweepSpec& s) {
  std::vector<std::string> a = {"--features", s.run.features, "--init", s.run.init};
  if (s.run.max_duration > 0)
    a.insert(a.end(), {"--max-duration", io::formatDouble(s.run.max_duration)});
  return a;
}

double seconds(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

bool interruption(const ProcessStatus& st) {
  return !st.exited && (st.signal == SIGINT || st.signal == SIGTERM || st.signal == SIGKILL ||
                        st.signal == SIGHUP);
}

// "esvio_run: error: X" -> "X".
std::string stripTool(std::string line) {
  for (const char* prefix : {"esvio_run: error: ", "esvio_run: "})
    if (line.rfind(prefix, 0) == 0) return line.substr(std::string(prefix).size());
  return line;
}

// The share of noise-labelled events of a dataset, from the simulator's label counts.
double eventsNoiseFraction(const std::string& meta_path) {
  if (!fs::exists(meta_path)) return JobResult::kNaN;
  const std::map<std::string, std::string> meta = io::readMetaYaml(meta_path);
  double total = 0.0, signal = 0.0;
  for (const auto& [k, v] : meta) {
    if (k.rfind("stats.labels_", 0) != 0) continue;
    double x = 0.0;
    if (!io::parseDouble(v, &x)) continue;
    total += x;
    if (k.size() > 7 && k.compare(k.size() - 7, 7, ".signal") == 0) signal += x;
  }
  return total > 0 ? (total - signal) / total : JobResult::kNaN;
}

// A config value of esvio_run's --stats "options" (all values are text there).
double optionValue(const nlohmann::json& stats, const std::string& key, double fallback) {
  if (!stats.contains("options") || !stats["options"].contains(key)) return fallback;
  double v = fallback;
  io::parseDouble(stats["options"][key].get<std::string>(), &v);
  return v;
}

}  // namespace

std::string jobRecipe(const SweepPlan& plan, const Job& job) {
  const SweepSpec& s = plan.spec;
  std::string r = "job " + job.line() + "\nestimator output version " +
                  std::string(core::kEstimatorOutputVersion) + "\nesvio_run";
  for (const std::string& a : runArgs(s)) r += " " + a;
  r += "\nconfig\n" + configYaml(s, s.variants[job.variant]);
  char eval[160];
  std::snprintf(eval, sizeof eval, "evaluation purity_abs_m %.17g purity_rel %.17g radius %d\n",
                s.evaluation.purity_abs_m, s.evaluation.purity_rel,
                s.evaluation.noise_support_radius_px);
  r += eval;
  r += "dataset " + plan.datasets[job.dataset].key + "\n" + plan.datasets[job.dataset].recipe();
  return r;
}

bool datasetDone(const SweepPlan& plan, const Paths& paths, int node) {
  const DatasetNode& d = plan.datasets[node];
  return checkMarker((fs::path(paths.datasetDir(d)) / "done").string(), d.recipe(),
                     "dataset " + d.key);
}

bool jobDone(const SweepPlan& plan, const Paths& paths, int job) {
  const Job& j = plan.jobs[job];
  return checkMarker((fs::path(paths.jobDir(j)) / "done").string(), jobRecipe(plan, j),
                     "job " + j.id());
}

void ensureDataset(const SweepPlan& plan, const Paths& paths, int node) {
  const DatasetNode& d = plan.datasets[node];
  if (d.input >= 0) ensureDataset(plan, paths, d.input);
  const fs::path dir = paths.datasetDir(d);
  fs::create_directories(dir);
  FileLock lock((dir / "lock").string());
  if (datasetDone(plan, paths, node)) return;
  // A killed earlier attempt: start over.
  const fs::path data = paths.datasetData(d);
  fs::remove_all(data);
  fs::remove_all(data.string() + ".partial");
  for (const auto& [name, text] : d.files) io::writeTextFileAtomically((dir / name).string(), text);
  std::vector<std::string> argv = {siblingTool(d.tool)};
  const std::string input = d.input >= 0 ? paths.datasetData(plan.datasets[d.input]) : "";
  for (const std::string& a : substitute(d.args, data.string(), input, dir.string()))
    argv.push_back(a);
  const std::string out_log = (dir / (d.tool + ".stdout")).string();
  const std::string err_log = (dir / (d.tool + ".stderr")).string();
  const ProcessStatus st = runProcess(argv, out_log, err_log);
  if (!st.ok())
    throw std::runtime_error("dataset " + d.key + ": " + d.tool + " failed (" + st.describe() +
                             "): " + lastLine(err_log) + " [" + err_log + "]");
  io::writeTextFileAtomically((dir / "done").string(), d.recipe());
}

JobResult specFields(const SweepPlan& plan, const Job& job) {
  const SweepSpec& s = plan.spec;
  const Sequence& q = plan.sequences[job.sequence];
  JobResult r;
  r.line = job.line();
  r.sequence = q.name;
  r.scene = s.scenes[q.scene].name;
  r.motion = s.trajectories[q.trajectory].motion;
  r.trajectory_seed = s.trajectories[q.trajectory].seed;
  r.duration_s = s.trajectories[q.trajectory].duration;
  r.rig = s.rigs[q.rig].name;
  r.noise = s.noise[job.noise].name;
  r.seed = job.seed;
  r.variant = s.variants[job.variant].name;
  r.map_points = s.variants[job.variant].map_points;
  return r;
}

JobResult readJobResult(const SweepPlan& plan, const Paths& paths, int job) {
  const Job& j = plan.jobs[job];
  if (!jobDone(plan, paths, job)) return specFields(plan, j);
  const std::string path = (fs::path(paths.jobDir(j)) / "result.json").string();
  nlohmann::json js;
  try {
    js = nlohmann::json::parse(readText(path));
    return resultFromJson(js);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
}

JobResult runJob(const SweepPlan& plan, const Paths& paths, int job_index) {
  const Job& job = plan.jobs[job_index];
  const SweepSpec& s = plan.spec;
  if (jobDone(plan, paths, job_index)) return readJobResult(plan, paths, job_index);
  ensureDataset(plan, paths, job.dataset);

  const fs::path dir = paths.jobDir(job);
  // Two processes given the same line (a job array resubmitted while it runs) take turns: the
  // second finds the first one's marker. The lock file is beside the folder, which is wiped.
  fs::create_directories(dir.parent_path());
  FileLock lock(dir.string() + ".lock");
  if (jobDone(plan, paths, job_index)) return readJobResult(plan, paths, job_index);
  fs::remove_all(dir);  // a killed earlier attempt
  fs::create_directories(dir);
  const Variant& variant = s.variants[job.variant];
  io::writeTextFileAtomically((dir / "config.yaml").string(), configYaml(s, variant));
  const DatasetNode& node = plan.datasets[job.dataset];
  const std::string data = paths.datasetData(node);
  std::vector<std::string> argv = {
      siblingTool("esvio_run"),      "--dataset", data, "--out", (dir / "run").string(), "--config",
      (dir / "config.yaml").string()};
  for (const std::string& a : runArgs(s)) argv.push_back(a);
  argv.insert(argv.end(), {"--stats", (dir / "stats.json").string(), "--quiet"});
  const std::string out_log = (dir / "esvio_run.stdout").string();
  const std::string err_log = (dir / "esvio_run.stderr").string();
  const auto t0 = std::chrono::steady_clock::now();
  const ProcessStatus st = runProcess(argv, out_log, err_log);
  JobResult r = specFields(plan, job);
  r.done = true;
  r.run_time_s = seconds(t0);
  if (interruption(st))
    throw std::runtime_error("job " + job.id() + ": esvio_run was interrupted (" + st.describe() +
                             ")");
  if (st.exited && st.code == 2)  // a malformed command line: the sweep's fault, not a result
    throw std::runtime_error("job " + job.id() +
                             ": esvio_run rejected its command line: " + lastLine(err_log));

  // How the run ended.
  const fs::path summary_path = dir / "run" / "summary.json";
  nlohmann::json summary;
  if (st.exited && fs::exists(summary_path))
    summary = nlohmann::json::parse(readText(summary_path.string()));
  if (!st.exited) {
    r.status = "crashed";
    r.exit_code = -st.signal;
    r.reason = "esvio_run " + st.describe();
  } else {
    r.exit_code = st.code;
    r.status = st.code == 0 ? "complete" : st.code == 3 ? "complete_with_faults" : "failed";
    if (summary.is_object() && summary.contains("status_reason"))
      r.reason = summary["status_reason"].get<std::string>();
    if (r.reason.empty() && st.code != 0) r.reason = stripTool(lastLine(err_log));
  }
  if (summary.is_object()) {
    const nlohmann::json& ate = summary["ate"];
    auto take = [&](const char* align, double* m, double* pct, double* dist) {
      if (!ate.is_object() || !ate.contains(align) || !ate[align].contains("rmse_m")) return;
      *m = ate[align]["rmse_m"].get<double>();
      *pct = ate[align]["percent_of_path"].get<double>();
      if (dist) *dist = ate[align]["gt_path_length_m"].get<double>();
    };
    take("se3", &r.ate_se3_m, &r.ate_se3_percent, &r.distance_m);
    take("posyaw", &r.ate_posyaw_m, &r.ate_posyaw_percent, nullptr);
    r.poses = summary["frames"]["poses"].get<int64_t>();
    r.resets = summary["faults"]["resets"].get<int64_t>();
    r.map_size_final = summary["map"]["size"].get<int64_t>();
    r.map_points = summary["map"]["enabled"].get<bool>();
  }

  // Map purity (only with the voxel map, and only for runs that produced one).
  const auto t1 = std::chrono::steady_clock::now();
  const fs::path mp_path = dir / "run" / "map_points.csv";
  if (r.map_points && fs::exists(mp_path)) {
    const std::vector<MapPointRecord> points = readMapPointsCsv(mp_path.string());
    r.map_points_total = static_cast<int64_t>(points.size());
    const io::DatasetPaths dp = io::DatasetPaths::fromDirectory(data);
    const core::RigCalibration rig = io::readRigCalibration(dp.calib);
    if (!points.empty()) {
      const core::Trajectory gt = io::readTrajectory(dp.groundtruth, io::TrajectoryFormat::kTum);
      const render::Scene scene =
          render::Scene::load(s.scenes[plan.sequences[job.sequence].scene].file);
      SurfaceRaycaster raycaster(scene);
      PurityOptions po;
      po.abs_m = s.evaluation.purity_abs_m;
      po.rel = s.evaluation.purity_rel;
      const GeometricPurity g = geometricPurity(points, gt, rig, raycaster, po);
      r.purity_evaluated = g.evaluated;
      r.purity_within = g.within;
      r.purity = g.purity;
      r.purity_median_error_m = g.median_abs_error_m;
      if (fs::exists(dp.labels_left) && s.run.features == "events") {
        nlohmann::json stats;
        if (fs::exists(dir / "stats.json"))
          stats = nlohmann::json::parse(readText((dir / "stats.json").string()));
        NoiseSupportOptions no;
        no.eta = optionValue(stats, "frontend.time_surface.eta", no.eta);
        no.radius_px =
            s.evaluation.noise_support_radius_px >= 0
                ? s.evaluation.noise_support_radius_px
                : detectorSupportRadius(
                      static_cast<int>(optionValue(stats, "frontend.tracker.block_size", 3)),
                      static_cast<int>(optionValue(stats, "frontend.tracker.smoothing_kernel", 3)));
        const NoiseBirth nb = noiseBorn(points, dp.events_left, dp.labels_left,
                                        rig.cam[0].model.width(), rig.cam[0].model.height(), no);
        r.noise_evaluated = nb.evaluated;
        r.noise_born = nb.noise_born;
        r.noise_born_share = nb.share_born;
        r.noise_share_mean = nb.mean_noise_share;
      }
    }
  }
  r.events_noise_fraction = eventsNoiseFraction(io::DatasetPaths::fromDirectory(data).meta);
  r.eval_time_s = seconds(t1);

  io::writeTextFileAtomically((dir / "result.json").string(), toJson(r).dump(2) + "\n");
  io::writeTextFileAtomically((dir / "done").string(), jobRecipe(plan, job));
  return r;
}

}  // namespace esvio::tools::sweep
