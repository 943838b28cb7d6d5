#include "tools/esvio_sweep/map_purity.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

#include "estimator/core/order_statistics.h"
#include "estimator/io/dsec_event_reader.h"
#include "estimator/io/dsec_labels.h"
#include "estimator/io/input_error.h"
#include "estimator/io/text_parse.h"
#include "simulator/render/gl_context.h"
#include "simulator/render/renderer.h"
#include "simulator/render/scene.h"

namespace esvio::tools::sweep {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}  // namespace

std::vector<MapPointRecord> readMapPointsCsv(const std::string& path) {
  static const std::vector<const char*> kNames = {
      "id", "state", "host_time", "t_imu", "x",  "y",  "z",       "observations", "tx",
      "ty", "tz",    "qx",        "qy",    "qz", "qw", "birth_t", "birth_u",      "birth_v"};
  io::LineReader rd(path);
  std::string_view line;
  std::vector<std::string_view> f;
  if (!rd.next(&line)) throw io::InputError(path, "", "empty file (expected a header line)");
  {
    std::string want;
    for (const char* n : kNames) want.append(want.empty() ? "" : ",").append(n);
    if (io::trim(line) != want) rd.fail("expected the header '" + want + "'");
  }
  std::vector<MapPointRecord> out;
  while (rd.next(&line)) {
    if (io::trim(line).empty()) continue;
    io::splitFields(line, ',', &f);
    io::expectFieldCount(rd, f, kNames);
    MapPointRecord r;
    const int64_t id = io::fieldInt(rd, f, 0, "id");
    if (id < 0) rd.fail("column 1 (id) must be >= 0");
    r.id = static_cast<uint64_t>(id);
    if (f[1] == "final")
      r.final = true;
    else if (f[1] != "left")
      rd.fail("column 2 (state) must be left or final, got '" + std::string(f[1]) + "'");
    r.host_time = io::fieldDouble(rd, f, 2, "host_time");
    r.t_imu = io::fieldDouble(rd, f, 3, "t_imu");
    r.p_FinG = {io::fieldDouble(rd, f, 4, "x"), io::fieldDouble(rd, f, 5, "y"),
                io::fieldDouble(rd, f, 6, "z")};
    r.observations = static_cast<int>(io::fieldInt(rd, f, 7, "observations"));
    const core::Vec3 p(io::fieldDouble(rd, f, 8, "tx"), io::fieldDouble(rd, f, 9, "ty"),
                       io::fieldDouble(rd, f, 10, "tz"));
    const core::Quat q(io::fieldDouble(rd, f, 14, "qw"), io::fieldDouble(rd, f, 11, "qx"),
                       io::fieldDouble(rd, f, 12, "qy"), io::fieldDouble(rd, f, 13, "qz"));
    if (!(std::abs(q.norm() - 1.0) < 1e-6)) rd.fail("the quaternion (columns 12-15) is not unit");
    r.T_ItoG = core::Pose(q, p);
    const bool b0 = f[15].empty(), b1 = f[16].empty(), b2 = f[17].empty();
    if (b0 != b1 || b1 != b2) rd.fail("birth_t, birth_u, birth_v must be all given or all empty");
    if (!b0) {
      r.has_birth = true;
      r.birth_t = io::fieldDouble(rd, f, 15, "birth_t");
      r.birth_uv = {io::fieldDouble(rd, f, 16, "birth_u"), io::fieldDouble(rd, f, 17, "birth_v")};
    }
    out.push_back(r);
  }
  return out;
}

struct SurfaceRaycaster::Impl {
  std::shared_ptr<render::GlContext> gl;
  std::unique_ptr<render::Renderer> renderer;
};

SurfaceRaycaster::SurfaceRaycaster(const render::Scene& scene) : impl_(std::make_unique<Impl>()) {
  impl_->gl = std::make_shared<render::GlContext>();
  render::RendererOptions ro;
  ro.supersampling = 1;  // one sample, on the axis
  impl_->renderer = std::make_unique<render::Renderer>(impl_->gl, scene, ro);
}

SurfaceRaycaster::~SurfaceRaycaster() = default;

double SurfaceRaycaster::range(const core::Vec3& origin_W, const core::Vec3& dir_W) {
  // A camera whose optical axis z is the ray; x, y any right-handed completion.
  const core::Vec3 z = dir_W.normalized();
  const core::Vec3 a = std::abs(z.z()) < 0.9 ? core::Vec3(0, 0, 1) : core::Vec3(1, 0, 0);
  const core::Vec3 x = a.cross(z).normalized();
  const core::Vec3 y = z.cross(x);
  core::Mat3 R;
  R.col(0) = x;
  R.col(1) = y;
  R.col(2) = z;
  // 1 x 1 pixel, principal point at its centre (0, 0): its ray is the axis, its depth the range.
  const render::RenderResult r =
      impl_->renderer->renderPinhole(core::Pose(R, origin_W), 1, 1, core::Vec4(100, 100, 0, 0));
  const float d = r.depth.at<float>(0, 0);
  return std::isfinite(d) && d > 0 ? static_cast<double>(d) : kInf;
}

std::string PurityOptions::validate() const {
  if (!(abs_m > 0.0) || !std::isfinite(abs_m)) return "abs_m: must be > 0";
  if (!(rel >= 0.0) || !std::isfinite(rel)) return "rel: must be >= 0";
  return "";
}

