#include <gtest/gtest.h>

#include <Eigen/LU>

#include <cmath>
#include <limits>
#include <numbers>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <random>
#include <string>
#include <vector>

#include "estimator/core/camera.h"

using namespace esvio::core;

namespace {

struct NamedCamera {
  std::string name;
  CameraModel cam;
};

// Real calibrations, numbers copied from the public files (see /work/shared/data/README.md for the
// first four; MVSEC from its camchain-imucam-indoor_flying.yaml, cam0).
CameraModel rpgStereoLeft() {  // DAVIS240C, ESVO calib/rpg, strongly distorted
  return CameraModel(240, 180, Vec4(196.639, 196.733, 105.064, 72.4717), DistortionModel::kRadTan,
                     Vec4(-0.336733, 0.111789, -0.00140053, -0.000459594));
}
CameraModel rpgStereoRight() {
  return CameraModel(240, 180, Vec4(196.426, 196.564, 110.745, 88.1131), DistortionModel::kRadTan,
                     Vec4(-0.346294, 0.12772, -0.000272051, -0.000195801));
}
CameraModel ijrrDavis240c() {  // IJRR event-camera dataset DAVIS240C (rpg_esim calib)
  return CameraModel(240, 180,
                     Vec4(199.37143467278824, 199.7078674353677, 133.75438071590816,
                          113.99216995027632),
                     DistortionModel::kRadTan,
                     Vec4(-0.38289915571515265, 0.18933636521343228, -0.0010024743349031492,
                          -0.0005637766302076818));
}
CameraModel dsecLeft() {  // DSEC zurich_city_04_a, Prophesee Gen3.1M
  return CameraModel(640, 480, Vec4(553.469, 553.399, 346.653, 216.521), DistortionModel::kRadTan,
                     Vec4(-0.0935648, 0.194458, 7.64243e-05, 0.00195639));
}
CameraModel mvsecIndoorLeft() {  // MVSEC indoor_flying DAVIS346 left, Kalibr equidistant
  return CameraModel(346, 260,
                     Vec4(226.38018519795807, 226.15002947047415, 173.6470807871759,
                          133.73271487507847),
                     DistortionModel::kEquidistant,
                     Vec4(-0.048031442223833355, 0.011330957517194437, -0.055378166304281135,
                          0.021500973881459395));
}
// Synthetic wide fisheye (corner ray ~60 deg off axis) to exercise the equidistant model far from
// the centre, where its Jacobian is far from the pinhole one.
CameraModel wideFisheye() {
  return CameraModel(640, 480, Vec4(380.0, 381.0, 321.5, 238.25), DistortionModel::kEquidistant,
                     Vec4(-0.012, 0.021, -0.009, 0.0021));
}

std::vector<NamedCamera> allCameras() {
  return {{"rpg_stereo_left", rpgStereoLeft()},     {"rpg_stereo_right", rpgStereoRight()},
          {"ijrr_davis240c", ijrrDavis240c()},      {"dsec_left", dsecLeft()},
          {"mvsec_indoor_left", mvsecIndoorLeft()}, {"wide_fisheye", wideFisheye()}};
}

// Normalised test points spread over the whole image: the exact optical axis, points a hair off it
// (both sides of the equidistant series switch at r = 1e-6), the undistorted image corners, a pixel
// grid, and random points inside the image's field of view.
std::vector<Vec2> testPoints(const CameraModel& c, std::mt19937& rng) {
  std::vector<Vec2> pts = {Vec2(0, 0),       Vec2(1e-9, -2e-9), Vec2(7e-7, 0),
                           Vec2(0, -1.3e-6), Vec2(3e-5, 2e-5)};
  const double W = c.width() - 1, H = c.height() - 1;
  std::vector<Vec2> pixels = {Vec2(0, 0), Vec2(W, 0), Vec2(0, H), Vec2(W, H),
                              Vec2(c.intrinsics()[2], c.intrinsics()[3])};
  for (int i = 0; i <= 8; ++i)
    for (int j = 0; j <= 6; ++j) pixels.emplace_back(W * i / 8.0, H * j / 6.0);
  std::uniform_real_distribution<double> ux(0.0, W), uy(0.0, H);
  for (int i = 0; i < 100; ++i) {
    // Draws in named locals, last argument first: the order gcc evaluated the former
    // emplace_back(ux(rng), uy(rng)) in (argument order is unspecified: clang goes left to right),
    // so the data stay gcc's on every compiler.
    const double v = uy(rng), u = ux(rng);
    pixels.emplace_back(u, v);
  }
  for (const Vec2& uv : pixels) {
    Vec2 xn;
    EXPECT_TRUE(c.undistort(uv, &xn)) << uv.transpose();
    pts.push_back(xn);
  }
  return pts;
}

// Central differences. Pixels are linear in F and in D for both models, so the F and D differences
// are exact up to rounding and can use a large step; d(uv)/d(xn) is not, h = 1e-6 balances the
// O(h^2) truncation (~1e-10 px) against rounding (~1e-14 px / h).
template <int N, class Fn>
Eigen::Matrix<double, 2, N> numericJacobian(const Fn& f, const Eigen::Matrix<double, N, 1>& x0,
                                            double h) {
  Eigen::Matrix<double, 2, N> J;
  for (int i = 0; i < N; ++i) {
    Eigen::Matrix<double, N, 1> xp = x0, xm = x0;
    xp[i] += h;
    xm[i] -= h;
    J.col(i) = (f(xp) - f(xm)) / (2.0 * h);
  }
  return J;
}

// Relative error in the Frobenius norm; the 1e-9 absolute floor only matters for Jacobians that
// are exactly zero (d(uv)/dD on the optical axis) or ~1e-19 (just off it).
template <class A, class B>
void expectJacobianNear(const A& analytic, const B& numeric, const std::string& what) {
  const double err = (analytic - numeric).norm();
  EXPECT_LE(err, 1e-6 * numeric.norm() + 1e-9)
      << what << "\nanalytic\n" << analytic << "\nnumeric\n" << numeric;
}

cv::Matx33d cvK(const CameraModel& c) {
  const Vec4& F = c.intrinsics();
  return cv::Matx33d(F[0], 0, F[2], 0, F[1], F[3], 0, 0, 1);
}
cv::Vec4d cvD(const CameraModel& c) {
  const Vec4& D = c.distortion();
  return cv::Vec4d(D[0], D[1], D[2], D[3]);
}

}  // namespace

