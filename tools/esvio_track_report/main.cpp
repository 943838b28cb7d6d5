// esvio_track_report: front-end quality on a dataset written by esvio_sim.
//   esvio_track_report --dataset DIR [--frame-rate 30] [--json OUT]
// Runs EventFrontend over the stereo event files and scores every tracked frame against ground
// truth (estimator/frontend_eval/track_truth.h): the left depth at each frame time is re-rendered
// from the scene named in meta.yaml with the calibration's camera model at the ground-truth pose
// T_ItoW(t + timeshift) * T_CtoI. With labels_{left,right}.h5 it also reports how much of the
// event activity around tracked features is noise.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <fstream>
#include <optional>

#include "estimator/frontend/event_frontend.h"
#include "estimator/frontend_eval/track_truth.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/imu_csv.h"
#include "estimator/io/input_error.h"
#include "estimator/io/trajectory_io.h"
#include "estimator/pipeline/options_table.h"
#include "simulator/render/renderer.h"
#include "tools/common/cli.h"

using namespace esvio;
namespace fs = std::filesystem;

namespace {

struct LabelledEvent {
  double t;
  uint16_t x, y;
  uint8_t label;
};

/// Finds the scene file named in meta.yaml: as written, then relative to the dataset folder and
/// to the source tree (esvio_sim records the path it was given).
std::optional<fs::path> findScene(const std::string& name, const fs::path& dataset) {
  for (const fs::path& p : {fs::path(name), dataset / name, fs::path(ESVIO_SOURCE_DIR) / name})
    if (fs::exists(p)) return p;
  return std::nullopt;
}

// --set NAME=VALUE: any frontend.* key of the options table (estimator/pipeline/options_table.h,
// the same keys as esvio_run's config), named without "frontend." ("tracker.fb_threshold",
// "time_surface.eta", "frame_rate") or by its last part when that is unique ("fb_threshold",
// "eta").
const std::string kFrontend = "frontend.";

std::vector<std::string> frontendKeys() {
  std::vector<std::string> keys;
  for (const pipeline::OptionSpec& o : pipeline::optionTable())
    if (o.key.rfind(kFrontend, 0) == 0) keys.push_back(o.key.substr(kFrontend.size()));
  return keys;
}

/// The frontend.* key that NAME stands for, or "".
std::string frontendKey(const std::string& name) {
  std::string found;
  for (const std::string& k : frontendKeys()) {
    if (k == name) return kFrontend + k;
    const std::size_t dot = k.rfind('.');
    if (dot != std::string::npos && k.compare(dot + 1, std::string::npos, name) == 0) {
      if (!found.empty()) return "";  // ambiguous: the full name is needed
      found = kFrontend + k;
    }
  }
  return found;
}

std::string setNames() {
  std::string s;
  for (const std::string& k : frontendKeys()) s += (s.empty() ? "" : ", ") + k;
  return s;
}

/// "name=value" -> the option; throws std::invalid_argument naming the bad part.
void applySet(const std::string& kv, frontend::EventFrontendOptions* fo) {
  const size_t eq = kv.find('=');
  if (eq == std::string::npos)
    throw std::invalid_argument("--set '" + kv + "': expected NAME=VALUE");
  const std::string name = kv.substr(0, eq), value = kv.substr(eq + 1);
  const std::string key = frontendKey(name);
  if (key.empty())
    throw std::invalid_argument("--set: unknown option '" + name + "' (known: " + setNames() + ")");
  pipeline::PipelineOptions o;
  o.frontend = *fo;
  if (const std::string e = pipeline::setOption(key, value, &o, nullptr); !e.empty())
    throw std::invalid_argument("--set " + name + ": " + e);
  *fo = o.frontend;
}

std::string fmt(double v, int prec = 3) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.*f", prec, v);
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Score the event front-end on a simulated dataset against ground truth"};
  std::string dataset, json_out, scene_override, samples_out;
  double frame_rate = 30.0, duration = 0.0, radius = 3.0;
  int max_features = 0;
  bool undistort = false;
  std::string gyro_prediction = "on";
  std::vector<std::string> sets;
  frontend::truth::TruthOptions truth_opt;
  app.add_option("--dataset", dataset, "dataset directory written by esvio_sim")->required();
  app.add_option("--frame-rate", frame_rate, "time-surface frames per second")
      ->capture_default_str();
  app.add_option("--json", json_out, "also write the numbers as JSON here");
  app.add_option("--samples", samples_out,
                 "also write every scored sample as CSV here: frame (index among the frames "
                 "scored), track id, age, kind (temporal | stereo), tracked pixel u / v, error "
                 "x / y [px] (tracked minus true)");
  app.add_option("--duration", duration, "only the first this many seconds (0 = all)");
  app.add_option("--max-features", max_features, "features per frame (0 = scaled default)");
  app.add_flag("--undistort", undistort, "track on undistorted images");
  app.add_option("--gyro-prediction", gyro_prediction,
                 "start the temporal KLT at the gyro's rotation prediction (imu.csv)")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  double truth_delay = 0.0;
  app.add_option("--truth-delay", truth_delay,
                 "score each frame against the true image of the scene this many seconds before "
                 "its stamp (the render time minus frontend.latency)")
      ->capture_default_str();
  app.add_option("--truth-edge-radius", truth_opt.edge_radius,
                 "px around a feature that must be free of depth edges to score it")
      ->capture_default_str();
  app.add_option("--set", sets,
                 "NAME=VALUE: override a front-end option (repeatable, after the other flags), "
                 "e.g. fb_threshold=0.5 or tracker.fb_threshold=0.5; the frontend.* keys of "
                 "estimator/pipeline/README.md: " +
                     setNames());
  app.add_option("--scene", scene_override, "scene YAML (default: meta.yaml's scene)");
  app.add_option("--noise-radius", radius, "px around tracked features for the noise fraction")
      ->capture_default_str();
  const tools::CliOptions cli{.tool = "esvio_track_report"};
  return tools::runCli(app, argc, argv, cli, [&] {
    {  // --set errors first, before any file is read
      frontend::EventFrontendOptions probe;
      for (const std::string& kv : sets) applySet(kv, &probe);
      if (const std::string e = probe.validate(); !e.empty())
        throw std::invalid_argument("options: " + e);
    }
    const io::DatasetPaths paths = io::DatasetPaths::fromDirectory(dataset);
    paths.checkComplete(true);
    const core::RigCalibration rig = io::readRigCalibration(paths.calib);
    const core::Trajectory gt = io::readTrajectory(paths.groundtruth);
    std::map<std::string, std::string> meta;
    if (fs::exists(paths.meta)) meta = io::readMetaYaml(paths.meta);

    frontend::EventFrontendOptions fo;
    fo.frame_rate = frame_rate;
    fo.tracker = frontend::StereoTrackerOptions::forImageWidth(rig.cam[0].model.width());
    fo.tracker.undistort = undistort;
    if (max_features > 0) fo.tracker.max_features = max_features;
    fo.gyro_prediction = gyro_prediction == "on";
    for (const std::string& kv : sets) applySet(kv, &fo);
    if (const std::string e = fo.validate(); !e.empty())
      throw std::invalid_argument("options: " + e);
    frontend::EventFrontend fe(rig, fo);
    // Gyro samples are fed up to each event window's end (IMU clock) plus a margin, as the
    // pipeline does, so every frame's interval is covered.
    std::optional<io::ImuCsvReader> imu;
    if (fo.gyro_prediction) {
      if (!fs::exists(paths.imu))
        throw std::invalid_argument("--gyro-prediction on: no " + paths.imu +
                                    " (use --gyro-prediction off)");
      imu.emplace(paths.imu);
    }

    std::array<io::DsecEventReader, 2> reader{
        io::DsecEventReader(paths.events_left, rig.cam[0].model.width(), rig.cam[0].model.height()),
        io::DsecEventReader(paths.events_right, rig.cam[1].model.width(),
                            rig.cam[1].model.height())};
    std::optional<io::DsecLabelReader> labels_left;
    if (fs::exists(paths.labels_left)) {
      labels_left.emplace(paths.labels_left);
      if (labels_left->size() != reader[0].size())
        throw io::InputError(paths.labels_left, "/labels", "length differs from events_left.h5");
    }

    // Ground truth: scene + renderer for depth.
    std::optional<fs::path> scene_file;
    if (!scene_override.empty()) {
      if (!fs::exists(scene_override))
        throw std::invalid_argument("--scene: no such file '" + scene_override + "'");
      scene_file = scene_override;
    } else if (meta.count("scene")) {
      scene_file = findScene(meta.at("scene"), dataset);
      if (!scene_file)
        std::fprintf(stderr,
                     "esvio_track_report: warning: scene '%s' of meta.yaml not found; "
                     "no ground-truth errors\n",
                     meta.at("scene").c_str());
    } else {
      std::fprintf(stderr,
                   "esvio_track_report: warning: %s has no 'scene'; no ground-truth "
                   "errors\n",
                   paths.meta.c_str());
    }
    std::unique_ptr<render::Renderer> renderer;
    if (scene_file) {
      const render::Scene scene = render::Scene::load(*scene_file);
      render::RendererOptions ro;
      ro.supersampling = 1;  // depth comes from one representative sample anyway
      renderer =
          std::make_unique<render::Renderer>(std::make_shared<render::GlContext>(), scene, ro);
    }
    frontend::truth::TrackEvaluator eval(rig, truth_opt);
    eval.keepSamples(!samples_out.empty());

    // The span of the cameras that have events (an empty file's tFirst() is its t_offset, not
    // an event time; counting it could make a loop of 1e11 windows). The clocks must overlap:
    // streaming through a gap between them takes hours and scores nothing.
    std::vector<io::TimeSpan> spans;
    for (int i = 0; i < 2; ++i) {
      if (reader[i].size() == 0) {
        std::fprintf(stderr, "esvio_track_report: warning: %s: no events at all\n",
                     reader[i].path().c_str());
        continue;
      }
      io::requirePlausibleSeconds(reader[i].path(), "/t_offset", reader[i].tFirst());
      spans.push_back({reader[i].path(), reader[i].tFirst(), reader[i].tLast()});
    }
    if (spans.empty())
      throw io::InputError(paths.events_left, "",
                           "no events, and none in events_right.h5 either: nothing to track");
    if (spans.size() == 2) io::requireOverlap(spans[0], spans[1], "camera clock");
    if (!gt.empty())
      io::requireOverlap(spans[0],
                         {paths.groundtruth, gt.front().t - rig.timeshift_cam_imu,
                          gt.back().t - rig.timeshift_cam_imu},
                         "camera clock, ground-truth times minus timeshift_cam_imu");
    double t0 = spans[0].first, t_stop = spans[0].last;
    for (const io::TimeSpan& s : spans) {
      t0 = std::min(t0, s.first);
      t_stop = std::max(t_stop, s.last);
    }
    if (duration > 0.0) t_stop = std::min(t_stop, t0 + duration);
    const double dt = 0.01;
    std::deque<LabelledEvent> pending;  // left events not yet assigned to a frame
    size_t near_total = 0, near_noise = 0, all_total = 0, all_noise = 0, frames = 0,
           truth_frames = 0;
    double fe_seconds = 0.0;
    std::vector<double> features_per_frame;
    frontend::TrackerStats lost;  // summed over frames: what each check removed
    std::array<size_t, 2> events_in{0, 0};
    cv::Mat mask;
    for (double ta = t0; ta <= t_stop; ta += dt) {
      const double tb = std::min(ta + dt, t_stop + 1e-6);
      std::array<core::EventArray, 2> ev;
      std::pair<size_t, size_t> range0;
      for (int i = 0; i < 2; ++i) {
        const auto r = reader[i].indexRange(ta, tb);
        if (i == 0) range0 = r;
        ev[i] = reader[i].readIndexRange(r.first, r.second);
        events_in[i] += ev[i].size();
      }
      std::vector<uint8_t> lab;
      if (labels_left) lab = labels_left->read(range0.first, range0.second);
      for (size_t k = 0; k < ev[0].size(); ++k)
        pending.push_back({ev[0].t[k], ev[0].x[k], ev[0].y[k], lab.empty() ? uint8_t(0) : lab[k]});
      if (imu) {
        double ti;
        core::ImuSample m;
        while (imu->peekTime(&ti) && ti <= tb + rig.timeshift_cam_imu + 0.02 && imu->next(&m))
          fe.feedGyro(m.t, m.w);
      }
      // Every event with t < tb is in; the files hold microseconds, so t <= tb - 0.5 us too.
      const auto c0 = std::chrono::steady_clock::now();
      std::vector<frontend::TrackedFrame> out = fe.process(ev[0], ev[1], tb - 0.5e-6);
      fe_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
      for (const frontend::TrackedFrame& f : out) {
        ++frames;
        // process() may return several frames per batch; the stats are of the last one only,
        // which is exact at 10 ms batches and frame rates up to 100 Hz.
        if (&f == &out.back()) {
          const frontend::TrackerStats& s = fe.tracker().stats();
          lost.tracked += s.tracked;
          lost.lost_klt += s.lost_klt;
          lost.anchor_refined += s.anchor_refined;
          lost.lost_fb += s.lost_fb;
          lost.lost_error += s.lost_error;
          lost.lost_ransac += s.lost_ransac;
          lost.lost_duplicate += s.lost_duplicate;
          lost.detected += s.detected;
          lost.stereo_matched += s.stereo_matched;
          lost.stereo_lost_klt += s.stereo_lost_klt;
          lost.stereo_lost_fb += s.stereo_lost_fb;
          lost.stereo_lost_error += s.stereo_lost_error;
          lost.stereo_lost_epipolar += s.stereo_lost_epipolar;
          lost.stereo_lost_depth += s.stereo_lost_depth;
        }
        features_per_frame.push_back(static_cast<double>(f.features.size()));
        // Noise around the tracked features during the frame interval.
        mask = cv::Mat::zeros(rig.cam[0].model.height(), rig.cam[0].model.width(), CV_8UC1);
        for (const auto& feat : f.features)
          cv::circle(mask, cv::Point(cvRound(feat.uv[0].x()), cvRound(feat.uv[0].y())),
                     static_cast<int>(std::lround(radius)), cv::Scalar(255), cv::FILLED);
        while (!pending.empty() && pending.front().t <= f.t) {
          const LabelledEvent& e = pending.front();
          ++all_total;
          all_noise += e.label != 0;
          if (mask.at<uint8_t>(e.y, e.x)) {
            ++near_total;
            near_noise += e.label != 0;
          }
          pending.pop_front();
        }
        if (!renderer) continue;
        core::Pose T_ItoW;
        if (!core::interpolateAt(gt, f.t - truth_delay + rig.timeshift_cam_imu, &T_ItoW))
          continue;
        const std::array<core::Pose, 2> T_CtoW{T_ItoW * rig.cam[0].T_CtoI,
                                               T_ItoW * rig.cam[1].T_CtoI};
        eval.addFrame(f, T_CtoW, renderer->render(T_CtoW[0], rig.cam[0].model).depth);
        ++truth_frames;
      }
    }

    const frontend::truth::TrackQuality q = eval.summary();
    const auto fpf = frontend::truth::percentiles(features_per_frame);
    const bool have_labels = labels_left.has_value();
    const double noise_near = near_total ? double(near_noise) / near_total : 0.0;
    const double noise_all = all_total ? double(all_noise) / all_total : 0.0;
    const std::string noise_name = meta.count("noise.name") ? meta.at("noise.name") : "?";

    std::printf("esvio_track_report: %s (noise %s, %dx%d, %.2f s, %zu frames at %.1f Hz)\n",
                dataset.c_str(), noise_name.c_str(), rig.cam[0].model.width(),
                rig.cam[0].model.height(), t_stop - t0, frames, frame_rate);
    std::printf("  %-38s %s\n", "metric", "value");
    auto row = [](const char* name, const std::string& v) {
      std::printf("  %-38s %s\n", name, v.c_str());
    };
    if (renderer) {
      row("temporal error mean [px]", fmt(q.temporal_error.mean));
      row("temporal error median [px]", fmt(q.temporal_error.p50));
      row("temporal error p90 / max [px]",
          fmt(q.temporal_error.p90) + " / " + fmt(q.temporal_error.max));
      row("temporal samples", std::to_string(q.temporal_error.n));
      for (std::size_t b = 0; b < q.temporal_by_age.size(); ++b) {
        const auto& e = q.temporal_by_age[b];
        const std::string name = "  temporal mean / p90, age " + frontend::truth::temporalAgeBinName(b) + " [px]";
        row(name.c_str(), e.n ? fmt(e.mean) + " / " + fmt(e.p90) + " (" + std::to_string(e.n) +
                                    " samples)"
                              : std::string("-"));
      }
      row("stereo precision (<= 2 px)", fmt(q.stereo_precision));
      row("stereo error median / p90 / max [px]", fmt(q.stereo_error.p50) + " / " +
                                                      fmt(q.stereo_error.p90) + " / " +
                                                      fmt(q.stereo_error.max));
      row("stereo samples", std::to_string(q.stereo_error.n));
      row("detections without truth (depth edge)", std::to_string(q.no_truth));
      row("samples not scored: true point out of view (temporal / stereo)",
          std::to_string(q.temporal_out_of_view) + " / " + std::to_string(q.stereo_out_of_view));
    }
    row("stereo match ratio", fmt(q.stereo_ratio));
    row("track length mean [frames]", fmt(q.track_length.mean, 2));
    row("track length p50 / p90 / max [frames]", fmt(q.track_length.p50, 0) + " / " +
                                                     fmt(q.track_length.p90, 0) + " / " +
                                                     fmt(q.track_length.max, 0));
    row("tracks", std::to_string(q.tracks));
    row("anchor refinements (tracks x frames)", std::to_string(lost.anchor_refined));
    row("frames with gyro prediction / without", std::to_string(fe.framesWithGyroPrior()) + " / " +
                                                     std::to_string(fe.framesWithoutGyroPrior()));
    row("features per frame mean / min",
        fmt(fpf.mean, 1) + " / " +
            fmt(features_per_frame.empty()
                    ? 0.0
                    : *std::min_element(features_per_frame.begin(), features_per_frame.end()),
                0));
    if (have_labels) {
      row("noise fraction near features", fmt(noise_near));
      row("noise fraction of all left events", fmt(noise_all));
    }
    const double span = std::max(t_stop - t0, 1e-9);
    row("events/s left / right [M]",
        fmt(events_in[0] / span / 1e6, 2) + " / " + fmt(events_in[1] / span / 1e6, 2));
    row("temporal losses klt / fb / error / ransac / dup",
        std::to_string(lost.lost_klt) + " / " + std::to_string(lost.lost_fb) + " / " +
            std::to_string(lost.lost_error) + " / " + std::to_string(lost.lost_ransac) + " / " +
            std::to_string(lost.lost_duplicate));
    row("stereo losses klt / fb / error / epipolar / depth",
        std::to_string(lost.stereo_lost_klt) + " / " + std::to_string(lost.stereo_lost_fb) + " / " +
            std::to_string(lost.stereo_lost_error) + " / " +
            std::to_string(lost.stereo_lost_epipolar) + " / " +
            std::to_string(lost.stereo_lost_depth));
    row("front-end wall time per frame [ms]", fmt(frames ? 1e3 * fe_seconds / frames : 0.0, 2));

    if (!json_out.empty()) {
      nlohmann::json j;
      j["dataset"] = dataset;
      j["noise"] = noise_name;
      j["frames"] = frames;
      j["frame_rate"] = frame_rate;
      j["ground_truth"] = renderer != nullptr;
      j["truth_frames"] = truth_frames;
      j["temporal_error"] = {{"mean", q.temporal_error.mean},
                             {"median", q.temporal_error.p50},
                             {"p90", q.temporal_error.p90},
                             {"max", q.temporal_error.max},
                             {"n", q.temporal_error.n}};
      nlohmann::json by_age = nlohmann::json::array();
      for (std::size_t b = 0; b < q.temporal_by_age.size(); ++b) {
        const auto& e = q.temporal_by_age[b];
        by_age.push_back({{"ages", frontend::truth::temporalAgeBinName(b)},
                          {"mean", e.mean},
                          {"median", e.p50},
                          {"p90", e.p90},
                          {"n", e.n}});
      }
      j["temporal_error_by_age"] = by_age;
      j["stereo"] = {{"precision", q.stereo_precision},
                     {"median_error", q.stereo_error.p50},
                     {"n", q.stereo_error.n},
                     {"match_ratio", q.stereo_ratio}};
      j["track_length"] = {{"mean", q.track_length.mean},
                           {"p50", q.track_length.p50},
                           {"p90", q.track_length.p90},
                           {"max", q.track_length.max},
                           {"tracks", q.tracks}};
      j["features_per_frame"] = fpf.mean;
      j["events_per_second"] = {events_in[0] / span, events_in[1] / span};
      j["losses"] = {{"klt", lost.lost_klt},
                     {"fb", lost.lost_fb},
                     {"error", lost.lost_error},
                     {"ransac", lost.lost_ransac},
                     {"duplicate", lost.lost_duplicate},
                     {"stereo_klt", lost.stereo_lost_klt},
                     {"stereo_fb", lost.stereo_lost_fb},
                     {"stereo_error", lost.stereo_lost_error},
                     {"stereo_epipolar", lost.stereo_lost_epipolar},
                     {"stereo_depth", lost.stereo_lost_depth}};
      j["no_truth"] = q.no_truth;
      j["out_of_view"] = {{"temporal", q.temporal_out_of_view},
                          {"stereo", q.stereo_out_of_view}};
      j["gyro_prediction"] = {{"enabled", fo.gyro_prediction},
                              {"frames_with", fe.framesWithGyroPrior()},
                              {"frames_without", fe.framesWithoutGyroPrior()}};
      if (have_labels) j["noise_fraction"] = {{"near_features", noise_near}, {"all", noise_all}};
      j["frontend_ms_per_frame"] = frames ? 1e3 * fe_seconds / frames : 0.0;
      const std::string tmp = json_out + ".partial";
      std::ofstream(tmp) << j.dump(2) << "\n";
      fs::rename(tmp, json_out);
    }
    if (!samples_out.empty()) {
      // Written to a side file and renamed, so a failed run leaves no half-written CSV (and
      // no side file either).
      const std::string tmp = samples_out + ".partial";
      std::FILE* f = std::fopen(tmp.c_str(), "w");
      if (!f) throw std::runtime_error(samples_out + ": cannot write");
      bool ok = std::fprintf(f, "# frame,id,age,kind,u,v,ex,ey\n") > 0;
      for (const frontend::truth::ErrorSample& e : eval.samples())
        ok = ok && std::fprintf(f, "%zu,%llu,%d,%s,%.4f,%.4f,%.4f,%.4f\n", e.frame,
                                static_cast<unsigned long long>(e.id), e.age,
                                e.kind == 0 ? "temporal" : "stereo", e.u, e.v, e.ex, e.ey) > 0;
      ok = !std::ferror(f) && ok;
      if (std::fclose(f) != 0 || !ok) {
        std::error_code ec;
        fs::remove(tmp, ec);
        throw std::runtime_error(samples_out + ": write failed");
      }
      fs::rename(tmp, samples_out);
    }
    return 0;
  });
}
