#include "estimator/pipeline/odometry.h"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

namespace esvio::pipeline {

std::vector<msckf::FeatureObservation> toObservations(const frontend::TrackedFrame& frame) {
  std::vector<msckf::FeatureObservation> obs;
  obs.reserve(2 * frame.features.size());
  for (const frontend::TrackedFeature& f : frame.features) {
    obs.push_back({f.id, 0, f.uv[0], frame.t});
    if (f.has_right) obs.push_back({f.id, 1, f.uv[1], frame.t});
  }
  return obs;
}

std::vector<msckf::FeatureObservation> toObservations(const io::GtFeatureFrame& frame,
                                                      double t_cam) {
  std::vector<msckf::FeatureObservation> obs;
  obs.reserve(frame.obs.size());
  for (const io::GtFeatureObservation& o : frame.obs) obs.push_back({o.id, o.cam, o.uv, t_cam});
  return obs;
}

namespace {

const PipelineOptions& checked(const PipelineOptions& o) {
  if (const std::string e = o.validate(); !e.empty())
    throw std::invalid_argument("PipelineOptions." + e);
  return o;
}

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

Odometry::Odometry(const core::RigCalibration& rig, const PipelineOptions& options)
    : rig_(rig), opt_(checked(options)) {
  if (opt_.features == FeatureSource::kEvents)
    frontend_ = std::make_unique<frontend::EventFrontend>(rig_, opt_.frontend);
  msckf_ = std::make_unique<msckf::Msckf>(opt_.msckf, rig_);
  for (int i = 0; i < 2; ++i)
    if (opt_.max_events_per_pixel > 0.0)
      stats_.event_cap[i] =
          static_cast<uint64_t>(std::ceil(opt_.max_events_per_pixel * rig_.cam[i].model.width() *
                                          static_cast<double>(rig_.cam[i].model.height())));
}

Odometry::~Odometry() = default;

void Odometry::setGroundTruthInitializer(std::shared_ptr<const GroundTruthInitializer> gt) {
  gt_init_ = std::move(gt);
}

void Odometry::noteTime(double t_imu) {
  if (!stats_.have_data) {
    stats_.have_data = true;
    stats_.t_first = t_imu;
  }
  stats_.t_first = std::min(stats_.t_first, t_imu);
  stats_.t_last = std::max(stats_.t_last, t_imu);
}

void Odometry::feedImu(const core::ImuSample& m) {
  // A driver may repeat a sample, deliver one late or a NaN: each is dropped and counted (the
  // filter would reject it anyway; here the stream's clock is kept sane as well).
  const bool finite = std::isfinite(m.t) && m.w.allFinite() && m.a.allFinite();
  if (!finite || !(m.t > last_imu_t_)) {
    const uint64_t before = stats_.imu_non_finite + stats_.imu_duplicates + stats_.imu_out_of_order;
    if (!finite)
      ++stats_.imu_non_finite;
    else if (m.t == last_imu_t_)
      ++stats_.imu_duplicates;
    else
      ++stats_.imu_out_of_order;
    if (before == 0) stats_.imu_first_fault_t = std::isfinite(m.t) ? m.t : last_imu_t_;
    return;
  }
  last_imu_t_ = m.t;
  msckf_->feedImu(m);
  if (frontend_) frontend_->feedGyro(m.t, m.w);
  ++stats_.imu_samples;
  noteTime(m.t);
  drain(false);
}

void Odometry::runFrontend(const core::EventArray& left, const core::EventArray& right,
                           double t_end, bool count_as_tracking) {
  const Clock::time_point c0 = Clock::now();
  const double surface0 = frontend_->surfaceSeconds();
  std::vector<frontend::TrackedFrame> frames = frontend_->process(left, right, t_end);
  const double dt = seconds(Clock::now() - c0);
  // (a) is the time-surface work, recording and rendering (the front-end times it); (b) the
  // rest of the call, tracking.
  const double da = std::min(dt, frontend_->surfaceSeconds() - surface0);
  stats_.frames_deferred = static_cast<uint64_t>(frontend_->framesDeferred());
  stats_.events_absorbed = static_cast<uint64_t>(frontend_->eventsAbsorbedByDeferral());
  // A call without a frame and not meant to track is time-surface work as a whole (the cut
  // just below a frame time, or event-count mode between frames). A tracking call always makes
  // one (feedEvents checks), but would count.
  const double a = frames.empty() && !count_as_tracking ? dt : da;
  timing_.events_total_s += a;
  pending_events_s_ += a;
  timing_.tracking_total_s += dt - a;
  if (frames.empty()) return;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    timing_.events_ms.push_back(i == 0 ? 1e3 * pending_events_s_ : 0.0);
    timing_.tracking_ms.push_back(1e3 * (dt - da) / static_cast<double>(frames.size()));
  }
  pending_events_s_ = 0.0;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    next_events_ms_ = timing_.events_ms[timing_.events_ms.size() - frames.size() + i];
    next_tracking_ms_ = timing_.tracking_ms[timing_.tracking_ms.size() - frames.size() + i];
    feedTrackedFrame(frames[i]);
  }
}