TEST(Camera, ParseDistortionModelAndToString) {
  DistortionModel m = DistortionModel::kEquidistant;
  EXPECT_TRUE(parseDistortionModel("radtan", &m));
  EXPECT_EQ(m, DistortionModel::kRadTan);
  m = DistortionModel::kEquidistant;
  EXPECT_TRUE(parseDistortionModel("plumb_bob", &m));
  EXPECT_EQ(m, DistortionModel::kRadTan);
  for (const char* name : {"equidistant", "fisheye", "equi"}) {
    m = DistortionModel::kRadTan;
    EXPECT_TRUE(parseDistortionModel(name, &m)) << name;
    EXPECT_EQ(m, DistortionModel::kEquidistant) << name;
  }
  m = DistortionModel::kRadTan;
  EXPECT_FALSE(parseDistortionModel("omni", &m));
  EXPECT_FALSE(parseDistortionModel("", &m));
  EXPECT_EQ(m, DistortionModel::kRadTan);  // untouched on failure
  EXPECT_EQ(toString(DistortionModel::kRadTan), "radtan");
  EXPECT_EQ(toString(DistortionModel::kEquidistant), "equidistant");
  for (auto mm : {DistortionModel::kRadTan, DistortionModel::kEquidistant}) {
    DistortionModel back;
    ASSERT_TRUE(parseDistortionModel(toString(mm), &back));
    EXPECT_EQ(back, mm);
  }
}

