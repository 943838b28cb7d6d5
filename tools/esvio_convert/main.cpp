// esvio_convert: a real recording (two event files, an IMU stream, an optional ground truth and
// a calibration) -> the dataset directory esvio_run reads (converter.h, README.md here).
#include <CLI/CLI.hpp>

#include <cstdio>
#include <optional>
#include <string>

#include "tools/common/cli.h"
#include "tools/common/progress_line.h"
#include "tools/esvio_convert/converter.h"

using namespace esvio;

namespace {

constexpr const char* kFooter = R"(
Event files (--left, --right; the format is told by the content, rpg text by '.txt'):
  Prophesee RAW EVT 2.0 / EVT 3.0 ('%' header), AEDAT 4.0 (its first event stream), DSEC-layout
  h5 (/events/{t,x,y,p}; VECtor's *_event.hdf5 are this layout), rpg text 't x y p' (.txt,
  optional 'width height' first line), a ROS1 bag (see below).
  The same file may be given as left and right when there is no stereo pair.
IMU (--imu): imu.csv of the dataset contract (t,wx,wy,wz,ax,ay,az; s, rad/s, m/s^2) or an AEDAT 4.0
  file's IMU stream (converted to rad/s and m/s^2, chip axes). Without --imu no imu.csv is written
  and esvio_run will refuse the dataset.
Ground truth (--groundtruth): TUM 't tx ty tz qx qy qz qw' (T_ItoG) or ESIM CSV (ns, .csv).
Calibration (--calib): Kalibr camchain, a ROS camera_info pair (<name>_left.yaml/_right.yaml),
  a ze rig; written as calib.yaml (Kalibr). Every event must lie inside its camera's resolution.
Clock: one origin (default: the earliest event / IMU stamp, floored to the microsecond) is
  subtracted from every stream; meta.yaml records it and each stream's first / last stamp before
  and after. All inputs must share one clock.
ROS1 bags (--bag, or a bag as any of the files above): events from dvs_msgs/EventArray or
  prophesee_event_msgs/EventArray topics, IMU from sensor_msgs/Imu, ground truth from
  geometry_msgs/PoseStamped; each stream's topic is named (--left-topic ...). A bag given without
  a topic is refused with the list of its topics of that type. Example (rpg stereo / ESVO):
    esvio_convert --bag rpg_reader.bag --left-topic /davis/left/events --right-topic
      /davis/right/events --imu-topic /davis/left/imu --calib camchain.yaml --out DIR
Not supported: VECtor's imu.txt (use its IMU bag), EVT 2.1.
Output: written to OUT.partial and renamed to OUT when complete; an existing OUT is refused
  unless --overwrite.
)";

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Convert a real event-camera recording into the dataset directory esvio_run reads",
               "esvio_convert"};
  tools::convert::ConvertOptions opt;
  std::string compression = "blosc";
  std::optional<double> time_origin;
  bool quiet = false;
  std::string bag;
  app.add_option("--left", opt.left, "left camera's event file");
  app.add_option("--right", opt.right, "right camera's event file (may be the left one)");
  app.add_option("--bag", bag,
                 "a ROS1 bag holding the streams: --left, --right and --imu default to it, and "
                 "--groundtruth too when --groundtruth-topic is given");
  app.add_option("--left-topic", opt.left_topic,
                 "left events' topic in a bag (dvs_msgs/EventArray or "
                 "prophesee_event_msgs/EventArray)");
  app.add_option("--right-topic", opt.right_topic, "right events' topic in a bag");
  app.add_option("--imu-topic", opt.imu_topic, "sensor_msgs/Imu topic in a bag");
  app.add_option("--groundtruth-topic", opt.groundtruth_topic,
                 "geometry_msgs/PoseStamped topic in a bag (taken as T_ItoG, as recorded)");
  app.add_option("--imu", opt.imu, "imu.csv or an AEDAT 4.0 file with an IMU stream");
  app.add_option("--groundtruth", opt.groundtruth, "TUM (T_ItoG) or ESIM CSV ground truth");
  app.add_option("--calib", opt.calib,
                 "calibration: Kalibr camchain, ROS camera_info pair (either file), ze rig")
      ->required();
  app.add_option("--out", opt.out, "dataset directory to create")->required();
  app.add_flag("--overwrite", opt.overwrite, "replace an existing --out directory");
  app.add_option("--time-origin", time_origin,
                 "seconds subtracted from every stamp (rounded to the microsecond); default: the "
                 "earliest event / IMU stamp");
  app.add_option("--max-events", opt.max_events,
                 "convert only the first N events of each camera (0: all)")
      ->capture_default_str();
  app.add_option("--batch", opt.batch_events, "events read and written at a time")
      ->capture_default_str();
  app.add_option("--compression", compression, "h5 compression: none, gzip, blosc")
      ->capture_default_str();
  app.add_flag("--quiet", quiet, "no progress line");
  app.footer(kFooter);
  return tools::runCli(app, argc, argv, {.tool = "esvio_convert"}, [&] {
    tools::ProgressLine line;
    opt.time_origin = time_origin;
    if (!bag.empty()) {
      if (opt.left.empty()) opt.left = bag;
      if (opt.right.empty()) opt.right = bag;
      if (opt.imu.empty()) opt.imu = bag;
      if (opt.groundtruth.empty() && !opt.groundtruth_topic.empty()) opt.groundtruth = bag;
    }
    opt.compression = io::parseH5Compression(compression, "--compression");
    if (const std::string e = opt.validate(); !e.empty())
      throw std::invalid_argument(tools::validationErrorAsFlag(e, {{"batch_events", "batch"}}));
    // One line, redrawn at most twice a second: the stage, its count, and the events of both
    // cameras so far per wall second.
    std::size_t left_events = 0, right_events = 0;
    std::string stage_now;
    std::size_t done_now = 0;
    auto draw = [&](bool force) {
      if (quiet) return;
      const std::optional<double> wall = line.due(force);
      if (!wall) return;
      const double ev = static_cast<double>(left_events + right_events);
      line.draw("%-11s %10zu | %8.3f M events in %6.1f s | %7.2f M events/s ", stage_now.c_str(),
                done_now, ev / 1e6, *wall, *wall > 0 ? ev / *wall / 1e6 : 0.0);
    };
    const auto res =
        tools::convert::convertRecording(opt, [&](const std::string& stage, std::size_t done) {
          if (stage == "left") left_events = done;
          if (stage == "right") right_events = done;
          stage_now = stage;
          done_now = done;
          draw(false);
        });
    draw(true);
    if (!quiet) line.finish();
    const double wall = line.elapsed();
    const double events = static_cast<double>(res.cam[0].count + res.cam[1].count);
    std::printf("wrote %s in %.3f s (%.2f M events/s); time origin %.6f s subtracted\n",
                opt.out.c_str(), wall, wall > 0 ? events / wall / 1e6 : 0.0,
                static_cast<double>(res.origin_us) / 1e6);
    for (int i = 0; i < 2; ++i) {
      const auto& s = res.cam[i];
      std::printf("  %-5s %10zu events  %-18s [%.6f, %.6f] s%s\n", i == 0 ? "left" : "right",
                  s.count, s.format.c_str(), s.first, s.last,
                  s.truncated ? "  (cut by --max-events)" : "");
    }
    if (res.have_imu)
      std::printf("  imu   %10zu samples %-18s [%.6f, %.6f] s\n", res.imu.count,
                  res.imu.format.c_str(), res.imu.first, res.imu.last);
    else
      std::printf("  imu   none: no imu.csv written (esvio_run needs one)\n");
    if (res.have_groundtruth)
      std::printf("  gt    %10zu poses   %-18s [%.6f, %.6f] s\n", res.groundtruth.count,
                  res.groundtruth.format.c_str(), res.groundtruth.first, res.groundtruth.last);
    return 0;
  });
}
