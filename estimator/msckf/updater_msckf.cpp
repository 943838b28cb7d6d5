#include "estimator/msckf/updater_msckf.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <exception>
#include <map>
#include <thread>

#include "estimator/msckf/measurement.h"
#include "estimator/msckf/updater_gate.h"

namespace esvio::msckf {

std::string UpdaterOptions::validate() const {
  if (!(pixel_sigma > 0.0) || !std::isfinite(pixel_sigma)) return "pixel_sigma: must be > 0";
  if (!(chi2_probability > 0.0 && chi2_probability < 1.0))
    return "chi2_probability: must be in (0, 1)";
  if (!(chi2_multiplier > 0.0)) return "chi2_multiplier: must be > 0";
  if (max_features < 1) return "max_features: must be >= 1";
  if (min_clones < 1) return "min_clones: must be >= 1";
  if (threads < 1 || threads > 64) return "threads: must be in [1, 64]";
  const std::string e = triangulator.validate();
  if (!e.empty()) return "triangulator." + e;
  return "";
}

UpdaterMsckf::UpdaterMsckf(const UpdaterOptions& opt)
    : opt_(opt),
      triangulator_(opt.triangulator),
      chi2_(opt.chi2_probability, 500),
      ws_(std::make_shared<UpdaterWorkspace>()) {}

// A copy gets scratch of its own: two filters copied from one must not share (and race on) it.
UpdaterMsckf::UpdaterMsckf(const UpdaterMsckf& o)
    : opt_(o.opt_),
      triangulator_(o.triangulator_),
      chi2_(o.chi2_),
      ws_(std::make_shared<UpdaterWorkspace>()) {}

UpdaterMsckf& UpdaterMsckf::operator=(const UpdaterMsckf& o) {
  if (this != &o) {
    opt_ = o.opt_;
    triangulator_ = o.triangulator_;
    chi2_ = o.chi2_;
    ws_ = std::make_shared<UpdaterWorkspace>();
  }
  return *this;
}

namespace {
// Residual at the current clone estimate, Jacobians at its first estimate when FEJ is on.
bool projectClone(const State& s, const WindowCameras& wc, const WindowCameras::CloneFrames& fr,
                  int c, const Vec3& p_FinG, core::Vec2* uv, ProjectionJacobians* J) {
  const CameraState& cam = s.cam[c];
  const Clone& cl = *fr.clone;
  if (!s.options().fej)
    return projectFeature(fr.R_ItoG, cl.T_ItoG.p, wc.R_CtoI[c], cam, p_FinG, uv, J);
  core::Vec2 uv_fej;
  return projectFeature(fr.R_ItoG, cl.T_ItoG.p, wc.R_CtoI[c], cam, p_FinG, uv) &&
         projectFeature(fr.R_ItoG_fej, cl.T_ItoG_fej.p, wc.R_CtoI[c], cam, p_FinG, &uv_fej, J);
}
}  // namespace

namespace {

// Local column layout of a set of blocks (each block once, in the order added).
struct LocalLayout {
  std::vector<int> cols;        // local column -> state index
  std::map<int, int> local_of;  // block offset -> first local column
  void add(const Block& b) {
    if (!b.active() || local_of.count(b.offset)) return;
    local_of[b.offset] = static_cast<int>(cols.size());
    for (int k = 0; k < b.dim; ++k) cols.push_back(b.offset + k);
  }
};

// Update-local columns: every clone (6 each, first), then the calibration blocks.
LocalLayout windowLayout(const State& s) {
  LocalLayout lay;
  for (const auto& [t, cl] : s.clones) lay.add(cl.block);
  for (const CameraState& cam : s.cam) {
    lay.add(cam.extrinsics);
    lay.add(cam.intrinsics);
  }
  return lay;
}

bool linearizeSparse(const State& s, const WindowCameras& wc, const FeatureTrack& f,
                     const Vec3& p_FinG, const LocalLayout& lay, std::vector<ObsLin>* out) {
  out->clear();
  ProjectionJacobians J;
  for (const auto& [t, so] : f.obs) {
    const WindowCameras::CloneFrames* fr = wc.find(t);
    if (!fr) continue;
    const Clone* clone = fr->clone;
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      const CameraState& cam = s.cam[c];
      core::Vec2 uv;
      if (!projectClone(s, wc, *fr, c, p_FinG, &uv, &J)) return false;
      ObsLin o;
      o.r = so.uv[c] - uv;
      o.B = J.H_f;
      auto put = [&](const Block& b, const auto& Jb) {
        if (!b.active()) return;
        const int l0 = lay.local_of.at(b.offset);
        o.runs[o.nruns++] = ObsLin::Run{l0, o.n, b.dim};
        o.J.middleCols(o.n, b.dim) = Jb;
        o.n += b.dim;
      };
      put(clone->block, J.H_clone);
      put(cam.extrinsics, J.H_ext);
      put(cam.intrinsics, J.H_intr);
      out->push_back(o);
    }
  }
  return !out->empty();
}

}  // namespace

