#include "estimator/msckf/updater_msckf.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>

#include "estimator/msckf/measurement.h"

namespace esvio::msckf {

std::string UpdaterOptions::validate() const {
  if (!(pixel_sigma > 0.0) || !std::isfinite(pixel_sigma)) return "pixel_sigma: must be > 0";
  if (!(chi2_probability > 0.0 && chi2_probability < 1.0))
    return "chi2_probability: must be in (0, 1)";
  if (!(chi2_multiplier > 0.0)) return "chi2_multiplier: must be > 0";
  if (max_features < 1) return "max_features: must be >= 1";
  if (min_clones < 1) return "min_clones: must be >= 1";
  const std::string e = triangulator.validate();
  if (!e.empty()) return "triangulator." + e;
  return "";
}

UpdaterMsckf::UpdaterMsckf(const UpdaterOptions& opt)
    : opt_(opt), triangulator_(opt.triangulator), chi2_(opt.chi2_probability, 500) {}

bool UpdaterMsckf::linearize(const State& s, const FeatureTrack& f, const Vec3& p_FinG,
                             FeatureSystem* sys) const {
  // Local column layout: clones first (in time order), then per-camera extrinsics/intrinsics.
  std::vector<Block> blocks;
  std::map<int, int> col_of;  // global offset -> local column
  int ncols = 0;
  auto addBlock = [&](const Block& b) {
    if (!b.active() || col_of.count(b.offset)) return;
    col_of[b.offset] = ncols;
    ncols += b.dim;
    blocks.push_back(b);
  };
  int nrows = 0;
  for (const auto& [t, so] : f.obs) {
    auto it = s.clones.find(t);
    if (it == s.clones.end()) continue;
    addBlock(it->second.block);
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      addBlock(s.cam[c].extrinsics);
      addBlock(s.cam[c].intrinsics);
      nrows += 2;
    }
  }
  if (nrows == 0) return false;
  sys->r.resize(nrows);
  sys->H_x = Eigen::MatrixXd::Zero(nrows, ncols);
  sys->H_f.resize(nrows, 3);
  int row = 0;
  ProjectionJacobians J;
  for (const auto& [t, so] : f.obs) {
    auto it = s.clones.find(t);
    if (it == s.clones.end()) continue;
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      const CameraState& cam = s.cam[c];
      core::Vec2 uv;
      if (!projectFeature(it->second.T_ItoG, cam, p_FinG, &uv, &J)) return false;
      sys->r.segment<2>(row) = so.uv[c] - uv;
      sys->H_x.block<2, 6>(row, col_of[it->second.block.offset]) = J.H_clone;
      if (cam.extrinsics.active())
        sys->H_x.block<2, 6>(row, col_of[cam.extrinsics.offset]) = J.H_ext;
      if (cam.intrinsics.active())
        sys->H_x.block<2, 8>(row, col_of[cam.intrinsics.offset]) = J.H_intr;
      sys->H_f.block<2, 3>(row, 0) = J.H_f;
      row += 2;
    }
  }
  sys->blocks = std::move(blocks);
  return true;
}

bool UpdaterMsckf::nullspaceProject(FeatureSystem* sys) {
  const int m = static_cast<int>(sys->H_f.rows());
  if (m <= 3) return false;
  // H_f = Q [R; 0]; the last m-3 columns of Q span the left nullspace of H_f.
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(sys->H_f);
  Eigen::MatrixXd M(m, sys->H_x.cols() + 1);
  M << sys->H_x, sys->r;
  M.applyOnTheLeft(qr.householderQ().adjoint());
  sys->H_x = M.bottomLeftCorner(m - 3, sys->H_x.cols());
  sys->r = M.bottomRightCorner(m - 3, 1);
  sys->H_f.resize(0, 3);
  return true;
}

bool UpdaterMsckf::ekfUpdate(State& s, const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                             const std::vector<int>& cols, double sigma) {
  const int n = s.dim();
  const int m = static_cast<int>(H.rows());
  if (m == 0) return true;
  const Eigen::MatrixXd P_xc = s.P(Eigen::all, cols);  // n x c
  const Eigen::MatrixXd PHt = P_xc * H.transpose();    // n x m
  Eigen::MatrixXd S = H * PHt(cols, Eigen::all);       // m x m
  S.diagonal().array() += sigma * sigma;
  Eigen::LLT<Eigen::MatrixXd> llt(S);
  if (llt.info() != Eigen::Success) return false;
  // K = PHt S^-1;  P <- P - K S K^T = P - PHt S^-1 PHt^T (eq. 14 in the symmetric form).
  const Eigen::MatrixXd KT = llt.solve(PHt.transpose());  // m x n
  const Eigen::VectorXd dx = KT.transpose() * r;
  s.P.noalias() -= PHt * KT;
  s.P = 0.5 * (s.P + s.P.transpose()).eval();
  (void)n;
  s.boxplus(dx);
  return true;
}