TEST(Camera, DistortJacobiansMatchFiniteDifferences) {
  std::mt19937 rng(11);
  int checked = 0;
  for (const auto& [name, cam_binding] : allCameras()) {
    const CameraModel& cam = cam_binding;  // lambdas cannot capture a structured binding (clang 14)
    for (const Vec2& xn : testPoints(cam, rng)) {
      Mat22 H_xn;
      Mat24 H_F, H_D;
      const Vec2 uv = cam.distort(xn, &H_xn, &H_F, &H_D);
      ASSERT_TRUE(uv.allFinite() && H_xn.allFinite() && H_F.allFinite() && H_D.allFinite())
          << name << " xn " << xn.transpose();
      EXPECT_EQ((uv - cam.distort(xn)).norm(), 0.0);  // Jacobian requests do not change the value

      const Mat22 N_xn =
          numericJacobian<2>([&](const Vec2& x) { return cam.distort(x); }, xn, 1e-6);
      const Mat24 N_F = numericJacobian<4>(
          [&](const Vec4& F) {
            CameraModel c = cam;
            c.setIntrinsics(F);
            return c.distort(xn);
          },
          cam.intrinsics(), 1e-3);
      const Mat24 N_D = numericJacobian<4>(
          [&](const Vec4& D) {
            CameraModel c = cam;
            c.setDistortion(D);
            return c.distort(xn);
          },
          cam.distortion(), 1e-3);
      const std::string where = name + " xn=(" + std::to_string(xn.x()) + "," +
                                std::to_string(xn.y()) + ")";
      expectJacobianNear(H_xn, N_xn, where + " H_xn");
      expectJacobianNear(H_F, N_F, where + " H_F");
      expectJacobianNear(H_D, N_D, where + " H_D");
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6 * (5 + 5 + 63 + 100));
}

TEST(Camera, ProjectJacobianMatchesFiniteDifferences) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> depth(0.3, 20.0);
  for (const auto& [name, cam_binding] : allCameras()) {
    const CameraModel& cam = cam_binding;  // lambdas cannot capture a structured binding (clang 14)
    for (const Vec2& xn : testPoints(cam, rng)) {
      const double Z = depth(rng);
      const Eigen::Vector3d p(xn.x() * Z, xn.y() * Z, Z);
      Vec2 uv;
      Mat23 H_p;
      ASSERT_TRUE(cam.project(p, &uv, &H_p));
      EXPECT_LT((uv - cam.distort(xn)).norm(), 1e-9);
      const Mat23 N_p = numericJacobian<3>(
          [&](const Eigen::Vector3d& q) {
            Vec2 out;
            EXPECT_TRUE(cam.project(q, &out));
            return out;
          },
          p, 1e-6 * Z);
      expectJacobianNear(H_p, N_p, name + " H_p");
      // A point along the same ray projects to the same pixel.
      Vec2 uv2;
      ASSERT_TRUE(cam.project(3.0 * p, &uv2));
      EXPECT_LT((uv2 - uv).norm(), 1e-9);
    }
  }
}

TEST(Camera, RadTanMatchesOpenCVProjectPointsWithJacobians) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> depth(0.5, 10.0);
  double max_px = 0.0, max_jac = 0.0;
  for (const auto& [name, cam] : allCameras()) {
    if (cam.model() != DistortionModel::kRadTan) continue;
    std::vector<cv::Point3d> obj;
    std::vector<Vec2> xns = testPoints(cam, rng);
    for (const Vec2& xn : xns) {
      const double Z = depth(rng);
      obj.emplace_back(xn.x() * Z, xn.y() * Z, Z);
    }
    std::vector<cv::Point2d> img;
    cv::Mat J;  // 2N x 14: rvec(3) tvec(3) f(2) c(2) k1 k2 p1 p2
    cv::projectPoints(obj, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cvK(cam), cvD(cam), img, J);
    ASSERT_EQ(J.cols, 14);
    for (size_t i = 0; i < xns.size(); ++i) {
      Mat22 H_xn;
      Mat24 H_F, H_D;
      const Vec2 uv = cam.distort(xns[i], &H_xn, &H_F, &H_D);
      max_px = std::max(max_px, (uv - Vec2(img[i].x, img[i].y)).norm());
      Vec2 uvp;
      Mat23 H_p;
      ASSERT_TRUE(cam.project(Eigen::Vector3d(obj[i].x, obj[i].y, obj[i].z), &uvp, &H_p));
      Mat24 cv_F, cv_D;
      Mat23 cv_p;  // with R = I, t = 0: d(uv)/dt == d(uv)/dp
      for (int r = 0; r < 2; ++r) {
        const double* row = J.ptr<double>(static_cast<int>(2 * i) + r);
        for (int k = 0; k < 3; ++k) cv_p(r, k) = row[3 + k];
        // OpenCV's f columns are (fx, fy), c columns (cx, cy): same order as F.
        for (int k = 0; k < 4; ++k) cv_F(r, k) = row[6 + k];
        for (int k = 0; k < 4; ++k) cv_D(r, k) = row[10 + k];
      }
      max_jac = std::max({max_jac, (H_F - cv_F).norm() / std::max(1.0, cv_F.norm()),
                          (H_D - cv_D).norm() / std::max(1.0, cv_D.norm()),
                          (H_p - cv_p).norm() / std::max(1.0, cv_p.norm())});
    }
  }
  EXPECT_LT(max_px, 1e-9);
  EXPECT_LT(max_jac, 1e-9);
}

