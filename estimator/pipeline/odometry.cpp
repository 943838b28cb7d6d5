#include "estimator/pipeline/odometry.h"

#include <algorithm>
#include <cmath>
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

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  const std::size_t n = v.size(), h = n / 2;
  std::nth_element(v.begin(), v.begin() + h, v.end());
  if (n % 2 == 1) return v[h];
  const double hi = v[h];
  const double lo = *std::max_element(v.begin(), v.begin() + h);
  return 0.5 * (lo + hi);
}

namespace {

const PipelineOptions& checked(const PipelineOptions& o) {
  if (const std::string e = o.validate(); !e.empty())
    throw std::invalid_argument("PipelineOptions." + e);
  return o;
}

// Events [b, e) of a, copied only when that is not all of a.
class Slice {
 public:
  Slice(const core::EventArray& a, std::size_t b, std::size_t e) : ref_(&a) {
    if (b == 0 && e == a.size()) return;
    copy_.t.assign(a.t.begin() + b, a.t.begin() + e);
    copy_.x.assign(a.x.begin() + b, a.x.begin() + e);
    copy_.y.assign(a.y.begin() + b, a.y.begin() + e);
    copy_.p.assign(a.p.begin() + b, a.p.begin() + e);
    ref_ = &copy_;
  }
  const core::EventArray& get() const { return *ref_; }

 private:
  const core::EventArray* ref_;
  core::EventArray copy_;
};

double seconds(std::chrono::steady_clock::duration d) {
  return std::chrono::duration<double>(d).count();
}

}  // namespace

Odometry::Odometry(const core::RigCalibration& rig, const PipelineOptions& options)
    : rig_(rig), opt_(checked(options)) {
  if (opt_.features == FeatureSource::kEvents)
    frontend_ = std::make_unique<frontend::EventFrontend>(rig_, opt_.frontend);
  msckf_ = std::make_unique<msckf::Msckf>(opt_.msckf, rig_);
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
  if (!(m.t > last_imu_t_))
    throw std::invalid_argument("IMU sample at t " + std::to_string(m.t) +
                                " is not after the previous one (" + std::to_string(last_imu_t_) +
                                ")");
  last_imu_t_ = m.t;
  msckf_->feedImu(m);  // non-finite samples are rejected and counted by the filter
  if (frontend_) frontend_->feedGyro(m.t, m.w);
  ++stats_.imu_samples;
  noteTime(m.t);
  drain(false);
}

void Odometry::runFrontend(const core::EventArray& left, const core::EventArray& right,
                           double t_end, bool count_as_tracking) {
  const Clock::time_point c0 = Clock::now();
  std::vector<frontend::TrackedFrame> frames = frontend_->process(left, right, t_end);
  const double dt = seconds(Clock::now() - c0);
  if (frames.empty()) {
    // A tracking call without a frame (only if the frame clock mirror were off) still counts.
    if (count_as_tracking) {
      timing_.tracking_total_s += dt;
    } else {
      timing_.events_total_s += dt;
      pending_events_s_ += dt;
    }
    return;
  }
  timing_.tracking_total_s += dt;
  for (std::size_t i = 0; i < frames.size(); ++i) {
    timing_.events_ms.push_back(i == 0 ? 1e3 * pending_events_s_ : 0.0);
    timing_.tracking_ms.push_back(1e3 * dt / static_cast<double>(frames.size()));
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
  // Mirror of EventFrontend's frame clock: the first frame one period after the first event of
  // the first non-empty batch, then t_first + k * period (computed the same way, so the times
  // agree to the bit). Each batch is cut at the frame times: the events up to a frame time go in
  // with t_end just below it (no frame: pure time-surface work), then an empty call at the frame
  // time renders and tracks. The frames are identical to one call with the whole batch: in both
  // cases the surface holds exactly the events with t <= frame time when the frame is rendered.
  const double period = 1.0 / opt_.frontend.frame_rate;
  if (!fe_started_) {
    double t0 = std::numeric_limits<double>::infinity();
    if (!left.empty()) t0 = std::min(t0, left.t.front());
    if (!right.empty()) t0 = std::min(t0, right.t.front());
    if (std::isfinite(t0)) {
      fe_started_ = true;
      fe_t_first_ = t0;
      fe_index_ = 1;
    }
  }
  static const core::EventArray kNone;
  std::size_t b[2] = {0, 0};
  while (fe_started_) {
    const double tf = fe_t_first_ + static_cast<double>(fe_index_) * period;
    if (tf > t_end) break;
    std::size_t e[2];
    for (int i = 0; i < 2; ++i)
      e[i] = std::upper_bound(ev[i]->t.begin() + b[i], ev[i]->t.end(), tf) - ev[i]->t.begin();
    const Slice l(left, b[0], e[0]), r(right, b[1], e[1]);
    runFrontend(l.get(), r.get(), std::nextafter(tf, -std::numeric_limits<double>::infinity()),
                false);
    runFrontend(kNone, kNone, tf, true);
    b[0] = e[0];
    b[1] = e[1];
    ++fe_index_;
  }
  const Slice l(left, b[0], left.size()), r(right, b[1], right.size());
  runFrontend(l.get(), r.get(), t_end, false);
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

void Odometry::finish() { drain(true); }

void Odometry::toFilter(PendingFrame& f) {
  const double t_imu = f.t_cam + rig_.timeshift_cam_imu;
  if (!msckf_->initialized() && opt_.init == InitMode::kGroundTruth) {
    if (!gt_init_)
      throw std::logic_error("Odometry: init 'groundtruth' needs setGroundTruthInitializer()");
    msckf::ImuState x;
    msckf::Mat15 P0;
    if (!gt_init_->stateAt(t_imu, &x, &P0)) {
      ++stats_.frames_before_init;
      return;
    }
    msckf_->initialize(x, P0);
  }
  ++stats_.frames_to_filter;
  stats_.observations += f.obs.size();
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

}  // namespace esvio::pipeline
