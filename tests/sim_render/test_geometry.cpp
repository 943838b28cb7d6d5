// Geometric accuracy of the renderer against core::CameraModel: where points land (pinhole and
// radtan-distorted), and the depth of analytic planes.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "simulator/render/renderer.h"
#include "tests/sim_render/render_fixtures.h"

namespace esvio::render {
namespace {

using test::context;

struct CornerStats {
  int n = 0;
  double max_err = 0.0, sum_err = 0.0;
  Eigen::Vector2d sum_vec = Eigen::Vector2d::Zero();  ///< to expose a systematic offset
};

// Locates the inner checkerboard corners of the plane with cv::cornerSubPix, starting 0.8 px away
// from the analytic projection, and returns the error statistics against the projection.
CornerStats checkerCorners(const cv::Mat& intensity, const core::CameraModel& cam,
                           const core::Pose& T_CtoW, const core::Pose& T_MtoW, int win) {
  CornerStats s;
  const core::Pose T_WtoC = T_CtoW.inverse();
  for (int i = 1; i < 8; ++i) {
    for (int j = 1; j < 8; ++j) {
      const Eigen::Vector3d p_C = T_WtoC * (T_MtoW * Eigen::Vector3d(i / 8.0, j / 8.0, 0.0));
      core::Vec2 uv;
      if (!cam.project(p_C, &uv) || !cam.inImage(uv, win + 3)) continue;
      std::vector<cv::Point2f> pts = {cv::Point2f(static_cast<float>(uv.x() + 0.6),
                                                  static_cast<float>(uv.y() - 0.5))};
      cv::cornerSubPix(intensity, pts, cv::Size(win, win), cv::Size(-1, -1),
                       cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
      const double e = std::hypot(pts[0].x - uv.x(), pts[0].y - uv.y());
      s.max_err = std::max(s.max_err, e);
      s.sum_err += e;
      s.sum_vec += Eigen::Vector2d(pts[0].x - uv.x(), pts[0].y - uv.y());
      ++s.n;
    }
  }
  return s;
}

TEST(RenderGeometry, CheckerCornersPinholeWithinQuarterPixel) {
  const auto dir = esvio::test::scratchDir();
  Scene scene = test::unlitScene();
  const core::Pose T_MtoW(Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 0.1, 1).normalized()) *
                              core::Quat::Identity(),
                          Eigen::Vector3d(-0.4, 0.3, 0.1));
  scene.addModel(test::writeCheckerPlane(dir), T_MtoW);
  const core::CameraModel cam = test::pinhole(640, 480, 520.0, 331.3, 247.8);
  const core::Pose T_CtoW =
      lookAt(T_MtoW * Eigen::Vector3d(0.35, 0.25, 1.05), T_MtoW * Eigen::Vector3d(0.5, 0.5, 0.0),
             T_MtoW.R() * Eigen::Vector3d::UnitY());
  for (int k : {1, 2, 3}) {
    RendererOptions opt;
    opt.supersampling = k;
    Renderer r(context(), scene, opt);
    const RenderResult out = r.render(T_CtoW, cam);
    const CornerStats s = checkerCorners(out.intensity, cam, T_CtoW, T_MtoW, 5);
    std::cout << "pinhole k=" << k << ": " << s.n << " corners, mean " << s.sum_err / s.n
              << " px, max " << s.max_err << " px, mean vector " << (s.sum_vec / s.n).transpose()
              << "\n";
    EXPECT_EQ(s.n, 49);
    EXPECT_LT((s.sum_vec / s.n).norm(), 0.05) << "systematic offset, supersampling " << k;
    EXPECT_LT(s.max_err, 0.25) << "supersampling " << k;
    EXPECT_LT(s.sum_err / s.n, 0.1) << "supersampling " << k;
  }
}

TEST(RenderGeometry, CheckerCornersRadTanLandAtProjectWithinQuarterPixel) {
  const auto dir = esvio::test::scratchDir();
  Scene scene = test::unlitScene();
  const core::Pose T_MtoW;  // plane in the world z = 0 plane
  scene.addModel(test::writeCheckerPlane(dir), T_MtoW);
  const core::CameraModel cam = test::davis240();
  // Close enough that the board fills the strongly distorted image corners.
  const core::Pose T_CtoW = lookAt({0.47, 0.52, 0.62}, {0.5, 0.5, 0.0}, Eigen::Vector3d::UnitY());
  Renderer r(context(), scene);
  const RenderResult out = r.render(T_CtoW, cam);
  cv::imwrite((dir / "radtan_checker.png").string(), out.intensity * 255.0);
  const CornerStats s = checkerCorners(out.intensity, cam, T_CtoW, T_MtoW, 4);
  std::cout << "radtan DAVIS240: " << s.n << " corners, mean " << s.sum_err / s.n << " px, max "
            << s.max_err << " px\n";
  EXPECT_GE(s.n, 25);
  EXPECT_LT(s.max_err, 0.25);
  EXPECT_LT(s.sum_err / s.n, 0.1);
}

// The edges of a fronto-parallel white rectangle, measured from the anti-aliased coverage of the
// boundary pixels, sit where the camera projects its vertices.
TEST(RenderGeometry, QuadVerticesProjectExactly) {
  const auto dir = esvio::test::scratchDir();
  const core::Pose T_CtoW(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, -2, 0.5).normalized()) *
                              core::Quat::Identity(),
                          Eigen::Vector3d(1.0, 2.0, 3.0));
  const double Z = 2.0, X0 = -0.4, X1 = 0.5, Y0 = -0.3, Y1 = 0.35;
  auto W = [&](double x, double y) { return T_CtoW * Eigen::Vector3d(x, y, Z); };
  Scene scene = test::unlitScene();
  scene.addModel(test::writeQuad(dir, "quad", W(X0, Y0), W(X1, Y0), W(X1, Y1), W(X0, Y1)), {});
  const core::CameraModel cam = test::pinhole(320, 240, 300.0, 161.7, 118.2);
  RendererOptions opt;
  opt.supersampling = 8;  // coverage resolved to 1/64 px^2 per sample row
  Renderer r(context(), scene, opt);
  const cv::Mat I = r.render(T_CtoW, cam).intensity;
  const double f = 300.0, cx = 161.7, cy = 118.2;
  const double uL = f * X0 / Z + cx, uR = f * X1 / Z + cx, vT = f * Y0 / Z + cy, vB = f * Y1 / Z + cy;
  // Along a row (column) through the middle: edge = boundary of the first fully covered pixel
  // minus the coverage of the partial pixel before it.
  const int row = static_cast<int>(std::lround((vT + vB) / 2)), col = static_cast<int>(std::lround((uL + uR) / 2));
  auto edge = [](const std::vector<float>& prof, bool rising) {
    for (size_t i = 1; i + 1 < prof.size(); ++i) {
      if (rising && prof[i] > 0.999f) return static_cast<double>(i) - 0.5 - prof[i - 1];
      if (!rising && prof[i] > 0.999f && prof[i + 1] <= 0.999f)
        return static_cast<double>(i) + 0.5 + prof[i + 1];
    }
    return -1.0;
  };
  std::vector<float> rp(static_cast<size_t>(I.cols)), cp(static_cast<size_t>(I.rows));
  for (int x = 0; x < I.cols; ++x) rp[static_cast<size_t>(x)] = I.at<float>(row, x);
  for (int y = 0; y < I.rows; ++y) cp[static_cast<size_t>(y)] = I.at<float>(y, col);
  const double eL = edge(rp, true) - uL, eR = edge(rp, false) - uR;
  const double eT = edge(cp, true) - vT, eB = edge(cp, false) - vB;
  std::cout << "quad edge errors [px]: left " << eL << " right " << eR << " top " << eT
            << " bottom " << eB << "\n";
  for (double e : {eL, eR, eT, eB}) EXPECT_LT(std::abs(e), 0.1);
  // Total coverage = projected area.
  const double area = (uR - uL) * (vB - vT);
  EXPECT_NEAR(cv::sum(I)[0], area, 0.002 * area);
}