void Odometry::feedEvents(const core::EventArray& left, const core::EventArray& right,
                          double t_end) {
  if (!frontend_)
    throw std::logic_error("Odometry::feedEvents: the feature source is not 'events'");
  if (!(t_end >= last_t_end_))
    throw std::invalid_argument("Odometry::feedEvents: t_end " + std::to_string(t_end) +
                                " is before the previous call's " + std::to_string(last_t_end_));
  const core::EventArray* ev[2] = {&left, &right};
  for (int i = 0; i < 2; ++i) {
    const auto& t = ev[i]->t;
    if (t.empty()) continue;
    if (t.front() < last_event_t_[i] || !std::is_sorted(t.begin(), t.end()))
      throw std::invalid_argument(std::string("Odometry::feedEvents: ") +
                                  (i == 0 ? "left" : "right") + " events out of time order");
    last_event_t_[i] = t.back();
    stats_.events[i] += t.size();
    noteTime(t.front() + rig_.timeshift_cam_imu);
    noteTime(t.back() + rig_.timeshift_cam_imu);
  }
  last_t_end_ = t_end;

  if (opt_.frontend.mode != frontend::FrameMode::kFixedRate) {
    runFrontend(left, right, t_end, false);
    return;
  }
  // EventFrontend's frame clock (frontend/frame_clock.h), started with the whole batch: the first
  // frame one period after its first event, then t_first + k * period. Each batch is cut at the
  // frame times: the events up to a frame time go in with t_end just below it (no frame: pure
  // time-surface work), then an empty call at the frame time renders and tracks, and the clock
  // moves on. The frames are identical to one call with the whole batch: in both cases the
  // surface holds exactly the events with t <= frame time when the frame is rendered.
  frontend_->startFrameClock(left, right);
  const frontend::FrameClock& clock = frontend_->frameClock();
  // The events wait in buf_ until their frame time (the cap and the dark check need a whole
  // interval); see the top of odometry.h for why the frames do not change.
  static const core::EventArray kNone;
  buf_[0].append(left);
  buf_[1].append(right);
  std::size_t b[2] = {0, 0};
  core::EventArray frame_ev[2];
  while (clock.started()) {
    const double tf = clock.next();
    if (tf > t_end) break;
    std::size_t e[2];
    for (int i = 0; i < 2; ++i)
      e[i] = std::upper_bound(buf_[i].t.begin() + b[i], buf_[i].t.end(), tf) - buf_[i].t.begin();
    frameEvents(tf, b, e, frame_ev);
    runFrontend(frame_ev[0], frame_ev[1],
                std::nextafter(tf, -std::numeric_limits<double>::infinity()), false);
    runFrontend(kNone, kNone, tf, true);
    if (clock.next() == tf)
      throw std::logic_error("Odometry: the front-end made no frame at its own frame time");
    b[0] = e[0];
    b[1] = e[1];
  }
  for (int i = 0; i < 2; ++i) {
    core::EventArray& a = buf_[i];
    a.t.erase(a.t.begin(), a.t.begin() + b[i]);
    a.x.erase(a.x.begin(), a.x.begin() + b[i]);
    a.y.erase(a.y.begin(), a.y.begin() + b[i]);
    a.p.erase(a.p.begin(), a.p.begin() + b[i]);
  }
}

