#include "estimator/msckf/updater_map_points.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

namespace esvio::msckf {

std::string MapPointOptions::validate() const {
  std::string e;
  if (!(e = map.validate()).empty()) return "map." + e;
  if (!(e = selection.validate()).empty()) return "selection." + e;
  if (!(e = management.validate()).empty()) return "management." + e;
  if (max_in_state < 0 || max_in_state > 2000) return "max_in_state: must be in [0, 2000]";
  if (max_gate_failures < 1) return "max_gate_failures: must be >= 1";
  if (max_dormant < 0 || max_dormant > 2000) return "max_dormant: must be in [0, 2000]";
  if (!(max_dormant_time >= 0.0) || !std::isfinite(max_dormant_time))
    return "max_dormant_time: must be >= 0";
  return "";
}

bool parseSelectionMode(const std::string& s, voxelmap::SelectionMode* out) {
  if (s == "voxel") *out = voxelmap::SelectionMode::kVoxel;
  else if (s == "sequential") *out = voxelmap::SelectionMode::kSequential;
  else return false;
  return true;
}

const char* toString(voxelmap::SelectionMode m) {
  return m == voxelmap::SelectionMode::kVoxel ? "voxel" : "sequential";
}

namespace {
using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// State indices of a list of blocks.
void appendCols(const Block& b, std::vector<int>* cols) {
  for (int k = 0; k < b.dim; ++k) cols->push_back(b.offset + k);
}

// Stacked rows r ~ H dx over a growing column set (state indices), for one EKF update.
struct Stack {
  std::vector<int> cols;
  std::map<int, int> local_of;  // state index -> column
  std::vector<std::pair<Eigen::MatrixXd, std::vector<int>>> parts;  // rows with their columns
  std::vector<Eigen::VectorXd> res;
  int rows = 0;
  void add(const Eigen::MatrixXd& H, const std::vector<int>& state_cols, const Eigen::VectorXd& r) {
    for (int c : state_cols)
      if (local_of.emplace(c, static_cast<int>(cols.size())).second) cols.push_back(c);
    parts.emplace_back(H, state_cols);
    res.push_back(r);
    rows += static_cast<int>(H.rows());
  }
  /// The stacked system, compressed to at most cols() rows when it is taller: with
  /// [H r] = Q [T t; 0 e] the rows [T t] carry the same information (the noise stays s^2 I under
  /// the orthonormal Q), so the EKF update costs O(n^2 c) instead of O(n^2 m + m^3).
  void build(Eigen::MatrixXd* H, Eigen::VectorXd* r) const {
    buildRaw(H, r);
    const int c = static_cast<int>(cols.size());
    // Only worth its own cost when the stack is clearly taller than wide.
    if (2 * H->rows() <= 3 * c) return;
    Eigen::MatrixXd M(H->rows(), c + 1);
    M << *H, *r;
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(M);  // in place
    *H = M.topLeftCorner(c, c).triangularView<Eigen::Upper>();
    *r = M.topRightCorner(c, 1);
  }
  void buildRaw(Eigen::MatrixXd* H, Eigen::VectorXd* r) const {
    *H = Eigen::MatrixXd::Zero(rows, static_cast<int>(cols.size()));
    r->resize(rows);
    int row = 0;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      const auto& [Hi, ci] = parts[i];
      for (int k = 0; k < static_cast<int>(ci.size()); ++k)
        H->block(row, local_of.at(ci[k]), Hi.rows(), 1) = Hi.col(k);
      r->segment(row, Hi.rows()) = res[i];
      row += static_cast<int>(Hi.rows());
    }
  }
};

// EKF update with r ~ H dx_cols + n, n ~ N(0, s^2 I), in a symmetric form that costs n^2 m / 2
// for the covariance instead of n^2 m (m = rows <= a few hundred, n = state size):
//   S = H P_cc H^T + s^2 I = L L^T,  W = P_xc H^T L^-T (n x m),
//   dx = W L^-1 r,  P <- P - W W^T (a rank-m update of the lower triangle, mirrored).
bool symmetricEkfUpdate(State& s, const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                        const std::vector<int>& cols, double sigma) {
  if (H.rows() == 0) return true;
  const Eigen::MatrixXd P_xc = s.P(Eigen::all, cols);
  Eigen::MatrixXd W = P_xc * H.transpose();  // n x m, becomes P_xc H^T L^-T below
  Eigen::MatrixXd S = H * W(cols, Eigen::all);
  S.diagonal().array() += sigma * sigma;
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return false;
  llt.matrixU().solveInPlace<Eigen::OnTheRight>(W);  // W <- W L^-T (matrixU = L^T)
  const Eigen::VectorXd dx = W * llt.matrixL().solve(r);
  s.P.selfadjointView<Eigen::Lower>().rankUpdate(W, -1.0);
  s.P.triangularView<Eigen::StrictlyUpper>() = s.P.transpose();
  s.boxplus(dx);
  return true;
}

// r^T S^-1 r, or +inf when S is not positive definite (the gate then refuses).
double mahalanobis(const Eigen::MatrixXd& S, const Eigen::VectorXd& r) {
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  return llt.info() == Eigen::Success ? r.dot(llt.solve(r)) : 1e300;
}

// Midpoint triangulation of one stereo pair in the left camera frame: rays f0 (C0) and f1 (C1)
// with x_C0 = R_1to0 x_C1 + p_1in0; depths from the 2x2 normal equations of
// d0 f0 - d1 R f1 = p. Cheap (no iteration): only seeds the voxel lookup.
bool stereoPoint(const core::Vec3& f0, const core::Vec3& f1_in0, const core::Vec3& p_1in0,
                 core::Vec3* p_C0) {
  const double a = f0.dot(f0), b = f0.dot(f1_in0), c = f1_in0.dot(f1_in0);
  const double d = f0.dot(p_1in0), e = f1_in0.dot(p_1in0);
  const double den = a * c - b * b;
  if (!(den > 1e-12 * a * c)) return false;
  const double d0 = (c * d - b * e) / den, d1 = (b * d - a * e) / den;
  if (!(d0 > 0.0 && d1 > 0.0)) return false;
  *p_C0 = 0.5 * (d0 * f0 + (p_1in0 + d1 * f1_in0));
  return true;
}
}  // namespace