bool UpdaterMsckf::linearize(const State& s, const FeatureTrack& f, const Vec3& p_FinG,
                             FeatureSystem* sys) const {
  // Local column layout: the feature's blocks in the order met (clone, then that camera's
  // extrinsics and intrinsics), filled densely from the sparse linearisation.
  LocalLayout lay;
  std::vector<Block> blocks;
  auto addBlock = [&](const Block& b) {
    if (!b.active() || lay.local_of.count(b.offset)) return;
    lay.add(b);
    blocks.push_back(b);
  };
  for (const auto& [t, so] : f.obs) {
    auto it = s.clones.find(t);
    if (it == s.clones.end()) continue;
    addBlock(it->second.block);
    for (int c = 0; c < 2; ++c) {
      if (!so.has[c]) continue;
      addBlock(s.cam[c].extrinsics);
      addBlock(s.cam[c].intrinsics);
    }
  }
  std::vector<ObsLin> obs;
  if (!linearizeSparse(s, WindowCameras(s), f, p_FinG, lay, &obs)) return false;
  const int nrows = 2 * static_cast<int>(obs.size());
  sys->r.resize(nrows);
  sys->H_x = Eigen::MatrixXd::Zero(nrows, static_cast<int>(lay.cols.size()));
  sys->H_f.resize(nrows, 3);
  for (int k = 0; k < static_cast<int>(obs.size()); ++k) {
    const ObsLin& o = obs[k];
    sys->r.segment<2>(2 * k) = o.r;
    sys->H_f.middleRows<2>(2 * k) = o.B;
    for (int q = 0; q < o.nruns; ++q)
      sys->H_x.block(2 * k, o.runs[q].local, 2, o.runs[q].len) =
          o.J.middleCols(o.runs[q].packed, o.runs[q].len);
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

struct FeatureWork {
  enum Status { kOk, kRejectedTriangulation, kRejectedChi2 };
  std::vector<ObsLin> obs;
  Vec3 p_FinG = Vec3::Zero();
  Status status = kOk;
  int dof = 0;
};
struct UpdaterWorkspace {
  std::vector<FeatureWork> work;
  std::vector<GateScratch> gate;  // one per thread
  GatePrior prior;
  WindowCameras cameras;
  Eigen::MatrixXd P_cc_gate, U, V, Lambda, Pcx, Pcc, M, Ms, KZ;
  Eigen::VectorXd g;
  std::vector<ObsLin::Run> touched;
  std::vector<char> seen;
};

namespace {

// Lambda_ab += J_a^T J_b with the block sizes fixed at compile time (clone and extrinsic blocks
// have 6 columns, intrinsics 8).
template <int La, int Lb>
void addJtJ(Eigen::MatrixXd& Lambda, const ObsLin& o, const ObsLin::Run& a, const ObsLin::Run& b) {
  Lambda.block<La, Lb>(a.local, b.local).noalias() +=
      o.J.middleCols<La>(a.packed).transpose() * o.J.middleCols<Lb>(b.packed);
}
void addJtJ(Eigen::MatrixXd& Lambda, const ObsLin& o, const ObsLin::Run& a, const ObsLin::Run& b) {
  if (a.len == 6 && b.len == 6) return addJtJ<6, 6>(Lambda, o, a, b);
  if (a.len == 8 && b.len == 6) return addJtJ<8, 6>(Lambda, o, a, b);
  if (a.len == 6 && b.len == 8) return addJtJ<6, 8>(Lambda, o, a, b);
  if (a.len == 8 && b.len == 8) return addJtJ<8, 8>(Lambda, o, a, b);
  Lambda.block(a.local, b.local, a.len, b.len).noalias() +=
      o.J.middleCols(a.packed, a.len).transpose() * o.J.middleCols(b.packed, b.len);
}

// Lambda_ab -= W_a W_b^T (W: c x 3), block sizes fixed at compile time as in addJtJ.
template <int La, int Lb>
void subWWt(Eigen::MatrixXd& Lambda, const Eigen::MatrixXd& W, const ObsLin::Run& a,
            const ObsLin::Run& b) {
  Lambda.block<La, Lb>(a.local, b.local).noalias() -=
      W.block<La, 3>(a.local, 0) * W.block<Lb, 3>(b.local, 0).transpose();
}
void subWWt(Eigen::MatrixXd& Lambda, const Eigen::MatrixXd& W, const ObsLin::Run& a,
            const ObsLin::Run& b) {
  if (a.len == 6 && b.len == 6) return subWWt<6, 6>(Lambda, W, a, b);
  if (a.len == 8 && b.len == 6) return subWWt<8, 6>(Lambda, W, a, b);
  if (a.len == 6 && b.len == 8) return subWWt<6, 8>(Lambda, W, a, b);
  if (a.len == 8 && b.len == 8) return subWWt<8, 8>(Lambda, W, a, b);
  Lambda.block(a.local, b.local, a.len, b.len).noalias() -=
      W.middleRows(a.local, a.len) * W.middleRows(b.local, b.len).transpose();
}

// Adds one feature's nullspace-projected normal equations to Lambda, g (see the header), lower
// triangle of Lambda only (informationUpdate mirrors it). With B^T B = L_B L_B^T and
// W = (A^T B) L_B^-T, the rank-3 correction (A^T B)(B^T B)^-1 (B^T A) is W W^T and
// (A^T B)(B^T B)^-1 B^T r = W (L_B^-1 B^T r).
void accumulateInformation(const std::vector<ObsLin>& obs, UpdaterWorkspace& w) {
  Eigen::MatrixXd& Lambda = w.Lambda;
  Eigen::VectorXd& g = w.g;
  Eigen::MatrixXd& U = w.U;  // A^T B, then W
  U.setZero(Lambda.rows(), 3);
  Eigen::Matrix3d BtB = Eigen::Matrix3d::Zero();
  Vec3 Btr = Vec3::Zero();
  std::vector<ObsLin::Run>& blocks = w.touched;  // the feature's blocks, each once
  blocks.clear();
  w.seen.assign(Lambda.rows(), 0);
  for (const ObsLin& o : obs) {
    for (int q = 0; q < o.nruns; ++q) {
      const ObsLin::Run& a = o.runs[q];
      if (!w.seen[a.local]) {
        w.seen[a.local] = 1;
        blocks.push_back(a);
      }
      const auto Ja = o.J.middleCols(a.packed, a.len);
      g.segment(a.local, a.len).noalias() += Ja.transpose() * o.r;
      U.middleRows(a.local, a.len).noalias() += Ja.transpose() * o.B;
      for (int p = 0; p < o.nruns; ++p) {
        const ObsLin::Run& b = o.runs[p];
        if (b.local <= a.local) addJtJ(Lambda, o, a, b);
      }
    }
    BtB.noalias() += o.B.transpose() * o.B;
    Btr.noalias() += o.B.transpose() * o.r;
  }
  const Eigen::LLT<Eigen::Matrix3d> llt(BtB);
  if (llt.info() == Eigen::Success) {
    llt.matrixU().solveInPlace<Eigen::OnTheRight>(U);  // U <- U L_B^-T (L_B^T = matrixU)
    // Lambda -= W W^T over the touched blocks only (W vanishes elsewhere), lower triangle.
    for (const ObsLin::Run& a : blocks)
      for (const ObsLin::Run& b : blocks)
        if (b.local <= a.local) subWWt(Lambda, U, a, b);
    g.noalias() -= U * llt.matrixL().solve(Btr);
    return;
  }
  // B^T B not numerically positive definite (the feature is fixed by too few rays): the
  // pseudo-inverse-free form of the original derivation.
  const Eigen::Matrix3d BtB_inv = BtB.ldlt().solve(Eigen::Matrix3d::Identity());
  w.V.noalias() = U * BtB_inv;
  Lambda.triangularView<Eigen::Lower>() -= w.V * U.transpose();
  g.noalias() -= w.V * Btr;
}

// EKF update from the compressed normal equations (symmetric form of the header; LU form of the
// push-through identity if P_cc is not numerically positive definite).
bool informationUpdate(State& s, const std::vector<int>& cols, double sigma, UpdaterWorkspace& w) {
  const int c = static_cast<int>(cols.size());
  const double s2 = sigma * sigma;
  Eigen::MatrixXd& Lambda = w.Lambda;
  Lambda.triangularView<Eigen::StrictlyUpper>() = Lambda.transpose();  // accumulated: lower only
  w.Pcx = s.P(cols, Eigen::all);                                       // c x n
  w.Pcc = w.Pcx(Eigen::all, cols);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> Lcc(w.Pcc);  // in place: w.Pcc holds L
  Eigen::VectorXd dx;
  if (Lcc.info() == Eigen::Success) {
    Eigen::MatrixXd& L = w.Pcc;
    L.triangularView<Eigen::StrictlyUpper>().setZero();
    Eigen::MatrixXd& Z = w.Pcx;  // Z = L^-1 P_cx, in place
    L.triangularView<Eigen::Lower>().solveInPlace(Z);
    // M = L^T Lambda L (triangular products: L is lower triangular)
    w.KZ.noalias() = Lambda * L.triangularView<Eigen::Lower>();
    w.M.noalias() = L.triangularView<Eigen::Lower>().transpose() * w.KZ;
    w.Ms = w.M;
    w.Ms.diagonal().array() += s2;
    Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(w.Ms);
    if (llt.info() != Eigen::Success) return false;
    Eigen::VectorXd y = L.transpose() * w.g;
    llt.solveInPlace(y);
    dx = Z.transpose() * y;
    llt.solveInPlace(w.M);  // (M + s^2 I)^-1 M
    w.KZ.noalias() = w.M * Z;
    // Z^T (M + s^2 I)^-1 M Z is symmetric: form its lower triangle only and mirror it.
    s.P.triangularView<Eigen::Lower>() -= Z.transpose() * w.KZ;
    s.P.triangularView<Eigen::StrictlyUpper>() = s.P.transpose();
  } else {
    const Eigen::MatrixXd P_cc = w.Pcx(Eigen::all, cols);
    Eigen::MatrixXd W = Lambda * P_cc;
    W.diagonal().array() += s2;
    Eigen::PartialPivLU<Eigen::MatrixXd> lu(W);
    Eigen::MatrixXd rhs(c, c + 1);
    rhs << w.g, Lambda;
    const Eigen::MatrixXd X = lu.solve(rhs);
    if (!X.allFinite()) return false;
    dx = w.Pcx.transpose() * X.col(0);
    s.P.noalias() -= w.Pcx.transpose() * (X.rightCols(c) * w.Pcx);
    s.P = 0.5 * (s.P + s.P.transpose()).eval();
  }
  if (!dx.allFinite()) return false;
  s.boxplus(dx);
  return true;
}

}  // namespace

bool UpdaterMsckf::gateStatistic(const State& s, const FeatureTrack& f, const Vec3& p_FinG,
                                 GateMethod method, double* gamma, int* dof) const {
  const LocalLayout lay = windowLayout(s);
  std::vector<ObsLin> obs;
  if (!linearizeSparse(s, WindowCameras(s), f, p_FinG, lay, &obs) || 2 * obs.size() <= 3)
    return false;
  const Eigen::MatrixXd P_cc = s.P(lay.cols, lay.cols);
  const double sigma2 = opt_.pixel_sigma * opt_.pixel_sigma;
  GateScratch gs;
  if (method == GateMethod::kDense) return gateDistance(obs, P_cc, sigma2, gs, gamma, dof);
  GatePrior prior;
  prior.compute(P_cc, 6 * static_cast<int>(s.clones.size()));
  if (!prior.ok) return false;
  return gateDistanceFast(obs, prior, sigma2, gs, gamma, dof);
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
  if (cands.empty()) return st;

  const LocalLayout lay = windowLayout(s);
  const int c = static_cast<int>(lay.cols.size());
  ws_->P_cc_gate = s.P(lay.cols, lay.cols);
  const Eigen::MatrixXd& P_cc = ws_->P_cc_gate;
  ws_->prior.compute(P_cc, 6 * static_cast<int>(s.clones.size()));
  const GatePrior& prior = ws_->prior;
  WindowCameras& wc = ws_->cameras;
  wc.build(s);
  const double sigma2 = opt_.pixel_sigma * opt_.pixel_sigma;
  const bool qr = opt_.compression == Compression::kQr;

  UpdaterWorkspace& w = *ws_;
  // Per feature (independent, in parallel): triangulate, linearise, gate. The results are then
  // combined in candidate order, so the update is bit-identical for any thread count.
  const int nf = static_cast<int>(cands.size());
  const int nthreads = std::max(1, std::min(opt_.threads, nf / 8));
  if (static_cast<int>(w.work.size()) < nf) w.work.resize(nf);
  if (static_cast<int>(w.gate.size()) < nthreads) w.gate.resize(nthreads);
  auto process = [&](int i0, int i1, GateScratch& gs) {
    for (int i = i0; i < i1; ++i) {
      FeatureWork& fw = w.work[i];
      fw.status = FeatureWork::kOk;
      if (triangulator_.triangulate(s, wc, *cands[i].f, &fw.p_FinG) != TriangulationResult::kOk ||
          !linearizeSparse(s, wc, *cands[i].f, fw.p_FinG, lay, &fw.obs) || 2 * fw.obs.size() <= 3) {
        fw.status = FeatureWork::kRejectedTriangulation;
        continue;
      }
      // Mahalanobis gate (eqs. 12-13, residual after nullspace projection): gamma < chi2_95(dof).
      double gamma = 0.0;
      const bool gate_ok = prior.ok ? gateDistanceFast(fw.obs, prior, sigma2, gs, &gamma, &fw.dof)
                                    : gateDistance(fw.obs, P_cc, sigma2, gs, &gamma, &fw.dof);
      if (!gate_ok || gamma > opt_.chi2_multiplier * chi2_(fw.dof))
        fw.status = FeatureWork::kRejectedChi2;
    }
  };
  if (nthreads == 1) {
    process(0, nf, w.gate[0]);
  } else {
    // An exception (e.g. bad_alloc) must not escape a worker (std::terminate): each worker keeps
    // its own, and the first one is rethrown here once all have joined.
    std::vector<std::exception_ptr> errors(nthreads);
    auto guarded = [&](int k, int i0, int i1) {
      try {
        process(i0, i1, w.gate[k]);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    };
    std::vector<std::thread> pool;
    for (int k = 1; k < nthreads; ++k)
      pool.emplace_back(guarded, k, k * nf / nthreads, (k + 1) * nf / nthreads);
    guarded(0, 0, nf / nthreads);
    for (std::thread& th : pool) th.join();
    for (const std::exception_ptr& e : errors)
      if (e) std::rethrow_exception(e);
  }

  if (!qr) {
    w.Lambda.setZero(c, c);
    w.g.setZero(c);
  }
  std::vector<FeatureSystem> systems;  // kQr only
  for (int i = 0; i < nf; ++i) {
    const FeatureWork& fw = w.work[i];
    if (fw.status == FeatureWork::kRejectedTriangulation) {
      ++st.rejected_triangulation;
      continue;
    }
    if (fw.status == FeatureWork::kRejectedChi2) {
      ++st.rejected_chi2;
      continue;
    }
    st.rows += fw.dof;
    ++st.used;
    if (!qr) {
      accumulateInformation(fw.obs, w);
      continue;
    }
    FeatureSystem sys;
    if (!linearize(s, *cands[i].f, fw.p_FinG, &sys) || !nullspaceProject(&sys)) {
      --st.used;  // cannot happen after linearizeSparse succeeded; kept for safety
      st.rows -= fw.dof;
      ++st.rejected_triangulation;
      continue;
    }
    systems.push_back(std::move(sys));
  }
  if (st.used == 0) return st;
  if (!qr) {
    if (!informationUpdate(s, lay.cols, opt_.pixel_sigma, w)) st.used = 0;
    return st;
  }

  // Reference path: stack into the union of involved blocks (sorted by offset).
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
  // One QR of [H r] suffices: its R factor is [T, Q1^T r; 0, |Q2^T r|], whose first c rows are
  // the compressed system (the noise stays sigma^2 I under the orthonormal Q).
  const int nc = static_cast<int>(cols.size());
  if (rows > nc) {
    Eigen::MatrixXd M(rows, nc + 1);
    M << H, r;
    Eigen::HouseholderQR<Eigen::Ref<Eigen::MatrixXd>> hqr(M);  // in place
    H = M.topLeftCorner(nc, nc).triangularView<Eigen::Upper>();
    r = M.topRightCorner(nc, 1);
  }
  if (!ekfUpdate(s, H, r, cols, opt_.pixel_sigma)) st.used = 0;
  return st;
}

}  // namespace esvio::msckf