void Odometry::frameEvents(double tf, const std::size_t b[2], const std::size_t e[2],
                           core::EventArray out[2]) {
  const double t_imu = tf + rig_.timeshift_cam_imu;
  const double period = 1.0 / opt_.frontend.frame_rate;
  std::size_t n[2];
  for (int i = 0; i < 2; ++i) n[i] = e[i] - b[i];
  for (int i = 0; i < 2; ++i) {
    OdometryStats& s = stats_;
    s.events_max_per_frame[i] = std::max<uint64_t>(s.events_max_per_frame[i], n[i]);
    // Dark: next to nothing while the other camera sees plenty (a covered lens, a dropped
    // cable). Both cameras quiet is a still or dark scene, not a camera fault.
    const std::size_t other = n[1 - i];
    const double pixels = static_cast<double>(rig_.cam[1 - i].model.width()) *
                          static_cast<double>(rig_.cam[1 - i].model.height());
    const bool dark =
        opt_.dark_camera_ratio > 0.0 && static_cast<double>(other) >= 0.01 * pixels &&
        static_cast<double>(n[i]) < opt_.dark_camera_ratio * static_cast<double>(other);
    if (dark) {
      if (s.dark_frames[i] == 0) s.dark_first_t[i] = t_imu;
      ++s.dark_frames[i];
      if (!dark_[i]) {
        ++s.dark_stretches[i];
        dark_since_[i] = tf - period;
      }
      s.dark_longest_s[i] = std::max(s.dark_longest_s[i], tf - dark_since_[i]);
    }
    dark_[i] = dark;

    const core::EventArray& a = buf_[i];
    const uint64_t cap = s.event_cap[i];
    out[i].clear();
    if (cap == 0 || n[i] <= cap) {
      out[i].t.assign(a.t.begin() + b[i], a.t.begin() + e[i]);
      out[i].x.assign(a.x.begin() + b[i], a.x.begin() + e[i]);
      out[i].y.assign(a.y.begin() + b[i], a.y.begin() + e[i]);
      out[i].p.assign(a.p.begin() + b[i], a.p.begin() + e[i]);
      continue;
    }
    // Evenly spaced by index: event k of the interval is kept when floor((k + 1) cap / n) steps
    // up, i.e. the last of every n / cap: exactly cap events, the latest one among them, spread
    // over the interval as the input was (a burst keeps its share, not more), no random numbers.
    if (s.frames_capped[i] == 0) s.capped_first_t[i] = t_imu;
    ++s.frames_capped[i];
    s.events_dropped[i] += n[i] - cap;
    out[i].reserve(cap);
    for (uint64_t k = 0; k < n[i]; ++k)
      if ((k + 1) * cap / n[i] != k * cap / n[i]) out[i].push_back(a[b[i] + k]);
  }
}

void Odometry::feedTrackedFrame(const frontend::TrackedFrame& frame) {
  enqueue(frame.t, toObservations(frame));
}

void Odometry::feedFeatureFrame(double t_cam, std::vector<msckf::FeatureObservation> obs) {
  for (auto& o : obs) o.t = t_cam;
  enqueue(t_cam, std::move(obs));
}

void Odometry::enqueue(double t_cam, std::vector<msckf::FeatureObservation> obs) {
  if (!std::isfinite(t_cam) || !(t_cam > last_frame_t_))
    throw std::invalid_argument("frame at t " + std::to_string(t_cam) +
                                " is not after the previous frame (" +
                                std::to_string(last_frame_t_) + ")");
  last_frame_t_ = t_cam;
  ++stats_.frames;
  noteTime(t_cam + rig_.timeshift_cam_imu);
  if (observer_) observer_(t_cam, obs);
  timing_.frames.push_back({t_cam + rig_.timeshift_cam_imu, next_events_ms_, next_tracking_ms_});
  next_events_ms_ = next_tracking_ms_ = 0.0;
  queue_.push_back({t_cam, std::move(obs), timing_.frames.size() - 1});
  drain(false);
}

void Odometry::drain(bool all) {
  while (!queue_.empty() &&
         (all || last_imu_t_ >= queue_.front().t_cam + rig_.timeshift_cam_imu + opt_.imu_margin)) {
    toFilter(queue_.front());
    queue_.pop_front();
  }
}

void Odometry::finish() {
  // The events after the last frame time (no frame of theirs can come any more) go into the
  // surfaces, as they would have without the wait.
  if (frontend_ && (!buf_[0].empty() || !buf_[1].empty())) {
    runFrontend(buf_[0], buf_[1], last_t_end_, false);
    buf_[0].clear();
    buf_[1].clear();
  }
  drain(true);
}