MapPointSystem::MapPointSystem(const MapPointOptions& opt, const UpdaterOptions& updater)
    : opt_(opt),
      upd_opt_(updater),
      linearizer_(updater),
      triangulator_(updater.triangulator),
      chi2_(updater.chi2_probability, 64),
      map_(opt.map),
      selector_(opt.selection),
      manager_(opt.management) {}

void MapPointSystem::removePoint(State& s, uint64_t id) {
  s.marginalizeMapPoint(id);
  last_seen_.erase(id);
  if (opt_.keep_history)
    if (const voxelmap::MapPoint* m = map_.find(id))
      history_.push_back({id, m->p_FinG, m->observations, m->host_time, s.imu.t, s.imu.T_ItoG()});
  map_.remove(id);
}

const StereoUv* MapPointSystem::currentObs(uint64_t id) const {
  auto it = std::lower_bound(current_.begin(), current_.end(), id,
                             [](const auto& e, uint64_t v) { return e.first < v; });
  return it != current_.end() && it->first == id ? &it->second : nullptr;
}

void MapPointSystem::rebucket(const State& s) {
  for (const auto& [id, mp] : s.map_points) map_.move(id, mp.p_FinG);
}

void MapPointSystem::beginFrame(State& s, double t_cam, const std::vector<FeatureObservation>& obs,
                                std::vector<uint64_t>* observed) {
  const Clock::time_point c0 = Clock::now();
  double filter_s = 0.0;
  t_cam_ = t_cam;
  // This frame's observations by id: a sorted vector reused from frame to frame (a std::map
  // here allocated a node per feature, ~250 per frame, on the voxel module's clock).
  current_.clear();
  for (const FeatureObservation& o : obs) {
    StereoUv so;
    so.uv[o.cam] = o.uv;
    so.has[o.cam] = true;
    current_.emplace_back(o.id, so);
  }
  std::stable_sort(current_.begin(), current_.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  std::size_t w = 0;
  for (std::size_t r = 0; r < current_.size(); ++r) {
    if (w > 0 && current_[w - 1].first == current_[r].first) {
      for (int c = 0; c < 2; ++c)
        if (current_[r].second.has[c]) {
          current_[w - 1].second.uv[c] = current_[r].second.uv[c];
          current_[w - 1].second.has[c] = true;
        }
      continue;
    }
    current_[w++] = current_[r];
  }
  current_.resize(w);
  observed->clear();
  std::vector<uint64_t> lost;
  std::vector<std::pair<double, uint64_t>> dormant;  // (last seen, id)
  for (const auto& [id, mp] : s.map_points) {
    const StereoUv* it = currentObs(id);
    auto seen = last_seen_.try_emplace(id, t_cam).first;
    if (!it) {
      if (opt_.max_dormant == 0 || t_cam - seen->second > opt_.max_dormant_time)
        lost.push_back(id);
      else
        dormant.emplace_back(seen->second, id);
      continue;
    }
    // Seen after at least one frame without: the track came back to its point.
    if (seen->second < t_cam_prev_) ++stats_.reobserved;
    seen->second = t_cam;
    observed->push_back(id);
    if (voxelmap::MapPoint* m = map_.find(id)) m->observations += it->count();
  }
  t_cam_prev_ = t_cam;
  for (uint64_t id : lost) {
    const Clock::time_point m0 = Clock::now();
    removePoint(s, id);
    filter_s += since(m0);
    ++stats_.marginalized_lost;
  }
  // Over the dormant budget: the longest unseen leave (ties by id, so the order is fixed).
  std::sort(dormant.begin(), dormant.end());
  const std::size_t excess =
      dormant.size() - std::min(dormant.size(), static_cast<std::size_t>(opt_.max_dormant));
  for (std::size_t i = 0; i < excess; ++i) {
    const Clock::time_point m0 = Clock::now();
    removePoint(s, dormant[i].second);
    filter_s += since(m0);
    ++stats_.evicted_dormant;
  }
  stats_.in_state = static_cast<int>(s.map_points.size());
  stats_.dormant = static_cast<int>(dormant.size() - excess);
  voxel_s_ = since(c0) - filter_s;
}

std::vector<uint64_t> MapPointSystem::registrationCandidates(const State& s,
                                                             const FeatureDatabase& db,
                                                             double t_cam, double t_oldest) const {
  // max_in_state bounds the points seen in this frame; dormant ones have their own budget.
  int seen_now = 0;
  for (const auto& [id, mp] : s.map_points) seen_now += currentObs(id) != nullptr ? 1 : 0;
  const int room = opt_.max_in_state - seen_now;
  if (room <= 0) return {};
  std::vector<std::pair<int, uint64_t>> ranked;
  for (const auto& [id, f] : db.tracks())
    if (f.obs.count(t_cam) && f.obs.count(t_oldest) && !s.map_points.count(id))
      ranked.emplace_back(-f.numMeasurements(), id);
  std::sort(ranked.begin(), ranked.end());
  std::vector<uint64_t> ids;
  for (std::size_t i = 0; i < ranked.size() && static_cast<int>(ids.size()) < room; ++i)
    ids.push_back(ranked[i].second);
  return ids;
}

UpdateStats MapPointSystem::selectAndUpdate(State& s, double t_cam) {
  UpdateStats us;
  auto cl = s.clones.find(t_cam);
  if (cl == s.clones.end() || s.map_points.empty()) return us;
  const Clock::time_point c0 = Clock::now();
  // Seeds: this frame's stereo correspondences in the global frame (updated pose), and the map
  // points it observes (Voxel-SVIO adds those too).
  const Pose T_C0toG = cl->second.T_ItoG * s.cam[0].T_CtoI;
  const Pose T_C1toC0 = s.cam[0].T_CtoI.inverse() * s.cam[1].T_CtoI;
  const Mat3 R_1to0 = T_C1toC0.R();
  seeds_.clear();
  for (const auto& [id, so] : current_) {
    auto mp = s.map_points.find(id);
    if (mp != s.map_points.end()) {
      seeds_.push_back(mp->second.p_FinG);
      continue;
    }
    if (!so.has[0] || !so.has[1]) continue;
    core::Vec3 f0, f1, p_C0;
    if (!s.cam[0].model.unproject(so.uv[0], &f0) || !s.cam[1].model.unproject(so.uv[1], &f1))
      continue;
    if (stereoPoint(f0, R_1to0 * f1, T_C1toC0.p, &p_C0)) seeds_.push_back(T_C0toG * p_C0);
  }
  voxelmap::Frustum fr;
  for (int c = 0; c < 2; ++c) {
    const Pose T_GtoC = (cl->second.T_ItoG * s.cam[c].T_CtoI).inverse();
    const core::Vec4& F = s.cam[c].model.intrinsics();
    fr.cam[c].R_GtoC = T_GtoC.R();
    fr.cam[c].p_GinC = T_GtoC.p;
    fr.cam[c].fx = F[0];
    fr.cam[c].fy = F[1];
    fr.cam[c].cx = F[2];
    fr.cam[c].cy = F[3];
    fr.cam[c].width = s.cam[c].model.width();
    fr.cam[c].height = s.cam[c].model.height();
  }
  fr.near = upd_opt_.triangulator.min_depth;
  fr.far = upd_opt_.triangulator.max_depth;
  auto usable = [&](const voxelmap::MapPoint& m) {
    return s.map_points.count(m.id) > 0 && currentObs(m.id) != nullptr;
  };
  selector_.select(map_, seeds_, fr, usable, &selected_, &stats_.last_selection);
  double voxel_s = since(c0);

  // Update with the selected points (eqs. 17-20): r = z - h(x, p_F) ~ H_x dx + H_f dp_F + n.
  Stack st;
  std::vector<uint64_t> failed;
  for (uint64_t id : selected_) {
    const MapPoint& mp = s.map_points.at(id);
    FeatureTrack f;
    f.id = id;
    f.obs[t_cam] = *currentObs(id);
    FeatureSystem sys;
    ++us.candidates;
    if (!linearizer_.linearize(s, f, mp.p_FinG, &sys)) {
      ++us.rejected_triangulation;  // behind a camera: counted with the geometric failures
      failed.push_back(id);
      continue;
    }
    std::vector<int> cols;
    for (const Block& b : sys.blocks) appendCols(b, &cols);
    appendCols(mp.block, &cols);
    Eigen::MatrixXd H(sys.H_x.rows(), sys.H_x.cols() + 3);
    H << sys.H_x, sys.H_f;
    Eigen::MatrixXd S = H * s.P(cols, cols) * H.transpose();
    S.diagonal().array() += upd_opt_.pixel_sigma * upd_opt_.pixel_sigma;
    const int dof = static_cast<int>(sys.r.rows());
    const double gamma = mahalanobis(S, sys.r);
    if (!(gamma <= upd_opt_.chi2_multiplier * chi2_(dof))) {
      ++us.rejected_chi2;
      ++stats_.points_rejected_chi2;
      failed.push_back(id);
      continue;
    }
    if (voxelmap::MapPoint* m = map_.find(id)) m->gate_failures = 0;
    st.add(H, cols, sys.r);
    ++us.used;
  }
  us.rows = st.rows;
  if (st.rows > 0) {
    Eigen::MatrixXd H;
    Eigen::VectorXd r;
    st.build(&H, &r);
    if (symmetricEkfUpdate(s, H, r, st.cols, upd_opt_.pixel_sigma)) {
      ++stats_.updates;
      stats_.points_used += us.used;
    } else {
      us.used = 0;
    }
  }
  const Clock::time_point c1 = Clock::now();
  for (uint64_t id : failed) {
    voxelmap::MapPoint* m = map_.find(id);
    if (m && ++m->gate_failures >= opt_.max_gate_failures) {
      removePoint(s, id);
      ++stats_.removed_gate;
    }
  }
  rebucket(s);
  voxel_s += since(c1);
  voxel_s_ += voxel_s;
  stats_.in_state = static_cast<int>(s.map_points.size());
  return us;
}

void MapPointSystem::registerNew(State& s, const FeatureDatabase& db,
                                 const std::vector<uint64_t>& ids, double t_cam) {
  if (ids.empty()) return;
  WindowCameras wc(s);
  Stack st;
  std::vector<voxelmap::Candidate> batch;
  const double s2 = upd_opt_.pixel_sigma * upd_opt_.pixel_sigma;
  for (uint64_t id : ids) {
    const FeatureTrack* f = db.find(id);
    if (!f) continue;
    ++stats_.init_candidates;
    Vec3 p;
    FeatureSystem sys;
    if (triangulator_.triangulate(s, wc, *f, &p) != TriangulationResult::kOk ||
        !linearizer_.linearize(s, *f, p, &sys) || sys.r.rows() < 4) {
      ++stats_.init_rejected_triangulation;
      continue;
    }
    const int m = static_cast<int>(sys.r.rows()), nx = static_cast<int>(sys.H_x.cols());
    std::vector<int> cols;
    for (const Block& b : sys.blocks) appendCols(b, &cols);
    // Q^T [H_f | H_x | r]: the first 3 rows fix the point, the rest do not involve it.
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(sys.H_f);
    Eigen::MatrixXd M(m, nx + 1);
    M << sys.H_x, sys.r;
    M.applyOnTheLeft(qr.householderQ().adjoint());
    const Eigen::Matrix3d R_f = qr.matrixQR().topLeftCorner<3, 3>().triangularView<Eigen::Upper>();
    const Eigen::MatrixXd H1 = M.topLeftCorner(3, nx), H2 = M.bottomLeftCorner(m - 3, nx);
    const Eigen::Vector3d r1 = M.topRightCorner<3, 1>();
    const Eigen::VectorXd r2 = M.bottomRightCorner(m - 3, 1);
    // Gate on the point-free rows: the test the update without map points would apply.
    const Eigen::MatrixXd P_cc = s.P(cols, cols);
    Eigen::MatrixXd S2 = H2 * P_cc * H2.transpose();
    S2.diagonal().array() += s2;
    const double gamma = mahalanobis(S2, r2);
    const Eigen::Vector3d diag = R_f.diagonal().cwiseAbs();
    if (!(gamma <= upd_opt_.chi2_multiplier * chi2_(m - 3)) ||
        !(diag.minCoeff() > 1e-9 * diag.maxCoeff())) {
      ++stats_.init_rejected_chi2;
      continue;
    }
    const Eigen::Matrix3d Rinv = R_f.inverse();
    Eigen::Matrix3d P_ff = Rinv * (H1 * P_cc * H1.transpose() + s2 * Eigen::Matrix3d::Identity()) *
                           Rinv.transpose();
    P_ff = 0.5 * (P_ff + P_ff.transpose()).eval();
    const Eigen::MatrixXd P_xf = -(s.P(Eigen::all, cols) * H1.transpose()) * Rinv.transpose();
    if (!s.addMapPoint(id, p + Rinv * r1, P_xf, P_ff)) continue;
    ++stats_.initialized;
    st.add(H2, cols, r2);
    batch.push_back({id, s.map_points.at(id).p_FinG, t_cam, f->numMeasurements()});
  }
  if (st.rows > 0) {
    Eigen::MatrixXd H;
    Eigen::VectorXd r;
    st.build(&H, &r);
    symmetricEkfUpdate(s, H, r, st.cols, upd_opt_.pixel_sigma);
  }
  // Management on the updated positions; a refused point leaves the state at once.
  const Clock::time_point c0 = Clock::now();
  for (auto& c : batch) c.p_FinG = s.map_points.at(c.id).p_FinG;
  std::vector<voxelmap::Decision> dec;
  std::vector<uint64_t> evicted;
  manager_.registerBatch(map_, batch, &dec, &evicted, &stats_.management);
  double voxel_s = since(c0);
  for (std::size_t i = 0; i < batch.size(); ++i) {
    if (dec[i] == voxelmap::Decision::kAccepted) {
      ++stats_.registered;
      last_seen_[batch[i].id] = t_cam;
    } else {
      s.marginalizeMapPoint(batch[i].id);
    }
  }
  for (uint64_t id : evicted) {
    s.marginalizeMapPoint(id);  // already out of the map (PointManager removed it)
    last_seen_.erase(id);
    ++stats_.removed_evicted;
  }
  const Clock::time_point c1 = Clock::now();
  rebucket(s);
  voxel_s += since(c1);
  voxel_s_ += voxel_s;
  stats_.in_state = static_cast<int>(s.map_points.size());
}

}  // namespace esvio::msckf
