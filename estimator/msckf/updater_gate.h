#pragma once
// MSCKF update, internal: the chi-square gate of one feature (updater_msckf.h explains the
// statistic: S = A P A^T + s^2 I in the raw observation space, no nullspace basis). Two kernels
// computing the same number up to round-off: gateDistance (dense reference, GateMethod::kDense)
// and gateDistanceFast (block-structured, the default). Used by updater_msckf.cpp only.
#include <Eigen/Core>
#include <array>
#include <vector>

#include "estimator/msckf/measurement.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

// One camera observation of a feature linearised at p_FinG: r ~ J dx_J + B dp_F, where J packs
// the columns of the clone (6), extrinsics (6) and intrinsics (8) blocks that are estimated and
// col maps each packed column to the update-local column.
struct ObsLin {
  struct Run {
    int local = 0;   // first update-local column
    int packed = 0;  // first packed column
    int len = 0;
  };
  Eigen::Matrix<double, 2, 20> J = Eigen::Matrix<double, 2, 20>::Zero();
  std::array<Run, 3> runs{};  // the packed columns as contiguous local ranges (one per block)
  int n = 0;
  int nruns = 0;
  Mat23 B;
  core::Vec2 r;
};

// The observation rows of one feature at one clone (one per camera that sees it), with their
// clone Jacobians stacked (rows beyond `nrows` are zero).
struct CloneRows {
  int row = 0;    // first row in the gate's (reduced) observation stack
  int nrows = 0;  // 2, 3 (reduced stereo pair) or 4
  int local = 0;  // update-local column of the clone block
  Eigen::Matrix<double, 4, 6> A = Eigen::Matrix<double, 4, 6>::Zero();   // clone Jacobian
  Eigen::Matrix<double, 4, 4> RB = Eigen::Matrix<double, 4, 4>::Zero();  // [r B]
};

// The prior over the update-local columns, split for the block-structured gate (see
// gateDistanceFast): clone columns [0, nc) first, calibration columns [nc, nc + nx) after them.
//   P_xx = L_x L_x^T,  F = P_cx L_x^-T,  P_c|x = P_cc - F F^T  (the clone block conditioned on
// the calibration), so that  P = [P_c|x + F F^T, F L_x^T; L_x F^T, L_x L_x^T].
struct GatePrior {
  int nc = 0;
  int nx = 0;
  Eigen::MatrixXd P_cgx;  // nc x nc
  Eigen::MatrixXd F;      // nc x nx
  Eigen::MatrixXd L_x;    // nx x nx, lower triangular
  bool ok = false;        // false: use the dense reference gate
  void compute(const Eigen::MatrixXd& P_cc, int n_clone_cols);
};

// Scratch buffers reused across updates so the hot loop does not allocate (large frees also
// make glibc return memory to the OS and fault it back in on the next update).
struct GateScratch {
  Eigen::MatrixXd T, S, RB, SRB, G;
  std::vector<CloneRows> groups;
};

/// Mahalanobis distance of the nullspace-projected residual of one feature's observations `obs`
/// under the prior P_cc of the update-local columns (noise variance sigma2 per pixel coordinate)
/// and its degrees of freedom (2m - 3); false when S is not positive definite. Dense reference.
bool gateDistance(const std::vector<ObsLin>& obs, const Eigen::MatrixXd& P_cc, double sigma2,
                  GateScratch& w, double* gamma, int* dof);

/// The same statistic from the block structure of A and the split prior `pr` (updater_gate.cpp
/// gives the derivation and the flop counts).
bool gateDistanceFast(const std::vector<ObsLin>& obs, const GatePrior& pr, double sigma2,
                      GateScratch& w, double* gamma, int* dof);

}  // namespace esvio::msckf