// Plane n . X = d in the camera frame; expected depth of pixel ray (xn, 1) is d / (n . (xn, 1)).
void checkPlaneDepth(const core::CameraModel& cam, const Eigen::Vector3d& n_C, double d,
                     int supersampling, double* max_rel) {
  const auto dir = esvio::test::scratchDir();
  const core::Pose T_CtoW(Eigen::AngleAxisd(-1.1, Eigen::Vector3d(0.3, 1, 0.2).normalized()) *
                              core::Quat::Identity(),
                          Eigen::Vector3d(-3.0, 12.0, 1.5));
  const Eigen::Vector3d P0 = n_C * d;  // closest plane point to the camera
  const Eigen::Vector3d e1 = n_C.unitOrthogonal(), e2 = n_C.cross(e1);
  const double L = 60.0;  // covers the whole view even at grazing slant
  Scene scene = test::unlitScene();
  scene.addModel(test::writeQuad(dir, "plane", T_CtoW * (P0 - L * e1 - L * e2),
                                 T_CtoW * (P0 + L * e1 - L * e2), T_CtoW * (P0 + L * e1 + L * e2),
                                 T_CtoW * (P0 - L * e1 + L * e2), 0.7),
                 {});
  RendererOptions opt;
  opt.supersampling = supersampling;
  Renderer r(context(), scene, opt);
  const cv::Mat D = r.render(T_CtoW, cam).depth;
  *max_rel = 0.0;
  int checked = 0;
  for (int v = 0; v < cam.height(); ++v)
    for (int u = 0; u < cam.width(); ++u) {
      core::Vec2 xn;
      ASSERT_TRUE(cam.undistort(core::Vec2(u, v), &xn));
      const double expected = d / n_C.dot(Eigen::Vector3d(xn.x(), xn.y(), 1.0));
      const double got = D.at<float>(v, u);
      ASSERT_TRUE(std::isfinite(got)) << "no surface at " << u << "," << v;
      *max_rel = std::max(*max_rel, std::abs(got - expected) / expected);
      ++checked;
    }
  EXPECT_EQ(checked, cam.width() * cam.height());
}

