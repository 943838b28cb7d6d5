#include "estimator/msckf/updater_gate.h"

#include <Eigen/Dense>
#include <cmath>

namespace esvio::msckf {

void GatePrior::compute(const Eigen::MatrixXd& P_cc, int n_clone_cols) {
  nc = n_clone_cols;
  nx = static_cast<int>(P_cc.rows()) - nc;
  ok = false;
  P_cgx = P_cc.topLeftCorner(nc, nc);
  if (nx == 0) {
    ok = true;
    return;
  }
  L_x = P_cc.bottomRightCorner(nx, nx);
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(L_x);  // in place
  if (llt.info() != Eigen::Success) return;
  L_x.triangularView<Eigen::StrictlyUpper>().setZero();
  // F^T = L_x^-1 P_xc.
  Eigen::MatrixXd Ft = P_cc.bottomLeftCorner(nx, nc);
  L_x.triangularView<Eigen::Lower>().solveInPlace(Ft);
  F = Ft.transpose();
  P_cgx.noalias() -= F * Ft;
  ok = true;
}

namespace {

// Cholesky factorisation of the leading n x n block of S (n = S.cols(), S.rows() >= n) in place,
// lower triangle only: the unblocked left-looking column algorithm, column j from
//   L_jj = sqrt(S_jj - |L_j,0:j|^2),  L_{j+1:,j} = (S_{j+1:,j} - L_{j+1:,0:j} L_j,0:j^T) / L_jj.
// Rows below n are carried along as a border: for S = [S0; C] they end as C L^-T, which is what
// a Cholesky factorisation of [S0 C^T; C *] would put there, i.e. (L^-1 C^T)^T, so one pass also
// does the forward substitution of C^T. For the ~30-45 rows of one feature's gate this is ~2x
// faster than Eigen's blocked LLT plus a triangular solve (measured at 33 + 4 rows), whose
// 8-column panels spend more in packing for the matrix products than in arithmetic.
bool choleskyBorderedInPlace(Eigen::MatrixXd& S) {
  const Eigen::Index n = S.cols(), rows = S.rows();
  for (Eigen::Index j = 0; j < n; ++j) {
    const double d = S(j, j) - S.row(j).head(j).squaredNorm();
    if (!(d > 0.0)) return false;
    const double ljj = std::sqrt(d);
    S(j, j) = ljj;
    const Eigen::Index rest = rows - j - 1;
    S.col(j).tail(rest).noalias() -= S.bottomLeftCorner(rest, j) * S.row(j).head(j).transpose();
    S.col(j).tail(rest) /= ljj;
  }
  return true;
}

// Left null vector w (|w| = 1) of a 4 x 3 matrix B by cofactors: w_i = (-1)^i det(B without row
// i), so w^T b = det([b B]) = 0 for every column b of B. False when B is (numerically) of rank < 3.
bool leftNullVector(const Eigen::Matrix<double, 4, 3>& B, Eigen::Vector4d* w) {
  for (int i = 0; i < 4; ++i) {
    Eigen::Matrix3d Bi;
    for (int r = 0, k = 0; r < 4; ++r)
      if (r != i) Bi.row(k++) = B.row(r);
    (*w)(i) = (i % 2 ? -1.0 : 1.0) * Bi.determinant();
  }
  const double n = w->norm();
  const double scale = B.squaredNorm() * B.norm();  // |B|_F^3 >= |w|
  if (!(n > 1e-10 * scale)) return false;
  *w /= n;
  return true;
}

}  // namespace

// Mahalanobis distance of the nullspace-projected residual (see the header for the identity)
// and its degrees of freedom; false when S is not positive definite.
bool gateDistance(const std::vector<ObsLin>& obs, const Eigen::MatrixXd& P_cc, double sigma2,
                  GateScratch& w, double* gamma, int* dof) {
  const int m = static_cast<int>(obs.size());
  const int rows = 2 * m;
  const int c = static_cast<int>(P_cc.rows());
  // Tt = P_cc A^T (= (A P_cc)^T, P_cc symmetric), using the block sparsity of A: each
  // observation touches <= 3 contiguous column runs.
  Eigen::MatrixXd& Tt = w.T;
  Tt.resize(c, rows);
  for (int k = 0; k < m; ++k) {
    const ObsLin& o = obs[k];
    auto dst = Tt.middleCols<2>(2 * k);
    dst.setZero();
    for (int q = 0; q < o.nruns; ++q) {
      const ObsLin::Run& ru = o.runs[q];
      // lazyProduct: tiny inner dimension (6 or 8), GEMM packing would cost more than the math.
      dst.noalias() += P_cc.middleCols(ru.local, ru.len)
                           .lazyProduct(o.J.middleCols(ru.packed, ru.len).transpose());
    }
  }
  // S = A Tt, block by block (symmetric: the upper triangle of 2x2 blocks is mirrored).
  Eigen::MatrixXd& S = w.S;
  S.resize(rows, rows);
  for (int l = 0; l < m; ++l) {
    const ObsLin& o = obs[l];
    for (int k = 0; k <= l; ++k) {
      Eigen::Matrix2d Slk = Eigen::Matrix2d::Zero();
      for (int q = 0; q < o.nruns; ++q) {
        const ObsLin::Run& ru = o.runs[q];
        Slk.noalias() +=
            o.J.middleCols(ru.packed, ru.len).lazyProduct(Tt.block(ru.local, 2 * k, ru.len, 2));
      }
      S.block<2, 2>(2 * l, 2 * k) = Slk;
      S.block<2, 2>(2 * k, 2 * l) = Slk.transpose();
    }
  }
  S.diagonal().array() += sigma2;
  Eigen::LLT<Eigen::Ref<Eigen::MatrixXd>> llt(S);  // in place
  if (llt.info() != Eigen::Success) return false;
  Eigen::MatrixXd& RB = w.RB;  // [r B], then S^-1 [r B]
  RB.resize(rows, 4);
  for (int k = 0; k < m; ++k) {
    RB.block<2, 1>(2 * k, 0) = obs[k].r;
    RB.block<2, 3>(2 * k, 1) = obs[k].B;
  }
  Eigen::MatrixXd& SRB = w.SRB;
  SRB = RB;
  llt.solveInPlace(SRB);
  const Eigen::Matrix4d G = RB.transpose() * SRB;  // [r B]^T S^-1 [r B]
  const Eigen::Matrix3d BSB = G.bottomRightCorner<3, 3>();
  const Vec3 BSr = G.block<3, 1>(1, 0);
  *gamma = G(0, 0) - BSr.dot(BSB.ldlt().solve(BSr));
  *dof = rows - 3;
  return std::isfinite(*gamma);
}

// The same statistic as gateDistance, built from the block structure of A (the paper's H_x of
// one feature). Every observation row pair touches one clone block (6 columns) and, with online
// calibration, the extrinsic/intrinsic blocks of its camera. With the split prior of GatePrior,
//   A P A^T = A_c P_c|x A_c^T + G G^T,   G = (A_c F + A_x L_x)   (2m x nx),
// where A_c, A_x are the clone and calibration columns of A: substitute P from GatePrior and
// collect terms, A_c (F L_x^T) A_x^T + ... = (A_c F)(A_x L_x)^T + .... The clone term is formed
// per pair of clones from 6x6 blocks of P_c|x and the <= 4 x 6 clone Jacobians of each clone's
// rows, the calibration term as one rank-nx update. Only the lower triangle of S is formed (the
// Cholesky factorisation reads no more). Flops per feature (11 clones, both cameras): ~16k for
// the clone term instead of ~60k for P_cc A^T and A (P_cc A^T) over all columns, and ~45k
// instead of ~190k for the calibration term with 28 calibration columns.
//
// Without calibration columns a stereo pair of rows is reduced from 4 to 3 rows first: both
// cameras see the feature through its position in the clone's IMU frame (measurement.h:
// H_clone = H_pi [p_FinI]x | -H_pi R_ItoG^T, H_f = H_pi R_ItoG^T with H_pi = d uv / d p_FinI), so
// the clone and feature columns of the pair's 4 rows lie in the 3-dimensional range of
// [H_pi(cam 0); H_pi(cam 1)] = range(B_pair) (R_ItoG is invertible). With w the unit left null
// vector of B_pair and the Householder reflection Q = I - 2 v v^T / v^T v, v = w + sign(w_3) e_3,
// (Q orthogonal and symmetric, Q w = -sign(w_3) e_3), the last row of Q [A r B] is
// -sign(w_3) (0, w^T r, 0): rotating the rows by Q keeps the noise s^2 I and makes S block
// diagonal with s^2 for that row, so it adds (w^T r)^2 / s^2 to the statistic and leaves S.
// Same statistic, same dof (2m - 3), 3 rows of S per stereo clone instead of 4 (Cholesky ~2.4x
// cheaper). The null vector is taken from B because range(A_clone) = range(B) holds exactly in
// the model, whereas A's columns span it only up to the round-off of the Jacobians.
bool gateDistanceFast(const std::vector<ObsLin>& obs, const GatePrior& pr, double sigma2,
                      GateScratch& w, double* gamma, int* dof) {
  const int m = static_cast<int>(obs.size());
  std::vector<CloneRows>& groups = w.groups;
  groups.clear();
  for (int k = 0; k < m; ++k) {
    const ObsLin& o = obs[k];
    // The clone block is always the first run of an observation (linearizeSparse).
    const int local = o.runs[0].local;
    if (groups.empty() || groups.back().local != local || groups.back().nrows == 4) {
      groups.emplace_back();
      CloneRows& g = groups.back();
      g.local = local;
      g.A.setZero();
      g.RB.setZero();
    }
    CloneRows& g = groups.back();
    g.A.middleRows<2>(g.nrows) = o.J.leftCols<6>();
    g.RB.block<2, 1>(g.nrows, 0) = o.r;
    g.RB.block<2, 3>(g.nrows, 1) = o.B;
    g.nrows += 2;
  }
  double gamma_out = 0.0;  // from the rows that leave S
  int rows = 0;
  for (CloneRows& g : groups) {
    Eigen::Vector4d wn;
    if (pr.nx == 0 && g.nrows == 4 && leftNullVector(g.RB.rightCols<3>(), &wn)) {
      Eigen::Vector4d v = wn;
      v(3) += wn(3) >= 0.0 ? 1.0 : -1.0;
      const double beta = 2.0 / v.squaredNorm();
      Eigen::Matrix<double, 4, 10> X;
      X << g.A, g.RB;
      const Eigen::Matrix<double, 1, 10> vX = beta * (v.transpose() * X);
      X.noalias() -= v * vX;
      g.A.topRows<3>() = X.block<3, 6>(0, 0);
      g.RB.topRows<3>() = X.block<3, 4>(0, 6);
      gamma_out += X(3, 6) * X(3, 6);
      g.A.row(3).setZero();
      g.RB.row(3).setZero();
      g.nrows = 3;
    }
    g.row = rows;
    rows += g.nrows;
  }
  gamma_out /= sigma2;
  // S (rows x rows, lower triangle) with the border [r B]^T below it.
  Eigen::MatrixXd& S = w.S;
  S.resize(rows + 4, rows);
  const int ng = static_cast<int>(groups.size());
  for (int a = 0; a < ng; ++a) {
    const CloneRows& ga = groups[a];
    for (int b = 0; b <= a; ++b) {
      const CloneRows& gb = groups[b];
      const Eigen::Matrix<double, 6, 4> Y =
          pr.P_cgx.block<6, 6>(ga.local, gb.local) * gb.A.transpose();
      const Eigen::Matrix4d Sab = ga.A * Y;
      S.block(ga.row, gb.row, ga.nrows, gb.nrows) = Sab.topLeftCorner(ga.nrows, gb.nrows);
    }
    S.block(rows, ga.row, 4, ga.nrows) = ga.RB.topRows(ga.nrows).transpose();
  }
  if (pr.nx > 0) {  // no reduced groups: the rows of S are those of obs
    Eigen::MatrixXd& G = w.G;
    G.resize(rows, pr.nx);
    for (int k = 0; k < m; ++k) {
      const ObsLin& o = obs[k];
      auto Gk = G.middleRows<2>(2 * k);
      // lazyProduct: 2-row products, GEMM packing would cost more than the arithmetic.
      Gk.noalias() = o.J.leftCols<6>().lazyProduct(pr.F.middleRows<6>(o.runs[0].local));
      for (int q = 1; q < o.nruns; ++q) {
        const ObsLin::Run& ru = o.runs[q];
        const int x0 = ru.local - pr.nc;
        // L_x is lower triangular: its rows [x0, x0 + len) vanish right of column x0 + len.
        Gk.leftCols(x0 + ru.len).noalias() +=
            o.J.middleCols(ru.packed, ru.len).lazyProduct(pr.L_x.block(x0, 0, ru.len, x0 + ru.len));
      }
    }
    S.topRows(rows).selfadjointView<Eigen::Lower>().rankUpdate(G);
  }
  S.diagonal().array() += sigma2;
  // After the factorisation the border holds W^T = (L^-1 [r B])^T, and
  // [r B]^T S^-1 [r B] = W^T W.
  if (!choleskyBorderedInPlace(S)) return false;
  const auto Wt = S.bottomRows<4>();
  const Eigen::Matrix4d Gm = Wt * Wt.transpose();
  const Eigen::Matrix3d BSB = Gm.bottomRightCorner<3, 3>();
  const Vec3 BSr = Gm.block<3, 1>(1, 0);
  *gamma = gamma_out + Gm(0, 0) - BSr.dot(BSB.ldlt().solve(BSr));
  *dof = 2 * m - 3;
  return std::isfinite(*gamma);
}

}  // namespace esvio::msckf
