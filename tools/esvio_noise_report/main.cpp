// esvio_noise_report: the noise statistics of an event stream (estimator/eval/event_statistics.h)
// for an event file of any format estimator/io reads, a ROS bag topic, or a dataset directory
// (both cameras; a simulated one's labels give the true noise rates beside the estimates), to
// put simulated sensors side by side with real ones (simulator/README.md).
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <vector>

#include "estimator/eval/event_statistics.h"
#include "estimator/io/calibration_io.h"
#include "estimator/io/dataset.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/event_source.h"
#include "estimator/io/input_error.h"
#include "tools/common/cli.h"

using namespace esvio;
namespace fs = std::filesystem;

namespace {

// What the simulator's labels say (labels_*.h5: 0 signal, 1 shot, 2 leak, 3 hot pixel).
struct TrueNoise {
  bool have = false;
  std::array<std::size_t, 4> counts{};
  std::size_t hot_pixels = 0;
};

struct CameraReport {
  std::string name, file, format;
  eval::EventStatisticsReport stats;
  TrueNoise truth;
};

CameraReport measure(const std::string& name, const std::string& file, int w, int h,
                     const std::string& topic, const std::string& labels,
                     const eval::EventStatisticsOptions& o) {
  std::unique_ptr<io::EventSource> src = io::EventSource::open(file, w, h, topic, "--topic");
  if (src->width() > 0 && src->height() > 0) {
    w = src->width();
    h = src->height();
  }
  if (w <= 0 || h <= 0)
    throw io::InputError(file, "", "the file declares no sensor size: pass --width and --height");
  CameraReport r;
  r.name = name;
  r.file = file;
  r.format = src->formatDetail();
  eval::EventStatistics stats(w, h, o);
  std::optional<io::DsecLabelReader> lab;
  if (!labels.empty() && fs::exists(labels)) {
    lab.emplace(labels);
    r.truth.have = true;
  }
  std::vector<uint32_t> hot_count;
  if (lab) hot_count.assign(static_cast<std::size_t>(w) * h, 0);
  core::EventArray batch;
  std::size_t done = 0;
  while (src->next(1 << 16, &batch) > 0) {
    try {
      stats.add(batch);
    } catch (const std::invalid_argument& e) {
      throw io::InputError(file, "events " + std::to_string(done) + "..", e.what());
    }
    if (lab) {
      if (done + batch.size() > lab->size())
        throw io::InputError(labels, "", "fewer labels than events in " + file);
      const std::vector<uint8_t> l = lab->read(done, done + batch.size());
      for (std::size_t k = 0; k < l.size(); ++k) {
        if (l[k] < 4) ++r.truth.counts[l[k]];
        if (l[k] == 3) ++hot_count[static_cast<std::size_t>(batch.y[k]) * w + batch.x[k]];
      }
    }
    done += batch.size();
  }
  r.stats = stats.finish();
  for (uint32_t c : hot_count) r.truth.hot_pixels += c > 0;
  return r;
}

void print(const CameraReport& c) {
  const auto& s = c.stats;
  std::printf("%s: %s (%s)\n", c.name.c_str(), c.file.c_str(), c.format.c_str());
  std::printf(
      "  events %zu, %dx%d, [%.6f, %.6f] s, span %.6f s, %.4g Hz per pixel, ON %.3f, "
      "active pixels %.3f\n",
      s.events, s.width, s.height, s.t_first, s.t_last, s.span, s.rate_per_pixel_hz, s.on_fraction,
      s.active_pixel_fraction);
  std::printf("  pixel rate [Hz]: p50 %.4g  p90 %.4g  p99 %.4g  max %.4g\n", s.pixel_rate_p50_hz,
              s.pixel_rate_p90_hz, s.pixel_rate_p99_hz, s.pixel_rate_max_hz);
  std::printf("  hot pixels %zu (fraction %.3g), median rate %.4g Hz, %zu events\n", s.hot_pixels,
              s.hot_pixel_fraction, s.hot_pixel_rate_median_hz, s.hot_pixel_events);
  std::printf(
      "  isolated events %.4f of all, %.4g Hz per pixel, ON %.3f; background rate %.4g Hz per "
      "pixel%s\n",
      s.isolated_fraction, s.isolated_rate_hz, s.isolated_on_fraction, s.background_rate_hz,
      s.background_saturated ? " (saturated: at least this)" : "");
  std::printf(
      "  same-pixel intervals %zu: p1 %.3g s  p10 %.3g s  p50 %.3g s  p90 %.3g s; "
      "below 100 us %.4f\n",
      s.intervals, s.interval_p1, s.interval_p10, s.interval_p50, s.interval_p90,
      s.interval_below_100us_fraction);
  if (c.truth.have) {
    const double px = static_cast<double>(s.width) * s.height;
    const double span = s.span > 0 ? s.span : 1.0;
    std::printf(
        "  labels: signal %zu, shot %zu, leak %zu, hot %zu events on %zu pixels; true "
        "shot + leak rate %.4g Hz per pixel\n",
        c.truth.counts[0], c.truth.counts[1], c.truth.counts[2], c.truth.counts[3],
        c.truth.hot_pixels,
        static_cast<double>(c.truth.counts[1] + c.truth.counts[2]) / (px * span));
  }
}

nlohmann::json toJson(const CameraReport& c) {
  const auto& s = c.stats;
  nlohmann::json j;
  j["camera"] = c.name;
  j["file"] = c.file;
  j["format"] = c.format;
  j["events"] = s.events;
  j["width"] = s.width;
  j["height"] = s.height;
  j["t_first"] = s.t_first;
  j["t_last"] = s.t_last;
  j["span_s"] = s.span;
  j["rate_per_pixel_hz"] = s.rate_per_pixel_hz;
  j["on_fraction"] = s.on_fraction;
  j["active_pixel_fraction"] = s.active_pixel_fraction;
  j["pixel_rate_hz"] = {{"p50", s.pixel_rate_p50_hz},
                        {"p90", s.pixel_rate_p90_hz},
                        {"p99", s.pixel_rate_p99_hz},
                        {"max", s.pixel_rate_max_hz}};
  j["hot_pixels"] = {{"count", s.hot_pixels},
                     {"fraction", s.hot_pixel_fraction},
                     {"median_rate_hz", s.hot_pixel_rate_median_hz},
                     {"events", s.hot_pixel_events}};
  j["isolated_fraction"] = s.isolated_fraction;
  j["isolated_rate_hz"] = s.isolated_rate_hz;
  j["background_rate_hz"] = s.background_rate_hz;
  j["background_saturated"] = s.background_saturated;
  j["isolated_on_fraction"] = s.isolated_on_fraction;
  j["intervals"] = {
      {"count", s.intervals},        {"p1_s", s.interval_p1},
      {"p10_s", s.interval_p10},     {"p50_s", s.interval_p50},
      {"p90_s", s.interval_p90},     {"below_100us_fraction", s.interval_below_100us_fraction},
      {"edges_s", s.interval_edges}, {"counts", s.interval_counts}};
  if (c.truth.have)
    j["labels"] = {{"signal", c.truth.counts[0]},
                   {"shot", c.truth.counts[1]},
                   {"leak", c.truth.counts[2]},
                   {"hot_pixel", c.truth.counts[3]},
                   {"hot_pixels", c.truth.hot_pixels}};
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Noise statistics of an event stream: background rate, hot pixels, intervals",
               "esvio_noise_report"};
  std::string events, topic, json_out;
  int width = 0, height = 0;
  eval::EventStatisticsOptions o;
  app.add_option("--events", events,
                 "an event file (Prophesee RAW, AEDAT 4.0, DSEC h5, rpg .txt, a ROS bag with "
                 "--topic) or a dataset directory (both cameras, labels when simulated)")
      ->required();
  app.add_option("--topic", topic, "event topic of a ROS bag");
  app.add_option("--width", width, "sensor width for files that declare none");
  app.add_option("--height", height, "sensor height for files that declare none");
  app.add_option("--support-window", o.support_window,
                 "[s] an event with no 8-neighbour event this long before it is isolated")
      ->capture_default_str();
  app.add_option("--hot-factor", o.hot_factor,
                 "hot: rate >= this x the highest rate of its 8 neighbours")
      ->capture_default_str();
  app.add_option("--json", json_out, "also write the figures (and the interval histogram) here");
  return tools::runCli(app, argc, argv, {.tool = "esvio_noise_report"}, [&] {
    if (const std::string e = o.validate(); !e.empty())
      throw std::invalid_argument(tools::validationErrorAsFlag(e));
    std::vector<CameraReport> cams;
    if (fs::is_directory(events)) {
      const io::DatasetPaths p = io::DatasetPaths::fromDirectory(events);
      const core::RigCalibration rig = io::readRigCalibration(p.calib);
      for (int i = 0; i < 2; ++i)
        cams.push_back(measure(i == 0 ? "left" : "right", i == 0 ? p.events_left : p.events_right,
                               rig.cam[i].model.width(), rig.cam[i].model.height(), "",
                               i == 0 ? p.labels_left : p.labels_right, o));
    } else {
      cams.push_back(measure("events", events, width, height, topic, "", o));
    }
    for (const CameraReport& c : cams) print(c);
    if (!json_out.empty()) {
      nlohmann::json j;
      j["tool"] = "esvio_noise_report";
      j["support_window_s"] = o.support_window;
      j["hot_factor"] = o.hot_factor;
      j["hot_min_rate_hz"] = o.hot_min_rate_hz;
      j["hot_min_events"] = o.hot_min_events;
      for (const CameraReport& c : cams) j["cameras"].push_back(toJson(c));
      const std::string tmp = json_out + ".partial";
      {
        std::ofstream f(tmp);
        if (!f) throw std::runtime_error("--json: cannot write '" + json_out + "'");
        f << j.dump(2) << "\n";
        if (!f) throw std::runtime_error("--json: cannot write '" + json_out + "'");
      }
      fs::rename(tmp, json_out);
    }
    return 0;
  });
}
