#pragma once
// Feature triangulation from the clone poses of the window and the stereo extrinsics.
// 1. Linear (DLT): in the frame A of the first observing camera, every observation with
//    undistorted normalised coordinates (x, y) in camera Ci gives the two rows
//    (r0 - x r2) X = -(t0 - x t2), (r1 - y r2) X = -(t1 - y t2)   with [R|t] = T_AtoCi,
//    solved by SVD; its condition number rejects degenerate (low-parallax) geometry.
// 2. Gauss-Newton/Levenberg-Marquardt on the inverse-depth parameters (alpha, beta, rho) of A,
//    X = (alpha, beta, 1) / rho, minimising the normalised-plane reprojection error.
// 3. Rejects: behind or too close/far from any observing camera, reprojection error in pixels
//    above a bound, parallax below a bound, ill-conditioned linear system.
#include <string>
#include <vector>

#include "estimator/msckf/feature_database.h"
#include "estimator/msckf/state.h"

namespace esvio::msckf {

/// Poses of every camera of the window (each clone x both cameras), evaluated once per update and
/// shared by all features instead of once per observation. Holds pointers into the State: valid
/// until its clones or calibration change.
class WindowCameras {
 public:
  struct View {
    Pose T_CtoG;      ///< clone pose * T_CtoI
    Pose T_GtoC;      ///< T_CtoG.inverse()
  };
  struct CloneFrames {
    double t = 0.0;           ///< camera time (State::clones key)
    const Clone* clone = nullptr;
    Mat3 R_ItoG;              ///< clone->T_ItoG.R()
    Mat3 R_ItoG_fej;          ///< clone->T_ItoG_fej.R()
    View view[2];
  };
  WindowCameras() = default;
  explicit WindowCameras(const State& s) { build(s); }
  void build(const State& s);
  /// The clone at camera time t, nullptr if none.
  const CloneFrames* find(double t) const;
  Mat3 R_CtoI[2];  ///< cam[c].T_CtoI.R()

 private:
  std::vector<CloneFrames> clones_;  // sorted by t
};

struct TriangulatorOptions {
  double min_depth = 0.2;           ///< m
  double max_depth = 80.0;          ///< m
  double max_condition = 1e4;       ///< of the (column-normalised) DLT system
  double max_reproj_px = 4.0;       ///< per observation after refinement
  double min_parallax_rad = 0.005;  ///< largest angle between two observation rays
  int max_iterations = 10;
  std::string validate() const;
};

enum class TriangulationResult {
  kOk,
  kTooFewObservations,
  kUndistortFailed,
  kIllConditioned,
  kLowParallax,
  kBadDepth,
  kLargeReprojection,
};
const char* toString(TriangulationResult r);

class Triangulator {
 public:
  explicit Triangulator(const TriangulatorOptions& opt = {}) : opt_(opt) {}
  /// Triangulates `f` using the observations at times that have a clone in `s`. p_FinG receives
  /// the point on success.
  TriangulationResult triangulate(const State& s, const FeatureTrack& f, Vec3* p_FinG) const;
  /// The same with the window's camera poses precomputed (wc built from s).
  TriangulationResult triangulate(const State& s, const WindowCameras& wc, const FeatureTrack& f,
                                  Vec3* p_FinG) const;
  const TriangulatorOptions& options() const { return opt_; }

 private:
  TriangulatorOptions opt_;
};

}  // namespace esvio::msckf