UpdateStats UpdaterMsckf::update(State& s, const FeatureDatabase& db,
                                 const std::vector<uint64_t>& candidates,
                                 std::vector<uint64_t>* attempted) const {
  UpdateStats st;
  // Rank by co-visibility: number of window clones that observe the feature (ties: more
  // measurements, then id, so the choice is deterministic).
  struct Cand {
    const FeatureTrack* f;
    int clones;
    int meas;
  };
  std::vector<Cand> cands;
  for (uint64_t id : candidates) {
    const FeatureTrack* f = db.find(id);
    if (!f) continue;
    int nc = 0, nm = 0;
    for (const auto& [t, so] : f->obs)
      if (s.clones.count(t)) {
        ++nc;
        nm += so.count();
      }
    if (nc < opt_.min_clones || nm < 4) continue;
    cands.push_back({f, nc, nm});
  }
  st.candidates = static_cast<int>(cands.size());
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) {
    if (a.clones != b.clones) return a.clones > b.clones;
    if (a.meas != b.meas) return a.meas > b.meas;
    return a.f->id < b.f->id;
  });
  if (static_cast<int>(cands.size()) > opt_.max_features) cands.resize(opt_.max_features);
  if (attempted) {
    attempted->clear();
    for (const Cand& c : cands) attempted->push_back(c.f->id);
  }

  std::vector<FeatureSystem> systems;
  const double sigma2 = opt_.pixel_sigma * opt_.pixel_sigma;
  for (const Cand& c : cands) {
    Vec3 p_FinG;
    if (triangulator_.triangulate(s, *c.f, &p_FinG) != TriangulationResult::kOk) {
      ++st.rejected_triangulation;
      continue;
    }
    FeatureSystem sys;
    if (!linearize(s, *c.f, p_FinG, &sys) || !nullspaceProject(&sys)) {
      ++st.rejected_triangulation;
      continue;
    }
    // Mahalanobis gate: r^T (H P H^T + sigma^2 I)^-1 r < chi2_95(dof).
    std::vector<int> idx;
    for (const Block& b : sys.blocks)
      for (int k = 0; k < b.dim; ++k) idx.push_back(b.offset + k);
    Eigen::MatrixXd S = sys.H_x * s.P(idx, idx) * sys.H_x.transpose();
    S.diagonal().array() += sigma2;
    const double gamma = sys.r.dot(S.llt().solve(sys.r));
    const int dof = static_cast<int>(sys.r.size());
    if (!std::isfinite(gamma) || gamma > opt_.chi2_multiplier * chi2_(dof)) {
      ++st.rejected_chi2;
      continue;
    }
    systems.push_back(std::move(sys));
  }
  if (systems.empty()) return st;

  // Stack into the union of involved blocks (sorted by offset).
  std::map<int, int> dims;
  for (const auto& sys : systems)
    for (const Block& b : sys.blocks) dims[b.offset] = b.dim;
  std::map<int, int> col_of;
  std::vector<int> cols;
  for (const auto& [o, d] : dims) {
    col_of[o] = static_cast<int>(cols.size());
    for (int k = 0; k < d; ++k) cols.push_back(o + k);
  }
  int rows = 0;
  for (const auto& sys : systems) rows += static_cast<int>(sys.r.size());
  Eigen::MatrixXd H = Eigen::MatrixXd::Zero(rows, cols.size());
  Eigen::VectorXd r(rows);
  int row = 0;
  for (const auto& sys : systems) {
    const int m = static_cast<int>(sys.r.size());
    int lc = 0;
    for (const Block& b : sys.blocks) {
      H.block(row, col_of[b.offset], m, b.dim) = sys.H_x.middleCols(lc, b.dim);
      lc += b.dim;
    }
    r.segment(row, m) = sys.r;
    row += m;
  }
  st.rows = rows;
  st.used = static_cast<int>(systems.size());
  // Measurement compression: with H = Q [T; 0], only the first c rows of Q^T [H r] carry
  // information (the noise stays sigma^2 I under the orthonormal Q).
  const int c = static_cast<int>(cols.size());
  // One QR of [H r] suffices: its R factor is [T, Q1^T r; 0, |Q2^T r|], whose first c rows are
  // the compressed system (the last row only holds the residual norm of the discarded part).
  if (rows > c) {
    Eigen::MatrixXd M(rows, c + 1);
    M << H, r;
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> qr(M);  // in place
    H = M.topLeftCorner(c, c).triangularView<Eigen::Upper>();
    r = M.topRightCorner(c, 1);
  }
  if (!ekfUpdate(s, H, r, cols, opt_.pixel_sigma)) st.used = 0;
  return st;
}

}  // namespace esvio::msckf