TEST(Camera, EquidistantMatchesOpenCVFisheyeProjectPoints) {
  std::mt19937 rng(14);
  double max_px = 0.0, max_jac = 0.0;
  int n = 0;
  for (const auto& [name, cam] : allCameras()) {
    if (cam.model() != DistortionModel::kEquidistant) continue;
    const std::vector<Vec2> xns = testPoints(cam, rng);
    std::vector<cv::Point3d> obj;
    for (const Vec2& xn : xns) obj.emplace_back(xn.x(), xn.y(), 1.0);
    std::vector<cv::Point2d> img;
    cv::Mat J;  // 2N x 15: f(2) c(2) k(4) om(3) T(3) alpha
    cv::fisheye::projectPoints(obj, img, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cvK(cam),
                               cvD(cam), 0.0, J);
    ASSERT_EQ(J.cols, 15);
    for (size_t i = 0; i < xns.size(); ++i) {
      Mat24 H_F, H_D;
      const Vec2 uv = cam.distort(xns[i], nullptr, &H_F, &H_D);
      max_px = std::max(max_px, (uv - Vec2(img[i].x, img[i].y)).norm());
      Mat24 cv_F, cv_D;
      for (int r = 0; r < 2; ++r) {
        const double* row = J.ptr<double>(static_cast<int>(2 * i) + r);
        for (int k = 0; k < 4; ++k) cv_F(r, k) = row[k];
        for (int k = 0; k < 4; ++k) cv_D(r, k) = row[4 + k];
      }
      max_jac = std::max({max_jac, (H_F - cv_F).norm() / std::max(1.0, cv_F.norm()),
                          (H_D - cv_D).norm() / std::max(1.0, cv_D.norm())});
      ++n;
    }
  }
  EXPECT_EQ(n, 2 * (5 + 5 + 63 + 100));
  EXPECT_LT(max_px, 1e-9);
  EXPECT_LT(max_jac, 1e-9);
}

TEST(Camera, UndistortInvertsDistortAcrossTheImage) {
  // Every pixel centre on a 2-px grid (and the exact corners) must undistort, re-distort to the
  // same pixel, and undistort(distort(x)) must give x back.
  for (const auto& [name, cam] : allCameras()) {
    double max_px = 0.0, max_xn = 0.0;
    int n = 0;
    std::vector<Vec2> pixels;
    for (int v = 0; v < cam.height(); v += 2)
      for (int u = 0; u < cam.width(); u += 2) pixels.emplace_back(u, v);
    const double W = cam.width() - 1, H = cam.height() - 1;
    for (const Vec2& c : {Vec2(0, 0), Vec2(W, 0), Vec2(0, H), Vec2(W, H)}) pixels.push_back(c);
    for (const Vec2& uv : pixels) {
      Vec2 xn;
      ASSERT_TRUE(cam.undistort(uv, &xn)) << name << " " << uv.transpose();
      max_px = std::max(max_px, (cam.distort(xn) - uv).norm());
      Vec2 xn2;
      ASSERT_TRUE(cam.undistort(cam.distort(xn), &xn2));
      max_xn = std::max(max_xn, (xn2 - xn).norm());
      Eigen::Vector3d ray;
      ASSERT_TRUE(cam.unproject(uv, &ray));
      EXPECT_EQ(ray.z(), 1.0);
      EXPECT_EQ(ray.head<2>(), xn);
      ++n;
    }
    EXPECT_LT(max_px, 1e-9) << name;
    EXPECT_LT(max_xn, 1e-10) << name;
    EXPECT_EQ(n, ((cam.width() + 1) / 2) * ((cam.height() + 1) / 2) + 4) << name;
  }
}