GeometricPurity geometricPurity(const std::vector<MapPointRecord>& points,
                                const core::Trajectory& gt, const core::RigCalibration& rig,
                                SurfaceRaycaster& raycaster, const PurityOptions& opt) {
  if (const std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("PurityOptions." + e);
  GeometricPurity g;
  g.points = static_cast<int64_t>(points.size());
  std::vector<double> errors;
  for (const MapPointRecord& m : points) {
    core::Pose T_true_t, T_true_host;
    if (!core::interpolateAt(gt, m.t_imu, &T_true_t) ||
        !core::interpolateAt(gt, m.host_time + rig.timeshift_cam_imu, &T_true_host))
      continue;
    const core::Vec3 p_W = T_true_t * (m.T_ItoG.inverse() * m.p_FinG);
    const core::Pose T_CtoW = T_true_host * rig.cam[0].T_CtoI;
    const core::Vec3 v = p_W - T_CtoW.p;
    const double r_point = v.norm();
    ++g.evaluated;
    if (!(r_point > 1e-9)) {
      errors.push_back(kInf);
      continue;
    }
    const core::Vec3 u = v / r_point;
    const double r_true = raycaster.range(T_CtoW.p, u);
    const double depth = r_true * u.dot(T_CtoW.R().col(2));
    const double err = std::abs(r_point - r_true);  // inf when the ray meets nothing
    const double tol = std::max(opt.abs_m, opt.rel * std::max(depth, 0.0));
    errors.push_back(err);
    g.within += err <= tol;
  }
  g.purity =
      g.evaluated > 0 ? static_cast<double>(g.within) / static_cast<double>(g.evaluated) : kNaN;
  g.median_abs_error_m = core::median(errors);  // NaN when nothing was evaluated
  return g;
}

std::string NoiseSupportOptions::validate() const {
  if (radius_px < 0 || radius_px > 50) return "radius_px: must be in [0, 50]";
  if (!(eta > 0.0) || !std::isfinite(eta)) return "eta: must be > 0";
  if (!(max_age_eta > 0.0) || !std::isfinite(max_age_eta)) return "max_age_eta: must be > 0";
  if (!(born_threshold >= 0.0 && born_threshold < 1.0)) return "born_threshold: must be in [0, 1)";
  return "";
}

int detectorSupportRadius(int block_size, int smoothing_kernel) {
  return std::max(block_size, 1) / 2 + 1 + std::max(smoothing_kernel, 0) / 2;
}

NoiseBirth noiseBorn(const std::vector<MapPointRecord>& points, const std::string& events_path,
                     const std::string& labels_path, int width, int height,
                     const NoiseSupportOptions& opt) {
  if (const std::string e = opt.validate(); !e.empty())
    throw std::invalid_argument("NoiseSupportOptions." + e);
  io::DsecEventReader events(events_path, width, height);
  io::DsecLabelReader labels(labels_path);
  if (labels.size() != events.size())
    throw io::InputError(labels_path, "/labels",
                         std::to_string(labels.size()) + " labels for " +
                             std::to_string(events.size()) + " events in " + events_path);
  // Points by birth frame: one read of the events per frame time.
  std::map<double, std::vector<const MapPointRecord*>> by_time;
  for (const MapPointRecord& m : points)
    if (m.has_birth) by_time[m.birth_t].push_back(&m);

  NoiseBirth nb;
  double share_sum = 0.0;
  const std::size_t n_px = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  std::vector<double> t_last(n_px);
  std::vector<uint8_t> label_last(n_px);
  for (const auto& [t, list] : by_time) {
    const double t0 = t - opt.max_age_eta * opt.eta;
    // [t0, t]: the time surface at frame time t holds the events up to t.
    const auto [begin, end] = events.indexRange(t0, std::nextafter(t, kInf));
    const core::EventArray ev = events.readIndexRange(begin, end);
    const std::vector<uint8_t> lab = labels.read(begin, end);
    std::fill(t_last.begin(), t_last.end(), -kInf);
    for (std::size_t i = 0; i < ev.size(); ++i) {
      const std::size_t k = static_cast<std::size_t>(ev.y[i]) * width + ev.x[i];
      if (ev.t[i] >= t_last[k]) {  // sorted: a later event (or a tie, later in file) wins
        t_last[k] = ev.t[i];
        label_last[k] = lab[i];
      }
    }
    for (const MapPointRecord* m : list) {
      const int cu = static_cast<int>(std::lround(m->birth_uv.x()));
      const int cv = static_cast<int>(std::lround(m->birth_uv.y()));
      double w_all = 0.0, w_noise = 0.0;
      for (int y = std::max(0, cv - opt.radius_px); y <= std::min(height - 1, cv + opt.radius_px);
           ++y)
        for (int x = std::max(0, cu - opt.radius_px); x <= std::min(width - 1, cu + opt.radius_px);
             ++x) {
          const std::size_t k = static_cast<std::size_t>(y) * width + x;
          if (!std::isfinite(t_last[k])) continue;
          const double w = std::exp(-(t - t_last[k]) / opt.eta);
          w_all += w;
          if (label_last[k] != 0) w_noise += w;
        }
      if (!(w_all > 0.0)) continue;
      const double share = w_noise / w_all;
      ++nb.evaluated;
      share_sum += share;
      nb.noise_born += share > opt.born_threshold;
    }
  }
  nb.share_born = nb.evaluated > 0 ? static_cast<double>(nb.noise_born) / nb.evaluated : kNaN;
  nb.mean_noise_share = nb.evaluated > 0 ? share_sum / nb.evaluated : kNaN;
  return nb;
}

}  // namespace esvio::tools::sweep
