#include "estimator/msckf/dynamic_init_ba.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace esvio::msckf::dyninit {

using core::Mat23;
using core::Vec2;
using Vec6 = Eigen::Matrix<double, 6, 1>;

namespace {

/// r = Log(dR_imu(bg)^T dR_vis) of pair k (T: world-to-left-camera poses).
Vec3 gyroResidual(const GyroTerms& g, const std::vector<Pose>& T, int k, const Vec3& bg,
                  Mat3* D = nullptr, Mat3* E = nullptr) {
  // R_ItoC0^T (R_k R_{k+1}^T) R_ItoC0: the vision relative rotation in the IMU frame.
  const Mat3& B = g.R_ItoC0;
  const Mat3 Dv = B.transpose() * (T[k].R() * T[k + 1].R().transpose()) * B;
  const Mat3 Ei = g.pairs[k].dR0 * core::expSO3(g.pairs[k].J_bg * (bg - g.bg0));
  if (D) *D = Dv;
  if (E) *E = Ei;
  return core::logSO3(Ei.transpose() * Dv);
}

}  // namespace

GyroTerms makeGyroTerms(const std::vector<Preintegrated>& pre, const Mat3& R_ItoC0, const Vec3& bg,
                        double gyroscope_noise_density, double sigma_floor) {
  GyroTerms gt;
  gt.R_ItoC0 = R_ItoC0;
  gt.bg0 = gt.bg = bg;
  const double sg = gyroscope_noise_density;
  for (const Preintegrated& p : pre) {
    GyroPair gp;
    gp.dR0 = p.dR;
    gp.J_bg = p.J_bg;
    gp.sigma = std::sqrt(sg * sg * p.dt + sigma_floor * sigma_floor);
    gt.pairs.push_back(gp);
  }
  return gt;
}