TEST(Camera, RpgStereoLeftRoundTripOverFieldOfView) {
  // The brief's reference case: DAVIS240C left of the rpg stereo rig (k1 = -0.34). Sample xn
  // densely over the bounding box of the undistorted image and keep those that land in the image.
  const CameraModel cam = rpgStereoLeft();
  ASSERT_EQ(cam.validate(), "");
  Vec2 lo(1e9, 1e9), hi(-1e9, -1e9);
  for (const Vec2& c : {Vec2(0, 0), Vec2(239, 0), Vec2(0, 179), Vec2(239, 179)}) {
    Vec2 xn;
    ASSERT_TRUE(cam.undistort(c, &xn));
    lo = lo.cwiseMin(xn);
    hi = hi.cwiseMax(xn);
  }
  // Barrel distortion (k1 < 0): the undistorted field of view is wider than K^-1 of the pixel box.
  EXPECT_GT(hi.x() - lo.x(), (239.0 / 196.639) * 1.05);
  double max_err = 0.0;
  int inside = 0;
  for (int i = 0; i <= 200; ++i)
    for (int j = 0; j <= 150; ++j) {
      const Vec2 xn(lo.x() + (hi.x() - lo.x()) * i / 200.0, lo.y() + (hi.y() - lo.y()) * j / 150.0);
      const Vec2 uv = cam.distort(xn);
      if (!cam.inImage(uv)) continue;
      Vec2 back;
      ASSERT_TRUE(cam.undistort(uv, &back)) << xn.transpose();
      max_err = std::max(max_err, (back - xn).norm());
      ++inside;
    }
  EXPECT_GT(inside, 20000);
  EXPECT_LT(max_err, 1e-10);
}

TEST(Camera, UndistortMatchesOpenCV) {
  double max_radtan = 0.0, max_fisheye = 0.0;
  for (const auto& [name, cam] : allCameras()) {
    std::vector<cv::Point2d> px;
    for (int v = 0; v < cam.height(); v += 7)
      for (int u = 0; u < cam.width(); u += 7) px.emplace_back(u, v);
    std::vector<cv::Point2d> out;
    if (cam.model() == DistortionModel::kRadTan) {
      // The default overload stops after 5 fixed-point iterations, far from converged for
      // k1 = -0.38; give it enough iterations to reach double precision.
      cv::undistortPoints(px, out, cvK(cam), cvD(cam), cv::noArray(), cv::noArray(),
                          cv::TermCriteria(cv::TermCriteria::COUNT, 500, 0.0));
    } else {
      cv::fisheye::undistortPoints(px, out, cvK(cam), cvD(cam), cv::noArray(), cv::noArray(),
                                   cv::TermCriteria(cv::TermCriteria::COUNT, 100, 0.0));
    }
    ASSERT_EQ(out.size(), px.size());
    for (size_t i = 0; i < px.size(); ++i) {
      Vec2 xn;
      ASSERT_TRUE(cam.undistort(Vec2(px[i].x, px[i].y), &xn));
      const double e = (xn - Vec2(out[i].x, out[i].y)).norm();
      double& m = cam.model() == DistortionModel::kRadTan ? max_radtan : max_fisheye;
      m = std::max(m, e);
    }
  }
  EXPECT_LT(max_radtan, 1e-10);
  EXPECT_LT(max_fisheye, 1e-10);
}

TEST(Camera, EquidistantIsFiniteAndSmoothAtTheOpticalAxis) {
  for (const CameraModel& cam : {mvsecIndoorLeft(), wideFisheye()}) {
    const Vec4& F = cam.intrinsics();
    Mat22 H_xn;
    Mat24 H_F, H_D;
    const Vec2 uv = cam.distort(Vec2::Zero(), &H_xn, &H_F, &H_D);
    EXPECT_EQ(uv, Vec2(F[2], F[3]));
    EXPECT_EQ(H_xn, Vec2(F[0], F[1]).asDiagonal().toDenseMatrix());
    EXPECT_EQ(H_D, Mat24::Zero());
    Vec2 xn(1, 1);
    ASSERT_TRUE(cam.undistort(Vec2(F[2], F[3]), &xn));
    EXPECT_EQ(xn, Vec2::Zero());
    Eigen::Vector3d ray;
    ASSERT_TRUE(cam.unproject(Vec2(F[2], F[3]), &ray));
    EXPECT_EQ(ray, Eigen::Vector3d(0, 0, 1));
    // Value and Jacobian are continuous across the series/closed-form switch at r = 1e-6, and the
    // Jacobian at tiny r equals the pinhole one to O(r^2).
    for (double r : {1e-300, 1e-12, 1e-6 * (1 - 1e-12), 1e-6, 1e-6 * (1 + 1e-12), 1e-4}) {
      const Vec2 x(r * 0.6, -r * 0.8);
      Mat22 J;
      Mat24 JD;
      const Vec2 u = cam.distort(x, &J, nullptr, &JD);
      ASSERT_TRUE(u.allFinite() && J.allFinite() && JD.allFinite()) << r;
      // distort(x) = c + diag(f) x (1 + (k1 - 1/3) r^2 + O(r^4))
      const double s = 1.0 + (cam.distortion()[0] - 1.0 / 3.0) * r * r;
      EXPECT_LT((u - (Vec2(F[2], F[3]) + Vec2(F[0], F[1]).cwiseProduct(x) * s)).norm(), 1e-12);
      EXPECT_LT((J - Mat22(Vec2(F[0], F[1]).asDiagonal())).norm(), 1e3 * r * r + 1e-12) << r;
    }
  }
}