TEST(RenderGeometry, DepthOfFrontoParallelPlane) {
  for (int k : {1, 2}) {
    double rel = 0.0;
    checkPlaneDepth(test::pinhole(320, 240, 250.0, 158.3, 121.9), Eigen::Vector3d::UnitZ(), 2.0, k, &rel);
    std::cout << "fronto-parallel pinhole k=" << k << ": max relative depth error " << rel << "\n";
    EXPECT_LT(rel, 1e-4);
  }
  double rel = 0.0;
  checkPlaneDepth(test::davis240(), Eigen::Vector3d::UnitZ(), 2.0, 2, &rel);
  std::cout << "fronto-parallel radtan: max relative depth error " << rel << "\n";
  EXPECT_LT(rel, 1e-4);
}

TEST(RenderGeometry, DepthOfSlantedPlane) {
  const Eigen::Vector3d n = Eigen::Vector3d(0.55, -0.35, 1.0).normalized();  // ~35 deg slant
  for (int k : {1, 2}) {
    double rel = 0.0;
    checkPlaneDepth(test::pinhole(320, 240, 250.0, 158.3, 121.9), n, 2.5, k, &rel);
    std::cout << "slanted pinhole k=" << k << ": max relative depth error " << rel << "\n";
    EXPECT_LT(rel, 1e-4);
  }
  double rel = 0.0;
  checkPlaneDepth(test::davis240(), n, 2.5, 2, &rel);
  std::cout << "slanted radtan: max relative depth error " << rel << "\n";
  EXPECT_LT(rel, 1e-4);
}

// Depth edges are not blended: at the silhouette of a near plate in front of a far wall every
// pixel carries either the near or the far depth.
TEST(RenderGeometry, DepthEdgesTakeOneSurface) {
  const auto dir = esvio::test::scratchDir();
  Scene scene = test::unlitScene();
  scene.addModel(test::writeQuad(dir, "far", {-9, -9, 5}, {9, -9, 5}, {9, 9, 5}, {-9, 9, 5}), {});
  scene.addModel(test::writeQuad(dir, "near", {-0.31, -0.27, 1}, {0.23, -0.27, 1}, {0.23, 0.19, 1},
                                 {-0.31, 0.19, 1}),
                 {});
  for (const core::CameraModel& cam : {test::pinhole(240, 180, 200, 120.3, 88.6), test::davis240()}) {
    Renderer r(context(), scene);
    const cv::Mat D = r.render(core::Pose(), cam).depth;
    int near = 0, far = 0;
    for (int v = 0; v < D.rows; ++v)
      for (int u = 0; u < D.cols; ++u) {
        const float z = D.at<float>(v, u);
        if (std::abs(z - 1.0f) < 1e-4f) ++near;
        else if (std::abs(z - 5.0f) < 5e-4f) ++far;
        else ADD_FAILURE() << "blended depth " << z << " at " << u << "," << v;
      }
    EXPECT_GT(near, 1000);
    EXPECT_GT(far, 1000);
  }
}

TEST(RenderGeometry, RejectsBadOptionsAndCameras) {
  Scene scene = test::unlitScene();
  RendererOptions opt;
  opt.supersampling = 0;
  EXPECT_EQ(opt.validate(), "supersampling: must be in [1, 8]");
  EXPECT_THROW(Renderer(context(), scene, opt), std::invalid_argument);
  Renderer r(context(), scene);
  EXPECT_THROW(r.render(core::Pose(), test::pinhole(0, 10, 100, 5, 5)), std::invalid_argument);
  // An empty scene renders background and +inf depth.
  const RenderResult out = r.render(core::Pose(), test::pinhole(32, 24, 30, 16, 12));
  EXPECT_EQ(cv::countNonZero(out.intensity), 0);
  EXPECT_EQ(cv::countNonZero(out.depth == std::numeric_limits<float>::infinity()), 32 * 24);
}

}  // namespace
}  // namespace esvio::render