void bundleAdjust(const StereoGeometry& geo, double huber, double gate, int iterations,
                  std::vector<FrameData>* frames, TrackMap* tracks, GyroTerms* gyro) {
  std::vector<FrameData>& fd = *frames;
  const int n = static_cast<int>(fd.size());
  const int nc = 6 * (n - 1);
  const int nr = nc + (gyro ? 3 : 0);
  if (nc <= 0) return;
  struct Point {
    Track* t;
    std::vector<const Obs*> obs;
  };
  std::vector<Point> pts;
  for (auto& [id, t] : *tracks) {
    if (!t.has_point) continue;
    Point p{&t, {}};
    for (const Obs& o : t.obs) {
      Vec2 r;
      if (geo.residual(fd[o.frame].T_WtoC0 * t.X_W, o.cam, o.uv, &r, nullptr) && r.norm() <= gate)
        p.obs.push_back(&o);
    }
    if (p.obs.size() >= 2) pts.push_back(std::move(p));
  }
  auto cost = [&](const std::vector<Pose>& T, const std::vector<Vec3>& X, const Vec3& bg) {
    double c = 0.0;
    for (size_t j = 0; j < pts.size(); ++j)
      for (const Obs* o : pts[j].obs) {
        Vec2 r;
        c += geo.residual(T[o->frame] * X[j], o->cam, o->uv, &r, nullptr)
                 ? huberCost(r.norm(), huber)
                 : 1e6;
      }
    if (gyro)
      for (int k = 0; k + 1 < n; ++k)
        c += (gyroResidual(*gyro, T, k, bg) / gyro->pairs[k].sigma).squaredNorm();
    return c;
  };
  std::vector<Pose> T(n);
  for (int k = 0; k < n; ++k) T[k] = fd[k].T_WtoC0;
  std::vector<Vec3> X(pts.size());
  for (size_t j = 0; j < pts.size(); ++j) X[j] = pts[j].t->X_W;
  Vec3 bg = gyro ? gyro->bg : Vec3::Zero();
  double c0 = cost(T, X, bg);
  double lambda = 1e-4;
  using Mat63 = Eigen::Matrix<double, 6, 3>;
  struct PointSystem {
    Mat3 Hpp = Mat3::Zero();
    Vec3 bp = Vec3::Zero();
    std::vector<std::pair<int, Mat63>> Hcp;  ///< (frame, d^2 / d pose d point)
  };
  for (int it = 0; it < iterations; ++it) {
    // Linearise. Convention: H dx = sum J^T W r with J the Jacobian of the prediction.
    Eigen::MatrixXd Hcc = Eigen::MatrixXd::Zero(nr, nr);
    Eigen::VectorXd bc = Eigen::VectorXd::Zero(nr);
    std::vector<PointSystem> ps(pts.size());
    for (size_t j = 0; j < pts.size(); ++j) {
      for (const Obs* o : pts[j].obs) {
        const Vec3 Xc0 = T[o->frame] * X[j];
        Vec2 r;
        Mat23 J;
        if (!geo.residual(Xc0, o->cam, o->uv, &r, &J)) continue;
        const double w = huberWeight(r.norm(), huber);
        const Mat23 JX = J * T[o->frame].R();
        ps[j].Hpp += w * JX.transpose() * JX;
        ps[j].bp += w * JX.transpose() * r;
        if (o->frame == 0) continue;
        Eigen::Matrix<double, 2, 6> JT;
        JT.leftCols<3>() = -J * core::skew(Xc0);
        JT.rightCols<3>() = J;
        const int c = 6 * (o->frame - 1);
        Hcc.block<6, 6>(c, c) += w * JT.transpose() * JT;
        bc.segment<6>(c) += w * JT.transpose() * r;
        const Mat63 Hcp = w * JT.transpose() * JX;
        auto f = std::find_if(ps[j].Hcp.begin(), ps[j].Hcp.end(),
                              [&](const auto& e) { return e.first == o->frame; });
        if (f == ps[j].Hcp.end())
          ps[j].Hcp.emplace_back(o->frame, Hcp);
        else
          f->second += Hcp;
      }
    }
    if (gyro) {
      // r = Log(E^T D), D = A R_k R_{k+1}^T A^T (A = R_ItoC0^T), left perturbations of R_k:
      //   dr/d dth_k = Jr^-1(r) D^T A,  dr/d dth_{k+1} = -Jr^-1(r) A,
      //   dr/d bg = -Jr^-1(r) (E^T D)^T J_bg.
      // With J = -dr/dx, r(x + dx) ~ r - J dx: the same form as the reprojection rows.
      const Mat3 A = gyro->R_ItoC0.transpose();
      for (int k = 0; k + 1 < n; ++k) {
        Mat3 D, E;
        const Vec3 r = gyroResidual(*gyro, T, k, bg, &D, &E);
        const Mat3 Jri = core::rightJacobianInvSO3(r);
        Eigen::Matrix<double, 3, Eigen::Dynamic> J = Eigen::MatrixXd::Zero(3, nr);
        if (k >= 1) J.block<3, 3>(0, 6 * (k - 1)) = -Jri * D.transpose() * A;
        J.block<3, 3>(0, 6 * k) = Jri * A;
        J.block<3, 3>(0, nc) = Jri * (E.transpose() * D).transpose() * gyro->pairs[k].J_bg;
        const double w = 1.0 / (gyro->pairs[k].sigma * gyro->pairs[k].sigma);
        Hcc += w * J.transpose() * J;
        bc += w * J.transpose() * r;
      }
    }
    bool accepted = false;
    for (int trial = 0; trial < 6 && !accepted; ++trial) {
      Eigen::MatrixXd S = Hcc;
      S.diagonal() += lambda * Hcc.diagonal() + Eigen::VectorXd::Constant(nr, 1e-12);
      Eigen::VectorXd b = bc;
      std::vector<Mat3> Hinv(pts.size());
      std::vector<bool> solve_point(pts.size(), false);
      for (size_t j = 0; j < pts.size(); ++j) {
        Mat3 H = ps[j].Hpp;
        H.diagonal() += lambda * ps[j].Hpp.diagonal();
        Eigen::SelfAdjointEigenSolver<Mat3> es(H);
        if (!(es.eigenvalues()(0) > 1e-9 * es.eigenvalues()(2)) || !(es.eigenvalues()(0) > 0.0))
          continue;  // degenerate point: held fixed this iteration
        solve_point[j] = true;
        Hinv[j] = es.eigenvectors() * es.eigenvalues().cwiseInverse().asDiagonal() *
                  es.eigenvectors().transpose();
        for (const auto& [k1, H1] : ps[j].Hcp) {
          const Mat63 H1Hinv = H1 * Hinv[j];
          b.segment<6>(6 * (k1 - 1)) -= H1Hinv * ps[j].bp;
          for (const auto& [k2, H2] : ps[j].Hcp)
            S.block<6, 6>(6 * (k1 - 1), 6 * (k2 - 1)) -= H1Hinv * H2.transpose();
        }
      }
      const Eigen::VectorXd dc = S.ldlt().solve(b);
      if (!dc.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      std::vector<Pose> T2 = T;
      std::vector<Vec3> X2 = X;
      for (int k = 1; k < n; ++k) {
        const Vec6 d = dc.segment<6>(6 * (k - 1));
        const Mat3 dR = core::expSO3(d.head<3>());
        T2[k] = Pose(Mat3(dR * T[k].R()), Vec3(dR * T[k].p + d.tail<3>()));
      }
      for (size_t j = 0; j < pts.size(); ++j) {
        if (!solve_point[j]) continue;
        Vec3 rhs = ps[j].bp;
        for (const auto& [k, H] : ps[j].Hcp) rhs -= H.transpose() * dc.segment<6>(6 * (k - 1));
        X2[j] += Hinv[j] * rhs;
      }
      const Vec3 bg2 = gyro ? Vec3(bg + dc.segment<3>(nc)) : bg;
      const double c1 = cost(T2, X2, bg2);
      if (c1 < c0) {
        accepted = true;
        const bool converged = c0 - c1 < 1e-10 * c0;
        T.swap(T2);
        X.swap(X2);
        bg = bg2;
        c0 = c1;
        lambda = std::max(lambda / 10.0, 1e-9);
        if (converged) it = iterations;
      } else {
        lambda *= 10.0;
      }
    }
    if (!accepted) break;
  }
  for (int k = 1; k < n; ++k) fd[k].T_WtoC0 = T[k];
  for (size_t j = 0; j < pts.size(); ++j) pts[j].t->X_W = X[j];
  if (gyro) gyro->bg = bg;
}

}  // namespace esvio::msckf::dyninit