TEST(Camera, ProjectRejectsPointsNotInFront) {
  const CameraModel cam = rpgStereoLeft();
  Vec2 uv(-7, -7);
  Mat23 H;
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.1, 0.2, 0.0), &uv, &H));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.1, 0.2, -1.0), &uv, &H));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, -1e-300), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(0.0, 0.0, std::nan("")), &uv));
  EXPECT_FALSE(cam.project(Eigen::Vector3d(std::nan(""), 0.0, 1.0), &uv));
  EXPECT_EQ(uv, Vec2(-7, -7));  // output untouched on failure
  EXPECT_TRUE(cam.project(Eigen::Vector3d(0.0, 0.0, 1e-6), &uv));
  EXPECT_EQ(uv, Vec2(105.064, 72.4717));
  // project(unproject(uv)) is the identity on pixels.
  for (const Vec2& px : {Vec2(0, 0), Vec2(239, 179), Vec2(17.25, 150.5)}) {
    Eigen::Vector3d ray;
    ASSERT_TRUE(cam.unproject(px, &ray));
    ASSERT_TRUE(cam.project(2.5 * ray, &uv));
    EXPECT_LT((uv - px).norm(), 1e-9);
  }
}

TEST(Camera, UndistortRejectsPixelsBeyondTheFold) {
  // k1 = -0.5: radial map rd = r (1 - r^2 / 2) peaks at r = sqrt(2/3), rd = 0.5443. Beyond that
  // radius no ray reaches the pixel; below it the root with det(J) > 0 must be the one returned.
  const CameraModel cam(201, 201, Vec4(100, 100, 100, 100), DistortionModel::kRadTan,
                        Vec4(-0.5, 0.0, 0.0, 0.0));
  ASSERT_EQ(cam.validate(), "");
  Vec2 xn(3, 3);
  EXPECT_FALSE(cam.undistort(Vec2(100 + 60, 100), &xn));  // rd = 0.6 > 0.5443
  EXPECT_FALSE(cam.undistort(Vec2(100, 100 - 56), &xn));  // rd = 0.56
  EXPECT_EQ(xn, Vec2(3, 3));
  Eigen::Vector3d ray(5, 5, 5);
  EXPECT_FALSE(cam.unproject(Vec2(100 + 60, 100), &ray));
  EXPECT_EQ(ray, Eigen::Vector3d(5, 5, 5));
  // rd = 0.5: r^3 - 2 r + 1 = (r - 1)(r^2 + r - 1) = 0. The root r = (sqrt(5) - 1) / 2 = 0.618 has
  // d(rd)/dr = 1 - 1.5 r^2 = 0.43 > 0 and is the real one; r = 1 is on the folded branch.
  ASSERT_TRUE(cam.undistort(Vec2(150, 100), &xn));
  EXPECT_NEAR(xn.x(), (std::sqrt(5.0) - 1.0) / 2.0, 1e-12);
  EXPECT_NEAR(xn.y(), 0.0, 1e-15);
  // Over the whole plane, for models that fold (radially or with tangential terms), every accepted
  // root is on the one-to-one branch (det J > 0) and re-distorts to the pixel; the rest fail.
  struct Folding {
    DistortionModel m;
    Vec4 D;
  };
  for (const Folding& f : {Folding{DistortionModel::kRadTan, Vec4(-0.5, 0, 0, 0)},
                           Folding{DistortionModel::kRadTan, Vec4(0.3, -1.0, 0, 0)},
                           Folding{DistortionModel::kRadTan, Vec4(-0.5, 0, 0.05, -0.03)},
                           Folding{DistortionModel::kEquidistant, Vec4(-0.5, 0, 0, 0)},
                           Folding{DistortionModel::kEquidistant, Vec4(0.2, -0.6, 0, 0)}}) {
    const CameraModel c(1001, 1001, Vec4(100, 100, 500, 500), f.m, f.D);
    int accepted = 0, rejected = 0;
    for (int i = 0; i < 400; ++i)
      for (int a = 0; a < 8; ++a) {
        const double rd = 0.0025 * i, ang = a * std::numbers::pi / 4.0 + 0.1;
        const Vec2 uv(500 + 100 * rd * std::cos(ang), 500 + 100 * rd * std::sin(ang));
        Vec2 x;
        if (!c.undistort(uv, &x)) {
          ++rejected;
          continue;
        }
        Mat22 J;
        EXPECT_LT((c.distort(x, &J) - uv).norm(), 1e-9);
        EXPECT_GT(J.determinant(), 0.0);
        ++accepted;
      }
    EXPECT_GT(accepted, 1500);  // everything inside the fold radius (rd < ~0.54 .. 0.8)
    EXPECT_GT(rejected, 400);   // everything beyond it
  }
  // Garbage in: non-finite pixels fail cleanly.
  EXPECT_FALSE(cam.undistort(Vec2(std::nan(""), 10), &xn));
  EXPECT_FALSE(cam.undistort(Vec2(std::numeric_limits<double>::infinity(), 10), &xn));
}

