#include "estimator/frontend/stereo_tracker.h"

#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <future>
#include <latch>
#include <limits>
#include <stdexcept>

#include "estimator/core/order_statistics.h"

namespace esvio::frontend {

namespace {
core::Mat3 skew(const core::Vec3& v) {
  core::Mat3 S;
  S << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return S;
}
core::Vec2 toVec(const cv::Point2f& p) { return core::Vec2(p.x, p.y); }
cv::Point2f toPoint(const core::Vec2& v) {
  return cv::Point2f(static_cast<float>(v.x()), static_cast<float>(v.y()));
}
double dist(const cv::Point2f& a, const cv::Point2f& b) { return std::hypot(a.x - b.x, a.y - b.y); }

/// ratio x the median of err over the entries with ok[k]; +inf when ratio is 0 (check off) or
/// no entry is ok.
float errorLimit(const std::vector<float>& err, const std::vector<uint8_t>& ok, double ratio) {
  if (ratio <= 0.0) return std::numeric_limits<float>::infinity();
  std::vector<float> v;
  v.reserve(err.size());
  for (size_t k = 0; k < err.size(); ++k)
    if (ok[k]) v.push_back(err[k]);
  if (v.empty()) return std::numeric_limits<float>::infinity();
  return static_cast<float>(ratio * core::quantileUpper(std::move(v), 0.5));  // upper median
}

/// Pyramidal KLT from `from` to `to` and back, per point k: the forward track p0[k] -> p1[k]
/// (starting at the guess in p1[k]), then the backward track p1[k] -> back[k] (starting at
/// p0[k]). A good track comes back to where it started: |back[k] - p0[k]| is the forward-backward
/// error (Kalal et al. 2010) the callers threshold.
struct FbFlow {
  std::vector<uint8_t> status, back_status;  ///< KLT found the point: forward / backward
  std::vector<float> err;                    ///< forward KLT error (mean abs. patch difference)
  std::vector<cv::Point2f> back;
  void resize(size_t n) {
    status.resize(n);
    back_status.resize(n);
    err.resize(n);
    back.resize(n);
  }
};
/// The forward-backward KLT of points [begin, end) of p0, guesses and results in (*p1), into
/// fb's entries [begin, end) (fb sized for all points). OpenCV tracks each point of a call on
/// its own (no shared state between points), so any split of the points into ranges gives the
/// same results as one call: what lets two threads share a batch.
void forwardBackwardKlt(const std::vector<cv::Mat>& from, const std::vector<cv::Mat>& to,
                        const std::vector<cv::Point2f>& p0, std::vector<cv::Point2f>* p1,
                        FbFlow* fb, size_t begin, size_t end, const cv::Size& win,
                        const StereoTrackerOptions& opt) {
  if (begin >= end) return;
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt.klt_iterations,
                              opt.klt_epsilon);
  const std::vector<cv::Point2f> q0(p0.begin() + begin, p0.begin() + end);
  std::vector<cv::Point2f> q1(p1->begin() + begin, p1->begin() + end), back = q0;
  std::vector<uint8_t> status, back_status;
  std::vector<float> err, back_err;
  cv::calcOpticalFlowPyrLK(from, to, q0, q1, status, err, win, opt.klt_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  cv::calcOpticalFlowPyrLK(to, from, q1, back, back_status, back_err, win, opt.klt_levels, crit,
                           cv::OPTFLOW_USE_INITIAL_FLOW);
  std::copy(q1.begin(), q1.end(), p1->begin() + begin);
  std::copy(status.begin(), status.end(), fb->status.begin() + begin);
  std::copy(err.begin(), err.end(), fb->err.begin() + begin);
  std::copy(back.begin(), back.end(), fb->back.begin() + begin);
  std::copy(back_status.begin(), back_status.end(), fb->back_status.begin() + begin);
}

/// Ranges of [0, n) handed out a chunk at a time to whichever thread asks (an atomic counter),
/// so that the two threads of track() share a KLT batch without a fixed split, whatever each
/// did before it joined. Chunks write disjoint entries; the results do not depend on who ran
/// which chunk.
class ChunkQueue {
 public:
  ChunkQueue(size_t n, size_t chunk) : n_(n), chunk_(chunk) {}
  template <class F>
  void work(const F& fn) {
    for (size_t b; (b = next_.fetch_add(chunk_)) < n_;) fn(b, std::min(n_, b + chunk_));
  }

