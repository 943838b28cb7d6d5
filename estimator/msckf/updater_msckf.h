#pragma once
// MSCKF update without map points (paper Sec. "State Update without Map Points", eqs. 12-15).
// For each selected feature: triangulate (triangulator.h), linearise all its window
// observations r = z - h(x, p_F) ~ H_x dx + H_f dp_F + n, project onto the left nullspace of H_f
// (Householder QR: the last 2m-3 rows of Q^T) so the feature drops out, gate with a 95 % chi-square
// test, stack the survivors, compress, and apply the EKF update (eqs. 14-15).
//
// Compression. The stack r ~ H dx + n (n ~ N(0, sigma^2 I)) is much taller than the involved
// state (11 clones x 100 features x 2 cameras: ~4100 rows vs 66 columns). QR gives H = Q [T; 0]
// and keeps the c rows [T, Q1^T r]. The same information is held by the c x c normal matrix
// Lambda = H^T H = T^T T and g = H^T r = T^T Q1^T r, which the default path accumulates feature by
// feature from the block-sparse raw Jacobians without forming the stack or any nullspace basis:
//   with A = H_x, B = H_f of one feature and N its left nullspace (N N^T = I - B (B^T B)^-1 B^T),
//   Lambda_f = A^T A - (A^T B)(B^T B)^-1 (B^T A),   g_f = A^T r - (A^T B)(B^T B)^-1 B^T r.
// The EKF update is then written in Lambda and g only (push-through identity
// H^T (H P H^T + s^2 I)^-1 = (Lambda P + s^2 I)^-1 H^T), in a symmetric form: with P_cc = L L^T,
// M = L^T Lambda L and Z = L^-1 P_cx,
//   dx = Z^T (M + s^2 I)^-1 L^T g,   P <- P - Z^T (M + s^2 I)^-1 M Z.
// The chi-square gate of a feature uses S = A P A^T + s^2 I in the raw observation space:
//   r_n^T (N^T S N)^-1 r_n = r^T S^-1 r - (B^T S^-1 r)^T (B^T S^-1 B)^-1 (B^T S^-1 r),
// the oblique-projection identity N (N^T S N)^-1 N^T = S^-1 - S^-1 B (B^T S^-1 B)^-1 B^T S^-1.
// S is built from the block structure of A (6x6 clone blocks of P, calibration columns through a
// split prior, stereo pairs rotated to 3 rows without calibration); see gateDistanceFast in
// updater_gate.cpp and GateMethod for the dense reference.
// UpdaterOptions::compression = kQr keeps the explicit Householder path (reference for tests).
#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "estimator/msckf/chi_square.h"
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"
#include "estimator/msckf/triangulator.h"

namespace esvio::msckf {

enum class Compression {
  kInformation,  ///< accumulate Lambda = H^T H, g = H^T r per feature (default, fast)
  kQr,           ///< nullspace by Householder QR, stack, QR compression (reference)
};

/// Evaluation of the chi-square gate statistic (the same number either way, up to round-off).
enum class GateMethod {
  kBlock,  ///< block-structured (default in update(); see updater_msckf.cpp)
  kDense,  ///< S = A P A^T + s^2 I formed over all involved columns (reference)
};

struct UpdaterOptions {
  Compression compression = Compression::kInformation;
  double pixel_sigma = 1.0;        ///< measurement noise std [px] (paper: unit covariance)
  double chi2_probability = 0.95;  ///< gate
  double chi2_multiplier = 1.0;    ///< scales the chi-square threshold
  int max_features = 100;          ///< top-n by co-visibility per update
  int min_clones = 2;              ///< distinct clones a feature must be seen from
  /// Threads for the per-feature work (triangulation, linearisation, gate). The result does not
  /// depend on it (features are combined in a fixed order); 1 on a busy machine.
  int threads = 1;
  TriangulatorOptions triangulator;
  std::string validate() const;
};

struct UpdateStats {
  int candidates = 0;
  int used = 0;
  int rejected_triangulation = 0;
  int rejected_chi2 = 0;
  int rows = 0;  ///< rows of the stacked (uncompressed) system
};

/// Linearised observations of one feature. H_x columns follow `blocks` (dims add up).
struct FeatureSystem {
  Eigen::VectorXd r;
  Eigen::MatrixXd H_x;
  Eigen::MatrixXd H_f;
  std::vector<Block> blocks;
};

struct UpdaterWorkspace;

/// Not thread-safe: update() reuses scratch buffers. A copy has its own, so copies (e.g. of a
/// whole filter) may run on different threads.
class UpdaterMsckf {
 public:
  explicit UpdaterMsckf(const UpdaterOptions& opt = {});
  UpdaterMsckf(const UpdaterMsckf& o);
  UpdaterMsckf& operator=(const UpdaterMsckf& o);
  UpdaterMsckf(UpdaterMsckf&&) = default;
  UpdaterMsckf& operator=(UpdaterMsckf&&) = default;

  /// Ranks `candidates` by the number of window clones observing them, uses the top
  /// max_features, and updates s. attempted (optional) receives the ids of the selected
  /// features (used or rejected), which the caller removes from the database: a measurement is
  /// used at most once.
  UpdateStats update(State& s, const FeatureDatabase& db, const std::vector<uint64_t>& candidates,
                     std::vector<uint64_t>* attempted = nullptr) const;

  /// Residuals and Jacobians of every observation of f at a clone time, at feature p_FinG.
  /// False when no observation is usable.
  bool linearize(const State& s, const FeatureTrack& f, const Vec3& p_FinG,
                 FeatureSystem* sys) const;
  /// Gate statistic of f at p_FinG under the current P: the Mahalanobis distance
  /// r_n^T (N^T S N)^-1 r_n of the nullspace-projected residual and its dof (2 * obs - 3), as
  /// update() computes it. False when no observation is usable or S is not positive definite.
  bool gateStatistic(const State& s, const FeatureTrack& f, const Vec3& p_FinG, GateMethod method,
                     double* gamma, int* dof) const;
  /// Left-nullspace projection of H_f: r, H_x replaced by N^T r, N^T H_x; H_f cleared.
  static bool nullspaceProject(FeatureSystem* sys);
  /// EKF update with r ~ H dx + n, n ~ N(0, sigma^2 I); H columns are the state indices `cols`.
  static bool ekfUpdate(State& s, const Eigen::MatrixXd& H, const Eigen::VectorXd& r,
                        const std::vector<int>& cols, double sigma);

  const UpdaterOptions& options() const { return opt_; }

 private:
  UpdaterOptions opt_;
  Triangulator triangulator_;
  ChiSquareTable chi2_;
  std::shared_ptr<UpdaterWorkspace> ws_;
};

}  // namespace esvio::msckf
