#include "simulator/sim/gt_features.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <unordered_map>

namespace esvio::sim {

namespace {
constexpr uint64_t kNone = ~uint64_t{0};
}  // namespace

std::string GtFeatureOptions::validate() const {
  if (!(rate > 0.0) || !std::isfinite(rate)) return "rate: must be > 0";
  if (grid_cols < 1 || grid_rows < 1) return "grid_cols/grid_rows: must be >= 1";
  if (max_per_cell < 1) return "max_per_cell: must be >= 1";
  if (!(pixel_noise >= 0.0) || !std::isfinite(pixel_noise)) return "pixel_noise: must be >= 0";
  if (!(depth_tolerance > 0.0) || !std::isfinite(depth_tolerance))
    return "depth_tolerance: must be > 0";
  if (!(border >= 0.0) || !std::isfinite(border)) return "border: must be >= 0";
  return "";
}

GtFeatureTracker::GtFeatureTracker(const core::RigCalibration& rig, const render::Scene& scene,
                                   const GtFeatureOptions& options)
    : rig_(rig), opt_(options), rng_(options.seed) {
  if (std::string e = opt_.validate(); !e.empty())
    throw std::invalid_argument("GtFeatureOptions." + e);
  if (std::string e = rig_.validate(); !e.empty()) throw std::invalid_argument("rig." + e);
  gl_ = std::make_shared<render::GlContext>();
  render::RendererOptions ro;
  ro.supersampling = 1;  // only depth is needed, and it is exact per pixel without it
  renderer_ = std::make_unique<render::Renderer>(gl_, scene, ro);
}

GtFeatureTracker::~GtFeatureTracker() = default;

bool GtFeatureTracker::observe(int cam, const core::Pose& T_CtoW, const cv::Mat& depth,
                               const core::Vec3& p_W, core::Vec2* uv) const {
  const core::Vec3 p_C = T_CtoW.inverse() * p_W;
  const core::CameraModel& model = rig_.cam[cam].model;
  if (!model.project(p_C, uv) || !model.inImage(*uv, opt_.border)) return false;
  const int u = static_cast<int>(std::lround(uv->x())), v = static_cast<int>(std::lround(uv->y()));
  const float z = depth.at<float>(v, u);
  // The rendered depth belongs to the pixel centre, not to the point's exact position: allow the
  // depth change across half a pixel of a slanted surface through the relative tolerance.
  return std::isfinite(z) && std::abs(p_C.z() - z) <= opt_.depth_tolerance * p_C.z() + 0.005;
}

std::vector<GtFeatureFrame> GtFeatureTracker::run(const Se3Spline& traj, double t0, double t1) {
  std::vector<GtFeatureFrame> frames;
  std::normal_distribution<double> noise(0.0, 1.0);
  const core::CameraModel& left = rig_.cam[0].model;
  for (long k = 0;; ++k) {
    const double t = t0 + k / opt_.rate;
    if (t > t1 + 1e-12) break;
    GtFeatureFrame frame;
    frame.t_imu = t;
    std::array<core::Pose, 2> T_CtoW;
    std::array<cv::Mat, 2> depth;
    for (int c = 0; c < 2; ++c) {
      T_CtoW[c] = traj.pose(t) * rig_.cam[c].T_CtoI;
      depth[c] = renderer_->render(T_CtoW[c], rig_.cam[c].model).depth;
    }
    // Existing tracks: a track ends the first time the left camera cannot see its point.
    std::vector<int> per_cell(opt_.grid_cols * opt_.grid_rows, 0);
    auto cellOf = [&](const core::Vec2& uv) {
      const int cx =
          std::min(opt_.grid_cols - 1, static_cast<int>(uv.x() * opt_.grid_cols / left.width()));
      const int cy =
          std::min(opt_.grid_rows - 1, static_cast<int>(uv.y() * opt_.grid_rows / left.height()));
      return cy * opt_.grid_cols + cx;
    };
    std::vector<uint64_t> still;
    for (uint64_t id : active_) {
      core::Vec2 uv;
      if (!observe(0, T_CtoW[0], depth[0], points_.at(id), &uv)) continue;
      still.push_back(id);
      per_cell[cellOf(uv)]++;
    }
    // Known points visible again, oldest first per cell (redetect).
    std::vector<uint64_t> known_in_cell(per_cell.size(), kNone);
    if (opt_.redetect) {
      std::vector<char> active(next_id_, 0);
      for (uint64_t id : still) active[id] = 1;
      for (const auto& [id, p_W] : points_) {  // ascending id: the first found is the oldest
        if (active[id]) continue;
        core::Vec2 uv;
        if (!observe(0, T_CtoW[0], depth[0], p_W, &uv)) continue;
        uint64_t& slot = known_in_cell[cellOf(uv)];
        if (slot == kNone) slot = id;
      }
    }
    // New points in cells that lack features.
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    for (int cy = 0; cy < opt_.grid_rows; ++cy)
      for (int cx = 0; cx < opt_.grid_cols; ++cx) {
        if (per_cell[cy * opt_.grid_cols + cx] >= opt_.max_per_cell) continue;
        if (const uint64_t id = known_in_cell[cy * opt_.grid_cols + cx]; id != kNone) {
          still.push_back(id);
          ++redetected_;
          continue;
        }
        const double x0 = cx * double(left.width()) / opt_.grid_cols;
        const double y0 = cy * double(left.height()) / opt_.grid_rows;
        const int u = static_cast<int>(x0 + uni(rng_) * left.width() / opt_.grid_cols);
        const int v = static_cast<int>(y0 + uni(rng_) * left.height() / opt_.grid_rows);
        if (!left.inImage(core::Vec2(u, v), opt_.border)) continue;
        const float z = depth[0].at<float>(v, u);
        Eigen::Vector3d ray;
        if (!std::isfinite(z) || !left.unproject(core::Vec2(u, v), &ray)) continue;
        const core::Vec3 p_W = T_CtoW[0] * (ray * static_cast<double>(z));
        points_[next_id_] = p_W;
        still.push_back(next_id_++);
      }
    active_ = still;
    for (uint64_t id : active_) {
      for (int c = 0; c < 2; ++c) {
        GtFeatureObservation o;
        o.id = id;
        o.cam = c;
        if (!observe(c, T_CtoW[c], depth[c], points_.at(id), &o.uv_true)) continue;
        o.uv = o.uv_true;
        if (opt_.pixel_noise > 0.0) {
          // Two statements, not Vec2(noise(rng_), noise(rng_)): the order in which function
          // arguments are evaluated is unspecified (gcc right to left, clang left to right), and
          // it made the same seed give different files per compiler. v first keeps the files
          // gcc has always written.
          const double dv = noise(rng_);
          const double du = noise(rng_);
          o.uv += opt_.pixel_noise * core::Vec2(du, dv);
        }
        frame.obs.push_back(o);
      }
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

std::string GtCorruptionOptions::validate() const {
  if (!(fraction >= 0.0 && fraction <= 1.0)) return "fraction: must be in [0, 1]";
  if (!(min_offset >= 0.0) || !(max_offset >= min_offset) || !std::isfinite(max_offset))
    return "min_offset/max_offset: need 0 <= min_offset <= max_offset";
  if (!(slide_probability > 0.0 && slide_probability <= 1.0))
    return "slide_probability: must be in (0, 1]";
  return "";
}

GtCorruptionStats corruptGtTracks(std::vector<GtFeatureFrame>* frames,
                                  const core::RigCalibration& rig, double border,
                                  const GtCorruptionOptions& opt) {
  if (std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("GtCorruptionOptions." + e);
  struct Track {
    bool corrupted = false, slid = false, ended = false;
    int cam = 0;
    core::Vec2 offset = core::Vec2::Zero();
    long last_frame = -2;  ///< index of the frame it was last seen in
  };
  // Decisions are drawn in file order (frame, then line), one stream per seed: the same input
  // and seed give the same output. A track is an id's run of consecutive frames: an id that comes
  // back after a gap (GtFeatureOptions::redetect) starts a new track with its own decision.
  std::mt19937_64 rng(opt.seed * 0x9E3779B97F4A7C15ull + 0x5bd1e995ull);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::unordered_map<uint64_t, Track> tracks;
  GtCorruptionStats st;
  for (size_t k = 0; k < frames->size(); ++k) {
    GtFeatureFrame& f = (*frames)[k];
    const long kl = static_cast<long>(k);
    std::vector<GtFeatureObservation> kept;
    kept.reserve(f.obs.size());
    for (GtFeatureObservation o : f.obs) {
      ++st.observations;
      auto [it, inserted] = tracks.try_emplace(o.id);
      Track& t = it->second;
      if (t.last_frame != kl) {  // the track's first line in this frame
        const bool born = inserted || t.last_frame + 1 < kl;
        if (born) {
          t = Track{};
          ++st.tracks;
          t.corrupted = U(rng) < opt.fraction;
          st.corrupted_tracks += t.corrupted ? 1 : 0;
        } else if (t.corrupted && !t.slid && U(rng) < opt.slide_probability) {  // not at birth
          const double a = 2.0 * M_PI * U(rng);
          const double r = opt.min_offset + (opt.max_offset - opt.min_offset) * U(rng);
          t.slid = true;
          t.cam = U(rng) < 0.5 ? 0 : 1;
          t.offset = r * core::Vec2(std::cos(a), std::sin(a));
          ++st.slid_tracks;
        }
        t.last_frame = kl;
      }
      if (t.ended) {
        ++st.dropped_observations;
        continue;
      }
      if (t.slid && o.cam == t.cam) {
        o.uv += t.offset;
        if (!rig.cam[o.cam].model.inImage(o.uv, border)) {
          // Off the image: a left track ends there (as a tracker's would), a right observation
          // is missing for that frame.
          t.ended = o.cam == 0;
          ++st.dropped_observations;
          continue;
        }
        ++st.corrupted_observations;
      }
      kept.push_back(o);
    }
    f.obs = std::move(kept);
  }
  return st;
}

}  // namespace esvio::sim