 private:
  const size_t n_, chunk_;
  std::atomic<size_t> next_{0};
};
/// Points per chunk: one KLT there and back is ~15 us at VGA, so a chunk is ~0.2 ms of work,
/// against a few microseconds of call overhead.
constexpr size_t kKltChunk = 16;
}  // namespace

struct StereoTracker::KltBatch {
  std::vector<cv::Point2f> p0, p1;  ///< previous position; guess, then the tracked position
  FbFlow fb;
};

struct StereoTracker::StereoBatch {
  std::vector<cv::Point2f> pl, pr;  ///< left point; right guess, then the right match
  std::vector<core::Vec2> xl;       ///< left point normalised
  std::vector<uint8_t> valid;       ///< the left point could be normalised
  FbFlow fb;
  void append(StereoBatch&& o) {
    auto cat = [](auto& a, auto& b) { a.insert(a.end(), b.begin(), b.end()); };
    cat(pl, o.pl);
    cat(pr, o.pr);
    cat(xl, o.xl);
    cat(valid, o.valid);
    cat(fb.status, o.fb.status);
    cat(fb.back_status, o.fb.back_status);
    cat(fb.err, o.fb.err);
    cat(fb.back, o.fb.back);
  }
};

std::string StereoTrackerOptions::validate() const {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  // Upper bounds: far beyond any useful setting, low enough that OpenCV neither allocates
  // gigabytes (a KLT window of 100001 px asks for 40 GB) nor runs for hours.
  auto oddIn = [](int v, int lo, int hi) { return v >= lo && v <= hi && v % 2 == 1; };
  const std::string got = ", got ";
  if (smoothing_kernel != 0 && !oddIn(smoothing_kernel, 1, 31))
    return "smoothing_kernel: must be 0 or an odd size in 1..31" + got +
           std::to_string(smoothing_kernel);
  if (max_features < 1 || max_features > 10000)
    return "max_features: must be in 1..10000" + got + std::to_string(max_features);
  if (!(positive(min_distance) && min_distance <= 10000.0))
    return "min_distance: must be in (0, 10000] px";
  if (!(quality_level > 0.0 && quality_level < 1.0)) return "quality_level: must be in (0, 1)";
  if (!oddIn(block_size, 3, 31))
    return "block_size: must be an odd size in 3..31" + got + std::to_string(block_size);
  if (border < 0 || border > 10000) return "border: must be in 0..10000 px";
  if (!(duplicate_distance >= 0.0 && duplicate_distance <= 1000.0))
    return "duplicate_distance: must be in [0, 1000] px";
  if (!oddIn(klt_window, 5, 101))
    return "klt_window: must be an odd size in 5..101 px" + got + std::to_string(klt_window);
  if (klt_levels < 0 || klt_levels > 8) return "klt_levels: must be in 0..8";
  if (klt_iterations < 1 || klt_iterations > 1000)
    return "klt_iterations: must be in 1..1000" + got + std::to_string(klt_iterations);
  if (!positive(klt_epsilon)) return "klt_epsilon: must be positive";
  if (!positive(fb_threshold)) return "fb_threshold: must be positive";
  if (!(std::isfinite(anchor_error_ratio) && anchor_error_ratio >= 0.0))
    return "anchor_error_ratio: must be >= 0 (0 = no residual gate)";
  if (!(std::isfinite(anchor_refine_radius) && anchor_refine_radius >= 0.0 &&
        anchor_refine_radius <= 100.0))
    return "anchor_refine_radius: must be in [0, 100] px (0 = off)";
  if (!(std::isfinite(klt_error_ratio) && (klt_error_ratio == 0.0 || klt_error_ratio >= 1.0)))
    return "klt_error_ratio: must be 0 (off) or >= 1";
  if (!(std::isfinite(stereo_error_ratio) &&
        (stereo_error_ratio == 0.0 || stereo_error_ratio >= 1.0)))
    return "stereo_error_ratio: must be 0 (off) or >= 1";
  if (!positive(ransac_threshold)) return "ransac_threshold: must be positive";
  if (!(ransac_confidence > 0.0 && ransac_confidence < 1.0))
    return "ransac_confidence: must be in (0, 1)";
  if (!positive(stereo_fb_threshold)) return "stereo_fb_threshold: must be positive";
  if (!positive(stereo_epipolar_threshold)) return "stereo_epipolar_threshold: must be positive";
  if (!(stereo_min_depth >= 0.0)) return "stereo_min_depth: must be >= 0";
  if (!(stereo_max_depth > stereo_min_depth && std::isfinite(stereo_max_depth)))
    return "stereo_max_depth: must be finite and exceed stereo_min_depth";
  if (!positive(stereo_init_depth)) return "stereo_init_depth: must be positive";
  if (!(std::isfinite(stereo_depth_change) && stereo_depth_change >= 0.0))
    return "stereo_depth_change: must be >= 0 (0 = off)";
  return "";
}

StereoTrackerOptions StereoTrackerOptions::forImageWidth(int width) {
  StereoTrackerOptions o;
  const double s = std::max(width, 1) / 640.0;
  o.min_distance = std::max(6.0, o.min_distance * s);
  const int win = static_cast<int>(std::lround(o.klt_window * s)) | 1;
  o.klt_window = std::clamp(win, 15, 101);  // within validate()'s range for any sensor
  // Two levels above the base up to VGA: with the gyro's rotation prediction (and the stereo
  // depth guess) the KLT starts within a few pixels, and a third level (80x60 at VGA, where a
  // 21 px window covers a quarter of the image) did not make tracks longer or better (office s2
  // track report, the choice: temporal mean 1.353 -> 1.241 px) for a third more KLT work. End
  // to end on events (10-15 s, 3 -> 2 levels) it is a wash: auto init office s4/s5/s6
  // 0.379/0.396/0.265 -> 0.364/0.345/0.246 %, street 0.119/0.119/0.183 -> 0.112/0.175/0.136 %;
  // ground-truth init office 0.367/0.232/0.117 -> 0.321/0.324/0.126 %, street
  // 0.068/0.080/0.066 -> 0.069/0.046/0.107 %. Wider sensors see the same motion as
  // proportionally more pixels: one more level from 960 px.
  o.klt_levels = width >= 960 ? 3 : 2;
  o.max_features = std::clamp(static_cast<int>(std::lround(o.max_features * s)), 60, 10000);
  return o;
}

StereoTracker::StereoTracker(const core::RigCalibration& rig, const StereoTrackerOptions& options)
    : opt_(options), rig_(rig) {
  if (const std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("StereoTrackerOptions." + e);
  for (int i = 0; i < 2; ++i) {
    const std::string e = rig.cam[i].model.validate();
    if (!e.empty()) throw std::invalid_argument("StereoTracker: cam" + std::to_string(i) + "." + e);
    geom_[i] = opt_.undistort ? ImageGeometry(rig.cam[i].model, rig.cam[i].model.intrinsics())
                              : ImageGeometry(rig.cam[i].model);
  }
  const core::Pose T = rig.T_C0toC1();
  R_C0toC1_ = T.R();
  p_C0inC1_ = T.p;
  E_ = skew(p_C0inC1_) * R_C0toC1_;
  win_ = cv::Size(opt_.klt_window, opt_.klt_window);
}

void StereoTracker::reset() {
  tracks_.clear();
  prev_pyr_.clear();
  last_median_depth_ = 0.0;
  has_rotation_prior_ = false;
  anchors_.clear();
}

bool StereoTracker::inside(const cv::Point2f& p) const {
  const double b = opt_.border;
  return p.x >= b && p.y >= b && p.x <= geom_[0].width() - 1 - b &&
         p.y <= geom_[0].height() - 1 - b;
}

void StereoTracker::buildPyramid(const cv::Mat& work, std::vector<cv::Mat>* pyr) const {
  cv::buildOpticalFlowPyramid(work, *pyr, win_, opt_.klt_levels, true);
}

double StereoTracker::epipolarDistance(const core::Vec2& xn0, const core::Vec2& xn1) const {
  const core::Vec3 l = E_ * xn0.homogeneous();  // epipolar line in the right image plane
  const double r = xn1.homogeneous().dot(l);
  const double n = std::hypot(l.x(), l.y());
  if (n < 1e-15) return 0.0;  // zero baseline: every match is consistent
  return std::abs(r) / n * geom_[1].focal();
}

bool StereoTracker::stereoDepth(const core::Vec2& xn0, const core::Vec2& xn1, double* d0,
                                double* d1) const {
  // d1 x1 = d0 R x0 + t  ->  [R x0, -x1] (d0, d1)^T = -t, least squares.
  Eigen::Matrix<double, 3, 2> A;
  A.col(0) = R_C0toC1_ * xn0.homogeneous();
  A.col(1) = -xn1.homogeneous();
  const Eigen::Matrix2d AtA = A.transpose() * A;
  if (std::abs(AtA.determinant()) < 1e-12 * AtA.squaredNorm()) return false;
  const Eigen::Vector2d d = AtA.ldlt().solve(-A.transpose() * p_C0inC1_);
  *d0 = d.x();
  *d1 = d.y();
  return std::isfinite(d.x()) && std::isfinite(d.y());
}

TrackedFrame StereoTracker::track(double t, const cv::Mat& left, const cv::Mat& right) {
  if (threads_ == 1) {
    beginFrame(t, left, right);
    trackTemporal();
    detectNew();
    matchStereo();
    return endFrame();
  }
  // Two threads. The second one builds the left pyramid and starts the temporal KLT, while
  // this one makes the right working image, the right pyramid and the detector's corner response
  // (none touches what the others read or write) and then joins the KLT, chunk by chunk, once
  // the left pyramid is there. The futures' destructors wait if anything throws, and what their
  // lambdas use is declared before them; the latch is counted down however the pyramid step
  // ends, and a pyramid that was not built stops this thread's KLT (side.get() then rethrows).
  startFrame(t, left, right);
  {
    KltBatch temporal;
    const bool has_temporal = beginTemporal(&temporal);
    ChunkQueue queue(has_temporal ? temporal.p0.size() : 0, kKltChunk);
    const auto klt = [this, &temporal](size_t b, size_t e) { temporalKlt(&temporal, b, e); };
    std::latch left_pyramid(1);
    std::atomic<bool> left_pyramid_built{false};
    std::future<void> side = std::async(std::launch::async, [&] {
      struct CountDown {
        std::latch& l;
        ~CountDown() { l.count_down(); }
      };
      {
        CountDown done{left_pyramid};
        buildPyramid(work_[0], &cur_pyr_);
        left_pyramid_built = true;
      }
      queue.work(klt);
    });
    prepareWorking(1, right);
    if (opt_.stereo) buildPyramid(work_[1], &right_pyr_);
    cornerResponse();
    left_pyramid.wait();
    if (left_pyramid_built) queue.work(klt);
    side.get();
    if (has_temporal) finishTemporal(temporal);
  }
  right_pyr_ready_ = opt_.stereo;
  if (!opt_.stereo || tracks_.empty()) {
    detectNew();
    matchStereo();
    return endFrame();
  }
  // The carried-over tracks' stereo KLT starts on the second thread while new ones are
  // detected; the new ones' KLT runs here, then this thread helps with what is left of the
  // first batch. The guesses are taken before detectNew appends to (and may reallocate)
  // tracks_; the KLT reads only its batch and the pyramids.
  for (Track& tr : tracks_) tr.has_right = false;
  const size_t n_old = tracks_.size();
  StereoBatch all = stereoGuesses(0, n_old);
  ChunkQueue queue(n_old, kKltChunk);
  const auto klt = [this, &all](size_t b, size_t e) { stereoKlt(&all, b, e); };
  std::future<void> side = std::async(std::launch::async, [&queue, &klt] { queue.work(klt); });
  detectNew();
  StereoBatch fresh = stereoGuesses(n_old, tracks_.size());
  stereoKlt(&fresh, 0, fresh.pl.size());
  queue.work(klt);
  side.get();
  all.append(std::move(fresh));
  for (size_t k = n_old; k < tracks_.size(); ++k) tracks_[k].has_right = false;
  finishStereo(all);
  return endFrame();
}

void StereoTracker::beginFrame(double t, const cv::Mat& left, const cv::Mat& right) {
  startFrame(t, left, right);
  prepareWorking(1, right);
  buildPyramid(work_[0], &cur_pyr_);
}

void StereoTracker::startFrame(double t, const cv::Mat& left, const cv::Mat& right) {
  for (int i = 0; i < 2; ++i) {
    const cv::Mat& raw = i == 0 ? left : right;
    if (raw.type() != CV_8UC1 || raw.cols != geom_[i].width() || raw.rows != geom_[i].height())
      throw std::invalid_argument("StereoTracker::track: " + std::string(i ? "right" : "left") +
                                  " image must be CV_8UC1 of the camera's size");
  }
  prepareWorking(0, left);
  t_ = t;
  ++frame_;
  stats_ = TrackerStats{};
  response_ready_ = right_pyr_ready_ = false;
}

void StereoTracker::prepareWorking(int cam, const cv::Mat& raw) {
  const cv::Size k(opt_.smoothing_kernel, opt_.smoothing_kernel);
  if (!geom_[cam].undistorts() && opt_.smoothing_kernel > 1) {
    cv::GaussianBlur(raw, work_[cam], k, 0);  // the same as a copy blurred in place
    return;
  }
  geom_[cam].toWorking(raw, &work_[cam]);
  if (opt_.smoothing_kernel > 1) cv::GaussianBlur(work_[cam], work_[cam], k, 0);
}

void StereoTracker::cornerResponse() {
  corners_.compute(work_[0], opt_.block_size);
  response_ready_ = true;
}

void StereoTracker::setThreads(int threads) {
  if (threads < 1 || threads > 2)
    throw std::invalid_argument("StereoTracker::setThreads: 1 or 2, got " +
                                std::to_string(threads));
  threads_ = threads;
}

void StereoTracker::setRotationPrior(const core::Mat3& R_CprevToCcur) {
  rotation_prior_ = R_CprevToCcur;
  has_rotation_prior_ = R_CprevToCcur.allFinite();
}

cv::Point2f StereoTracker::predict(const cv::Point2f& uv) const {
  core::Vec2 xn;
  if (!geom_[0].toNormalised(toVec(uv), &xn)) return uv;
  const core::Vec3 b = rotation_prior_ * core::Vec3(xn.x(), xn.y(), 1.0);
  // Behind or near the image plane's horizon: no useful guess (the KLT starts where it was).
  if (!(b.z() > 0.1)) return uv;
  const core::Vec2 uv1 = geom_[0].fromNormalised(b.head<2>() / b.z());
  return uv1.allFinite() ? toPoint(uv1) : uv;
}

void StereoTracker::trackTemporal() {
  KltBatch batch;
  if (!beginTemporal(&batch)) return;
  temporalKlt(&batch, 0, batch.p0.size());
  finishTemporal(batch);
}

bool StereoTracker::beginTemporal(KltBatch* batch) {
  if (tracks_.empty() || prev_pyr_.empty()) {
    tracks_.clear();
    has_rotation_prior_ = false;
    return false;
  }
  const size_t n = tracks_.size();
  std::vector<cv::Point2f>& p0 = batch->p0;
  std::vector<cv::Point2f>& p1 = batch->p1;
  p0.resize(n);
  for (size_t k = 0; k < n; ++k) p0[k] = tracks_[k].uv;
  p1 = p0;
  if (has_rotation_prior_) {
    for (size_t k = 0; k < n; ++k) p1[k] = predict(p0[k]);
    stats_.rotation_prior = true;
  }
  has_rotation_prior_ = false;
  batch->fb.resize(n);
  return true;
}

void StereoTracker::temporalKlt(KltBatch* batch, size_t begin, size_t end) const {
  forwardBackwardKlt(prev_pyr_, cur_pyr_, batch->p0, &batch->p1, &batch->fb, begin, end, win_,
                     opt_);
}

void StereoTracker::finishTemporal(const KltBatch& batch) {
  const size_t n = tracks_.size();
  const std::vector<cv::Point2f>& p0 = batch.p0;
  const std::vector<cv::Point2f>& p1 = batch.p1;
  const FbFlow& fb = batch.fb;
  const float err_limit = errorLimit(fb.err, fb.status, opt_.klt_error_ratio);
  std::vector<Track> kept;
  std::vector<cv::Point2f> kept_prev;  // position in the previous frame of each kept track
  kept.reserve(n);
  for (size_t k = 0; k < n; ++k) {
    if (!fb.status[k] || !inside(p1[k])) {
      ++stats_.lost_klt;
      continue;
    }
    if (!fb.back_status[k] || dist(fb.back[k], p0[k]) > opt_.fb_threshold) {
      ++stats_.lost_fb;
      continue;
    }
    if (fb.err[k] > err_limit) {
      ++stats_.lost_error;
      continue;
    }
    Track tr = tracks_[k];
    tr.uv = p1[k];
    tr.age += 1;
    kept.push_back(tr);
    kept_prev.push_back(p0[k]);
  }
  if (opt_.anchor_refine_radius > 0.0)
    refineOnAnchors(&kept, errorLimit(fb.err, fb.status, opt_.anchor_error_ratio));
  // RANSAC on the two-view epipolar geometry, on normalised undistorted points (so F is an
  // essential matrix and the threshold is the pixel threshold over the focal length).
  if (opt_.temporal_ransac && kept.size() >= 8) {
    std::vector<cv::Point2f> x0, x1;
    std::vector<size_t> idx;
    for (size_t k = 0; k < kept.size(); ++k) {
      core::Vec2 a, b;
      if (geom_[0].toNormalised(toVec(kept_prev[k]), &a) &&
          geom_[0].toNormalised(toVec(kept[k].uv), &b)) {
        x0.push_back(toPoint(a));
        x1.push_back(toPoint(b));
        idx.push_back(k);
      }
    }
    if (x0.size() >= 8) {
      std::vector<uint8_t> inl;
      const cv::Mat F =
          cv::findFundamentalMat(x0, x1, cv::FM_RANSAC, opt_.ransac_threshold / geom_[0].focal(),
                                 opt_.ransac_confidence, inl);
      if (!F.empty() && inl.size() == x0.size()) {
        std::vector<bool> drop(kept.size(), false);
        for (size_t m = 0; m < idx.size(); ++m)
          if (!inl[m]) drop[idx[m]] = true;
        std::vector<Track> k2;
        k2.reserve(kept.size());
        for (size_t m = 0; m < kept.size(); ++m) {
          if (drop[m])
            ++stats_.lost_ransac;
          else
            k2.push_back(kept[m]);
        }
        kept.swap(k2);
      }
    }
  }
  // Tracks that converged onto the same spot: keep the oldest.
  std::stable_sort(kept.begin(), kept.end(),
                   [](const Track& a, const Track& b) { return a.age > b.age; });
  std::vector<Track> out;
  out.reserve(kept.size());
  for (const Track& tr : kept) {
    bool dup = false;
    for (const Track& o : out)
      if (dist(o.uv, tr.uv) < opt_.duplicate_distance) {
        dup = true;
        break;
      }
    if (dup)
      ++stats_.lost_duplicate;
    else
      out.push_back(tr);
  }
  tracks_.swap(out);
  stats_.tracked = static_cast<int>(tracks_.size());
}

void StereoTracker::detectNew() {
  const int want = opt_.max_features - static_cast<int>(tracks_.size());
  if (want <= 0) return;
  const int w = work_[0].cols, h = work_[0].rows;
  mask_.create(h, w, CV_8UC1);  // reused: no image-sized allocation per frame
  mask_.setTo(0);
  cv::Mat& mask = mask_;
  const int b = opt_.border;
  if (w - 2 * b <= 0 || h - 2 * b <= 0) return;
  mask(cv::Rect(b, b, w - 2 * b, h - 2 * b)).setTo(255);
  const int r = static_cast<int>(std::ceil(opt_.min_distance));
  for (const Track& tr : tracks_)
    cv::circle(mask, cv::Point(cvRound(tr.uv.x), cvRound(tr.uv.y)), r, cv::Scalar(0), cv::FILLED);
  // Shi-Tomasi selection as cv::goodFeaturesToTrack does it (min eigenvalue of the structure
  // tensor, 3x3 non-maximum suppression, strongest first, min_distance spacing), except that
  // the quality threshold is relative to the strongest corner of the WHOLE image, not of the
  // unmasked part: once most of the image is covered by tracks, the free regions often hold
  // only weak, noise-made corners, which a relative-to-the-mask threshold would accept (and
  // whose sheer number made goodFeaturesToTrack cost 10x more in steady state).
  if (!response_ready_) cornerResponse();
  const double max_eig = corners_.maximum();
  if (!(max_eig > 0.0)) return;
  const float thr = static_cast<float>(opt_.quality_level * max_eig);
  using Candidate = ShiTomasiResponse::Candidate;
  std::vector<Candidate> cand;
  corners_.localMaxima(thr, mask, b, &cand);
  // Strongest first; ties by position so the result does not depend on the sort algorithm.
  // The greedy pass below usually stops after a few times `want` candidates, so they are
  // ordered a block at a time (nth_element, then sort of the block): the same order as one
  // full sort, without sorting the thousands of weak noise maxima that are never reached.
  const auto stronger = [](const Candidate& a, const Candidate& c) {
    if (a.score != c.score) return a.score > c.score;
    return a.y != c.y ? a.y < c.y : a.x < c.x;
  };
  const size_t block = std::max<size_t>(256, 4 * static_cast<size_t>(want));
  size_t sorted = 0;  // cand[0, sorted) is in final order
  const auto ensureSorted = [&](size_t k) {
    while (k >= sorted && sorted < cand.size()) {
      const size_t end = std::min(cand.size(), sorted + block);
      std::nth_element(cand.begin() + sorted, cand.begin() + (end - 1), cand.end(), stronger);
      std::sort(cand.begin() + sorted, cand.begin() + end, stronger);
      sorted = end;
    }
  };
  // Greedy spacing on a grid of min_distance cells (a neighbour can only be in the 3x3 cells).
  const double md = opt_.min_distance, md2 = md * md;
  const int gw = static_cast<int>(std::ceil(w / md)) + 1,
            gh = static_cast<int>(std::ceil(h / md)) + 1;
  std::vector<std::vector<cv::Point2f>> grid(static_cast<size_t>(gw) * gh);
  std::vector<cv::Point2f> corners;
  for (size_t k = 0; k < cand.size(); ++k) {
    if (static_cast<int>(corners.size()) >= want) break;
    ensureSorted(k);
    const Candidate& c = cand[k];
    const int gx = static_cast<int>(c.x / md), gy = static_cast<int>(c.y / md);
    bool ok = true;
    for (int yy = std::max(0, gy - 1); ok && yy <= std::min(gh - 1, gy + 1); ++yy)
      for (int xx = std::max(0, gx - 1); ok && xx <= std::min(gw - 1, gx + 1); ++xx)
        for (const cv::Point2f& q : grid[static_cast<size_t>(yy) * gw + xx]) {
          const double dx = q.x - c.x, dy = q.y - c.y;
          if (dx * dx + dy * dy < md2) {
            ok = false;
            break;
          }
        }
    if (!ok) continue;
    const cv::Point2f pt(static_cast<float>(c.x), static_cast<float>(c.y));
    grid[static_cast<size_t>(gy) * gw + gx].push_back(pt);
    corners.push_back(pt);
  }
  for (const cv::Point2f& c : corners) {
    Track tr;
    tr.id = next_id_++;
    tr.uv = c;
    tr.age = 1;
    tr.birth_frame = frame_;
    tr.birth_uv = c;
    tracks_.push_back(tr);
  }
  stats_.detected = static_cast<int>(corners.size());
}

StereoTracker::StereoBatch StereoTracker::stereoGuesses(size_t begin, size_t end) const {
  StereoBatch s;
  const size_t n = end - begin;
  if (n == 0) return s;
  const double d_guess = last_median_depth_ > 0.0 ? last_median_depth_ : opt_.stereo_init_depth;
  s.pl.resize(n);
  s.pr.resize(n);
  s.xl.resize(n);
  s.valid.assign(n, 1);
  s.fb.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const Track& tr = tracks_[begin + k];
    s.pl[k] = tr.uv;
    if (!geom_[0].toNormalised(toVec(tr.uv), &s.xl[k])) s.valid[k] = 0;
    // First guess: last frame's depth of this track (or the median stereo depth), projected
    // into the right camera.
    const double d = tr.age > 1 && tr.depth > 0.0 ? tr.depth : d_guess;
    const core::Vec3 p1 = R_C0toC1_ * (core::Vec3(s.xl[k].x(), s.xl[k].y(), 1.0) * d) + p_C0inC1_;
    s.pr[k] = p1.z() > 1e-6 ? toPoint(geom_[1].fromNormalised(p1.head<2>() / p1.z())) : tr.uv;
    if (!std::isfinite(s.pr[k].x) || !std::isfinite(s.pr[k].y)) s.pr[k] = tr.uv;
  }
  return s;
}

void StereoTracker::stereoKlt(StereoBatch* s, size_t begin, size_t end) const {
  forwardBackwardKlt(cur_pyr_, right_pyr_, s->pl, &s->pr, &s->fb, begin, end, win_, opt_);
}

void StereoTracker::matchStereo() {
  for (Track& tr : tracks_) tr.has_right = false;
  if (!opt_.stereo || tracks_.empty()) return;
  if (!right_pyr_ready_) buildPyramid(work_[1], &right_pyr_);
  StereoBatch all = stereoGuesses(0, tracks_.size());
  stereoKlt(&all, 0, all.pl.size());
  finishStereo(all);
}

void StereoTracker::finishStereo(const StereoBatch& all) {
  const size_t n = tracks_.size();
  const std::vector<cv::Point2f>& pl = all.pl;
  const std::vector<cv::Point2f>& pr = all.pr;
  const std::vector<core::Vec2>& xl = all.xl;
  const std::vector<uint8_t>& valid = all.valid;
  const FbFlow& fb = all.fb;
  const float err_limit = errorLimit(fb.err, fb.status, opt_.stereo_error_ratio);
  std::vector<double> depths;
  for (size_t k = 0; k < n; ++k) {
    Track& tr = tracks_[k];
    const double b = opt_.border;
    if (!valid[k] || !fb.status[k] || pr[k].x < b || pr[k].y < b ||
        pr[k].x > geom_[1].width() - 1 - b || pr[k].y > geom_[1].height() - 1 - b) {
      ++stats_.stereo_lost_klt;
      continue;
    }
    if (!fb.back_status[k] || dist(fb.back[k], pl[k]) > opt_.stereo_fb_threshold) {
      ++stats_.stereo_lost_fb;
      continue;
    }
    if (fb.err[k] > err_limit) {
      ++stats_.stereo_lost_error;
      continue;
    }
    core::Vec2 xr;
    if (!geom_[1].toNormalised(toVec(pr[k]), &xr) ||
        epipolarDistance(xl[k], xr) > opt_.stereo_epipolar_threshold) {
      ++stats_.stereo_lost_epipolar;
      continue;
    }
    double d0 = 0.0, d1 = 0.0;
    if (!stereoDepth(xl[k], xr, &d0, &d1) || d0 < opt_.stereo_min_depth ||
        d0 > opt_.stereo_max_depth || d1 <= 0.0) {
      ++stats_.stereo_lost_depth;
      continue;
    }
    // tr.depth is the previous frame's depth of this track (0 when it had no right match).
    if (opt_.stereo_depth_change > 0.0 && tr.age > 1 && tr.depth > 0.0 &&
        std::abs(d0 - tr.depth) > opt_.stereo_depth_change * tr.depth) {
      ++stats_.stereo_lost_depth;
      tr.depth = 0.0;  // the next frame starts this track's stereo afresh
      continue;
    }
    tr.has_right = true;
    tr.uv_right = pr[k];
    tr.depth = d0;
    depths.push_back(d0);
    ++stats_.stereo_matched;
  }
  if (!depths.empty()) last_median_depth_ = core::quantileUpper(std::move(depths), 0.5);
}

void StereoTracker::refineOnAnchors(std::vector<Track>* tracks, float err_limit) {
  // Group by birth frame: one base-level KLT call per anchor image.
  std::map<long, std::vector<size_t>> by_birth;
  for (size_t k = 0; k < tracks->size(); ++k) by_birth[(*tracks)[k].birth_frame].push_back(k);
  const cv::TermCriteria crit(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, opt_.klt_iterations,
                              opt_.klt_epsilon);
  const double r2 = opt_.anchor_refine_radius * opt_.anchor_refine_radius;
  std::vector<cv::Point2f> p0, p1;
  std::vector<uint8_t> status;
  std::vector<float> err;
  for (const auto& [birth, idx] : by_birth) {
    const auto a = anchors_.find(birth);
    if (a == anchors_.end()) continue;
    p0.clear();
    p1.clear();
    for (size_t k : idx) {
      p0.push_back((*tracks)[k].birth_uv);
      p1.push_back((*tracks)[k].uv);
    }
    cv::calcOpticalFlowPyrLK(a->second, work_[0], p0, p1, status, err, win_, 0, crit,
                             cv::OPTFLOW_USE_INITIAL_FLOW);
    for (size_t m = 0; m < idx.size(); ++m) {
      Track& tr = (*tracks)[idx[m]];
      const cv::Point2f d = p1[m] - tr.uv;
      // The anchor must match within anchor_error_ratio x the frame's median frame-to-frame
      // residual: an anchor image that was itself corrupted (a feature detected in an event
      // burst) matches badly and is not followed.
      if (status[m] && d.dot(d) <= r2 && err[m] <= err_limit && inside(p1[m])) {
        tr.uv = p1[m];
        ++stats_.anchor_refined;
      }
    }
  }
}

TrackedFrame StereoTracker::endFrame() {
  TrackedFrame f;
  f.t = t_;
  f.features.reserve(tracks_.size());
  for (Track& tr : tracks_) {
    TrackedFeature o;
    o.id = tr.id;
    o.age = tr.age;
    o.uv[0] = geom_[0].toRaw(toVec(tr.uv));
    geom_[0].toNormalised(toVec(tr.uv), &o.xn[0]);
    o.has_right = tr.has_right;
    if (tr.has_right) {
      o.uv[1] = geom_[1].toRaw(toVec(tr.uv_right));
      geom_[1].toNormalised(toVec(tr.uv_right), &o.xn[1]);
    } else {
      o.uv[1] = o.xn[1] = core::Vec2::Zero();
      tr.depth = 0.0;
    }
    f.features.push_back(o);
  }
  std::swap(prev_pyr_, cur_pyr_);
  if (opt_.anchor_refine_radius > 0.0) {
    // Keep the image of every frame that still has a live track born in it.
    std::map<long, bool> live;
    for (const Track& tr : tracks_) live[tr.birth_frame] = true;
    for (auto it = anchors_.begin(); it != anchors_.end();)
      it = live.count(it->first) ? std::next(it) : anchors_.erase(it);
    if (live.count(frame_)) anchors_[frame_] = work_[0].clone();
  }
  return f;
}

}  // namespace esvio::frontend
