#pragma once
// MSCKF update without map points (paper Sec. "State Update without Map Points", eqs. 12-15).
// For each selected feature: triangulate (triangulator.h), linearise all its window
// observations r = z - h(x, p_F) ~ H_x dx + H_f dp_F + n, project onto the left nullspace of H_f
// (Householder QR: the last 2m-3 rows of Q^T) so the feature drops out, gate with a 95 % chi-square
// test, stack the survivors, compress by QR when the stack is taller than the involved state, and
// apply the EKF update (eqs. 14-15) in the symmetric form P - K S K^T.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimator/msckf/chi_square.h"
#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"
#include "estimator/msckf/triangulator.h"

namespace esvio::msckf {

struct UpdaterOptions {
  double pixel_sigma = 1.0;        ///< measurement noise std [px] (paper: unit covariance)
  double chi2_probability = 0.95;  ///< gate
  double chi2_multiplier = 1.0;    ///< scales the chi-square threshold
  int max_features = 100;          ///< top-n by co-visibility per update
  int min_clones = 2;              ///< distinct clones a feature must be seen from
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

class UpdaterMsckf {
 public:
  explicit UpdaterMsckf(const UpdaterOptions& opt = {});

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
};

}  // namespace esvio::msckf