void Odometry::toFilter(PendingFrame& f) {
  const double t_imu = f.t_cam + rig_.timeshift_cam_imu;
  if (!msckf_->initialized() && opt_.init == InitMode::kGroundTruth) {
    if (!gt_init_)
      throw std::logic_error("Odometry: init 'groundtruth' needs setGroundTruthInitializer()");
    msckf::ImuState x;
    msckf::Mat15 P0;
    // Inside an IMU gap there is nothing to propagate from: starting there would only reset
    // again at once, once per frame of the gap.
    if (msckf_->imuGapAt(t_imu) > opt_.msckf.propagator.max_gap ||
        !gt_init_->stateAt(t_imu, &x, &P0)) {
      ++stats_.frames_before_init;
      return;
    }
    msckf_->initialize(x, P0);
  }
  ++stats_.frames_to_filter;
  stats_.observations += f.obs.size();
  {
    bool seen[2] = {false, false};
    for (const msckf::FeatureObservation& o : f.obs)
      if (o.cam == 0 || o.cam == 1) seen[o.cam] = true;
    if (!seen[0] && !seen[1]) ++stats_.frames_no_features;
    for (int i = 0; i < 2; ++i)
      if (seen[i] && !seen[1 - i]) ++stats_.frames_one_camera[i];
  }
  const Clock::time_point c0 = Clock::now();
  const bool ok = msckf_->feedFrame(f.t_cam, f.obs);
  const double dt = seconds(Clock::now() - c0);
  const msckf::MapPointSystem* maps = msckf_->mapPoints();
  const double dv = maps && ok ? std::min(dt, maps->lastVoxelSeconds()) : 0.0;
  timing_.filter_ms.push_back(1e3 * (dt - dv));
  timing_.filter_total_s += dt - dv;
  timing_.voxel_ms.push_back(1e3 * dv);
  timing_.voxel_total_s += dv;
  ModuleTiming::Frame& row = timing_.frames[f.row];
  row.filter_ms = 1e3 * (dt - dv);
  row.voxel_ms = 1e3 * dv;
  if (!stats_.initialized && msckf_->initialized()) {
    stats_.initialized = true;
    stats_.t_init = msckf_->state().imu.t;
    stats_.imu_at_init = msckf_->state().imu;
  }
  if (!ok) {
    if (!msckf_->initialized()) ++stats_.frames_before_init;
    return;
  }
  ++stats_.frames_filtered;
  // The front-end's gyro prediction subtracts the filter's current bias estimate.
  if (frontend_) frontend_->setGyroBias(msckf_->state().imu.bg);
  const double t = msckf_->state().imu.t;
  // Strictly increasing stamps (TUM readers require it); thinned to output_rate.
  const bool due = opt_.output_rate <= 0.0 || t - last_out_t_ >= 1.0 / opt_.output_rate - 1e-9;
  if (t > last_out_t_ && due) {
    traj_.push_back({t, msckf_->pose()});
    last_out_t_ = t;
    row.pose = true;
  }
}

namespace {

std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
std::string format(const char* fmt, ...) {
  char buf[512];
  va_list ap;
  va_start(ap, fmt);
  std::vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  return buf;
}

unsigned long long ull(uint64_t v) { return static_cast<unsigned long long>(v); }

}  // namespace

std::vector<std::string> Odometry::faultWarnings() const {
  const OdometryStats& s = stats_;
  const msckf::MsckfStats& f = msckf_->stats();
  std::vector<std::string> w;
  if (const uint64_t n = s.imu_duplicates + s.imu_out_of_order + s.imu_non_finite; n > 0)
    w.push_back(
        format("IMU stream: %llu sample(s) dropped (%llu repeating the previous time, %llu "
               "before it, %llu not finite), the first at t = %.3f s",
               ull(n), ull(s.imu_duplicates), ull(s.imu_out_of_order), ull(s.imu_non_finite),
               s.imu_first_fault_t));
  const char* name[2] = {"left", "right"};
  for (int i = 0; i < 2; ++i) {
    if (s.frames_capped[i] > 0)
      w.push_back(
          format("%s camera: more than %llu events (max_events_per_pixel %g) in %llu frame "
                 "interval(s) from t = %.3f s, at most %llu: %llu events dropped, evenly "
                 "spaced",
                 name[i], ull(s.event_cap[i]), opt_.max_events_per_pixel, ull(s.frames_capped[i]),
                 s.capped_first_t[i], ull(s.events_max_per_frame[i]), ull(s.events_dropped[i])));
    if (s.dark_frames[i] > 0)
      w.push_back(format(
          "%s camera: dark (under %g x the %s camera's events) in %llu frame interval(s), %llu "
          "stretch(es) from t = %.3f s, the longest %.2f s: %s",
          name[i], opt_.dark_camera_ratio, name[1 - i], ull(s.dark_frames[i]),
          ull(s.dark_stretches[i]), s.dark_first_t[i], s.dark_longest_s[i],
          i == 1 ? "the left camera tracked alone there"
                 : "no tracks there (the tracker follows the left camera), the filter ran on the "
                   "IMU alone"));
  }
  if (s.frames_deferred > 0)
    w.push_back(
        format("event-count frames: %llu frame(s) due less than 1 / max_frame_rate "
               "(%g Hz) after the previous one were held back, absorbing %llu left "
               "events beyond events_per_frame (a burst)",
               ull(s.frames_deferred), opt_.frontend.max_frame_rate, ull(s.events_absorbed)));
  // IMU-only stretches of a fraction of a second happen (a start before the surfaces fill, a
  // frame of a still scene): the line is for real blind spells.
  if (f.imu_only_max_s > 0.25)
    w.push_back(
        format("%llu frame(s) without any feature observation after initialisation: the "
               "filter ran on the IMU alone, at most %.2f s at a time (bound "
               "msckf.faults.max_featureless_time %.2f s, %llu reset(s) for it)",
               ull(f.frames_imu_only), f.imu_only_max_s, opt_.msckf.faults.max_featureless_time,
               ull(f.featureless)));
  return w;
}

}  // namespace esvio::pipeline