TEST(Camera, ValidateNamesEachBadField) {
  const double nan = std::nan(""), inf = std::numeric_limits<double>::infinity();
  const CameraModel good = rpgStereoLeft();
  EXPECT_EQ(good.validate(), "");
  EXPECT_EQ(mvsecIndoorLeft().validate(), "");
  EXPECT_NE(CameraModel().validate(), "");  // default-constructed is not a usable camera

  auto startsWith = [](const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; };
  struct Case {
    CameraModel cam;
    std::string prefix;
  };
  const Vec4 F = good.intrinsics(), D = good.distortion();
  auto withF = [&](int i, double v) {
    Vec4 f = F;
    f[i] = v;
    return CameraModel(240, 180, f, DistortionModel::kRadTan, D);
  };
  auto withD = [&](int i, double v) {
    Vec4 d = D;
    d[i] = v;
    return CameraModel(240, 180, F, DistortionModel::kEquidistant, d);
  };
  const std::vector<Case> cases = {
      {CameraModel(0, 180, F, DistortionModel::kRadTan, D), "resolution:"},
      {CameraModel(240, 0, F, DistortionModel::kRadTan, D), "resolution:"},
      {CameraModel(-240, 180, F, DistortionModel::kRadTan, D), "resolution:"},
      {withF(0, 0.0), "intrinsics: fx"},
      {withF(0, -196.0), "intrinsics: fx"},
      {withF(0, nan), "intrinsics: fx"},
      {withF(0, inf), "intrinsics: fx"},
      {withF(1, 0.0), "intrinsics: fy"},
      {withF(1, nan), "intrinsics: fy"},
      {withF(1, inf), "intrinsics: fy"},
      {withF(2, nan), "intrinsics: cx"},
      {withF(2, -inf), "intrinsics: cx"},
      {withF(3, nan), "intrinsics: cy"},
      {withF(3, inf), "intrinsics: cy"},
      {withD(0, nan), "distortion_coeffs: coefficient 0"},
      {withD(1, inf), "distortion_coeffs: coefficient 1"},
      {withD(2, nan), "distortion_coeffs: coefficient 2"},
      {withD(3, -inf), "distortion_coeffs: coefficient 3"},
  };
  for (const Case& c : cases) {
    const std::string e = c.cam.validate();
    EXPECT_TRUE(startsWith(e, c.prefix)) << "got '" << e << "', want prefix '" << c.prefix << "'";
    EXPECT_EQ(e.find('\n'), std::string::npos);
  }
  // A negative principal point is legal (cropped sensors), as are large distortion coefficients.
  EXPECT_EQ(withF(2, -5.0).validate(), "");
  EXPECT_EQ(withD(0, 3.0).validate(), "");
}
