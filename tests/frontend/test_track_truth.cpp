// The track ground-truth evaluator (estimator/frontend_eval) on hand-made frames with known
// answers: a fronto-parallel plane, exact and perturbed feature positions, a depth edge.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "estimator/frontend_eval/track_truth.h"

using namespace esvio;
using namespace esvio::frontend;

namespace {

constexpr int kW = 200, kH = 100;
constexpr double kF = 100.0, kBaseline = 0.1, kZ = 2.0;

/// Pinhole stereo, right camera 0.1 m along +x of the left one (x_C1 = x_C0 - (0.1, 0, 0)).
core::RigCalibration rig() {
  core::RigCalibration r;
  for (int i = 0; i < 2; ++i)
    r.cam[i].model = core::CameraModel(kW, kH, core::Vec4(kF, kF, (kW - 1) / 2.0, (kH - 1) / 2.0),
                                       core::DistortionModel::kRadTan, core::Vec4::Zero());
  r.cam[1].T_CtoI = core::Pose(core::Quat::Identity(), core::Vec3(kBaseline, 0, 0));
  return r;
}

/// Camera poses in the world with the left camera at p_C0inW, axes aligned with the world.
std::array<core::Pose, 2> poses(const core::Vec3& p_C0inW) {
  const core::Pose T_C0toW(core::Quat::Identity(), p_C0inW);
  return {T_C0toW, T_C0toW * core::Pose(core::Quat::Identity(), core::Vec3(kBaseline, 0, 0))};
}

TrackedFeature feature(uint64_t id, int age, const core::Vec2& uv0, const core::Vec2* uv1 = nullptr) {
  TrackedFeature f;
  f.id = id;
  f.age = age;
  f.uv[0] = uv0;
  if (uv1) {
    f.has_right = true;
    f.uv[1] = *uv1;
  }
  return f;
}

}  // namespace

TEST(TrackTruth, PercentilesAreNearestRank) {
  const truth::Percentiles p = truth::percentiles({5, 1, 4, 2, 3, 6, 7, 8, 9, 10});
  EXPECT_EQ(p.n, 10u);
  EXPECT_DOUBLE_EQ(p.mean, 5.5);
  EXPECT_DOUBLE_EQ(p.p50, 6.0);  // element 5 of 1..10
  EXPECT_DOUBLE_EQ(p.p90, 10.0);
  EXPECT_DOUBLE_EQ(p.max, 10.0);
  EXPECT_EQ(truth::percentiles({}).n, 0u);
}

TEST(TrackTruth, DepthAtRejectsEdgesHolesAndBorders) {
  cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  depth(cv::Rect(100, 0, 100, kH)).setTo(4.0f);  // a step at x = 100
  depth.at<float>(50, 20) = std::numeric_limits<float>::infinity();
  double z = 0;
  ASSERT_TRUE(truth::depthAt(depth, {50.3, 40.7}, 0.05, &z));
  EXPECT_DOUBLE_EQ(z, kZ);
  EXPECT_FALSE(truth::depthAt(depth, {99.5, 40}, 0.05, &z));  // neighbourhood spans the step
  EXPECT_TRUE(truth::depthAt(depth, {99.5, 40}, 1.5, &z));     // 4 / 2 - 1 = 1 < 1.5
  EXPECT_FALSE(truth::depthAt(depth, {20.5, 49.5}, 0.05, &z)); // no surface
  EXPECT_FALSE(truth::depthAt(depth, {0.5, 40}, 0.05, &z));    // border
  EXPECT_FALSE(truth::depthAt(depth, {kW - 1.5, 40}, 0.05, &z));
}

// A plane at Z = 2 m; the camera moves 0.2 m along +x, so a landmark's image moves by
// -f * 0.2 / 2 = -10 px. Exact tracks score 0 px, a track 3 px off scores 3 px; stereo: the true
// right pixel is f * b / Z = 5 px to the left.
TEST(TrackTruth, ScoresTemporalAndStereoErrorsExactly) {
  const cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  truth::TrackEvaluator ev(rig());
  const core::Vec2 a(60, 40), b(120, 70);
  const core::Vec2 a_r = a - core::Vec2(5, 0), b_r_bad = b - core::Vec2(5, 0) + core::Vec2(0, 2.5);
  TrackedFrame f0;
  f0.t = 0.0;
  f0.features = {feature(1, 1, a, &a_r), feature(2, 1, b, &b_r_bad)};
  ev.addFrame(f0, poses(core::Vec3::Zero()), depth);
  EXPECT_TRUE(ev.temporalErrors().empty());  // new features have no temporal error

  TrackedFrame f1;
  f1.t = 0.1;
  const core::Vec2 shift(-10, 0);
  f1.features = {feature(1, 2, a + shift), feature(2, 2, b + shift + core::Vec2(0, 3)),
                 feature(3, 1, {150, 20})};
  ev.addFrame(f1, poses(core::Vec3(0.2, 0, 0)), depth);
  ASSERT_EQ(ev.temporalErrors().size(), 2u);
  EXPECT_NEAR(ev.temporalErrors()[0], 0.0, 1e-9);
  EXPECT_NEAR(ev.temporalErrors()[1], 3.0, 1e-9);
  ASSERT_EQ(ev.stereoErrors().size(), 2u);
  EXPECT_NEAR(ev.stereoErrors()[0], 0.0, 1e-9);
  EXPECT_NEAR(ev.stereoErrors()[1], 2.5, 1e-9);

  const truth::TrackQuality q = ev.summary();
  EXPECT_EQ(q.frames, 2u);
  EXPECT_EQ(q.tracks, 3u);
  EXPECT_DOUBLE_EQ(q.features_per_frame, 2.5);
  EXPECT_DOUBLE_EQ(q.stereo_precision, 0.5);  // 2.5 px > 2 px tolerance
  EXPECT_DOUBLE_EQ(q.stereo_ratio, 2.0 / 5.0);
  EXPECT_NEAR(q.temporal_error.mean, 1.5, 1e-9);
  EXPECT_DOUBLE_EQ(q.track_length.max, 2.0);
  EXPECT_EQ(q.no_truth, 0u);
}

// The same frames with keepSamples: one record per scored sample, with its track, frame, age and
// signed error vector (tracked minus true), in the order scored; none without keepSamples.
TEST(TrackTruth, SamplesCarryTrackAgeAndSignedErrorVectors) {
  const cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  truth::TrackEvaluator quiet(rig()), ev(rig());
  ev.keepSamples(true);
  const core::Vec2 a(60, 40), b(120, 70);
  const core::Vec2 a_r = a - core::Vec2(5, 0) + core::Vec2(-1.5, 0.5);
  TrackedFrame f0;
  f0.features = {feature(1, 1, a, &a_r), feature(2, 1, b)};
  TrackedFrame f1;
  f1.t = 0.1;
  f1.features = {feature(1, 2, a + core::Vec2(-10, 0)), feature(2, 2, b + core::Vec2(-10 + 2, -1))};
  for (truth::TrackEvaluator* e : {&quiet, &ev}) {
    e->addFrame(f0, poses(core::Vec3::Zero()), depth);
    e->addFrame(f1, poses(core::Vec3(0.2, 0, 0)), depth);
  }
  EXPECT_TRUE(quiet.samples().empty());
  const std::vector<truth::ErrorSample>& s = ev.samples();
  ASSERT_EQ(s.size(), 3u);
  EXPECT_EQ(s[0].id, 1u);  // frame 0: the right match of feature 1
  EXPECT_EQ(s[0].frame, 0u);
  EXPECT_EQ(s[0].kind, 1);
  EXPECT_EQ(s[0].age, 1);
  EXPECT_NEAR(s[0].ex, -1.5, 1e-9);
  EXPECT_NEAR(s[0].ey, 0.5, 1e-9);
  EXPECT_EQ(s[1].id, 1u);  // frame 1: feature 1 exact
  EXPECT_EQ(s[1].frame, 1u);
  EXPECT_EQ(s[1].kind, 0);
  EXPECT_EQ(s[1].age, 2);
  EXPECT_NEAR(std::hypot(s[1].ex, s[1].ey), 0.0, 1e-9);
  EXPECT_EQ(s[2].id, 2u);  // feature 2: 2 px right of and 1 px above the truth
  EXPECT_EQ(s[2].kind, 0);
  EXPECT_NEAR(s[2].u, b.x() - 8, 1e-9);
  EXPECT_NEAR(s[2].v, b.y() - 1, 1e-9);
  EXPECT_NEAR(s[2].ex, 2.0, 1e-9);
  EXPECT_NEAR(s[2].ey, -1.0, 1e-9);
}

// One feature tracked 45 frames on a static camera, drifting 0.1 px per frame: at age a its
// error is 0.1 (a - 1) px. Each age bin must hold exactly its ages and their mean error.
TEST(TrackTruth, TemporalErrorIsSplitByAgeIntoTheDocumentedBins) {
  const cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  truth::TrackEvaluator ev(rig());
  const core::Vec2 a(60, 40);
  for (int age = 1; age <= 45; ++age) {
    TrackedFrame f;
    f.t = 0.1 * age;
    f.features = {feature(1, age, a + core::Vec2(0.1 * (age - 1), 0))};
    ev.addFrame(f, poses(core::Vec3::Zero()), depth);
  }
  const truth::TrackQuality q = ev.summary();
  // Bins 2, 3-5, 6-10, 11-20, 21-40, > 40 (here 41-45).
  const int lo[] = {2, 3, 6, 11, 21, 41}, hi[] = {2, 5, 10, 20, 40, 45};
  ASSERT_EQ(q.temporal_by_age.size(), 6u);
  std::size_t total = 0;
  for (std::size_t b = 0; b < 6; ++b) {
    const auto& e = q.temporal_by_age[b];
    EXPECT_EQ(e.n, static_cast<std::size_t>(hi[b] - lo[b] + 1)) << "bin " << b;
    EXPECT_NEAR(e.mean, 0.1 * ((lo[b] + hi[b]) / 2.0 - 1.0), 1e-9) << "bin " << b;
    EXPECT_NEAR(e.max, 0.1 * (hi[b] - 1), 1e-9) << "bin " << b;
    total += e.n;
  }
  EXPECT_EQ(total, q.temporal_error.n);
}

TEST(TrackTruth, FeaturesDetectedOnDepthEdgesAreCountedNotScored) {
  cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  depth(cv::Rect(100, 0, 100, kH)).setTo(4.0f);
  truth::TrackEvaluator ev(rig());
  TrackedFrame f0;
  f0.features = {feature(7, 1, {100.0, 50.0})};
  ev.addFrame(f0, poses(core::Vec3::Zero()), depth);
  TrackedFrame f1;
  f1.features = {feature(7, 2, {90.0, 50.0})};
  ev.addFrame(f1, poses(core::Vec3(0.2, 0, 0)), depth);
  EXPECT_TRUE(ev.temporalErrors().empty());
  EXPECT_EQ(ev.summary().no_truth, 1u);
}

TEST(TrackTruth, TracksWhosePointLeftTheViewAreCountedNotScored) {
  // A point 2 m ahead near the image's right edge (u = 180); the camera then moves 0.5 m to the
  // left, so the point is at u = 205, beyond the border (199), while the tracker still reports
  // the feature inside.
  cv::Mat depth(kH, kW, CV_32FC1, cv::Scalar(kZ));
  truth::TrackEvaluator ev(rig());
  TrackedFrame f0;
  f0.features = {feature(3, 1, {180.0, 50.0}), feature(4, 1, {60.0, 50.0})};
  ev.addFrame(f0, poses(core::Vec3::Zero()), depth);
  TrackedFrame f1;
  f1.features = {feature(3, 2, {190.0, 50.0}), feature(4, 2, {70.0, 50.0})};
  ev.addFrame(f1, poses(core::Vec3(-0.5, 0, 0)), depth);
  // Feature 4's point is at 60 + 25 = 85 px: scored (error 15 px); feature 3's at 205 px: not.
  ASSERT_EQ(ev.temporalErrors().size(), 1u);
  EXPECT_NEAR(ev.temporalErrors()[0], 15.0, 1e-9);
  EXPECT_EQ(ev.summary().temporal_out_of_view, 1u);
  EXPECT_EQ(ev.summary().temporal_error.n, 1u);
}

TEST(TrackTruth, ProjectionIsVisibleOnlyWhereTheLensModelIsOneToOne) {
  // Strong barrel distortion (k1 = -0.4): the distorted radius r (1 + k1 r^2) peaks at
  // r = 1 / sqrt(3 |k1|) = 0.913 and folds back, so a point far off axis lands inside the image.
  const core::CameraModel m(640, 480, core::Vec4(300, 300, 319.5, 239.5),
                            core::DistortionModel::kRadTan, core::Vec4(-0.4, 0, 0, 0));
  core::Vec2 uv;
  EXPECT_TRUE(truth::visibleProjection(m, core::Vec3(0.3, 0.1, 1.0), &uv));
  const core::Vec3 folded(1.6, 0.0, 1.0);  // r = 1.6: r_d = 1.6 (1 - 0.4 * 2.56) = -0.038
  ASSERT_TRUE(m.project(folded, &uv));
  EXPECT_GT(uv.x(), 0.0);
  EXPECT_LT(uv.x(), 639.0);  // inside the image ...
  EXPECT_FALSE(truth::visibleProjection(m, folded, &uv));  // ... but not where the point is
  EXPECT_FALSE(truth::visibleProjection(m, core::Vec3(0.0, 0.0, -1.0), &uv));  // behind
  EXPECT_FALSE(truth::visibleProjection(m, core::Vec3(2.0, 0.0, 1.0), &uv));   // r_d < 0: outside
}

TEST(TrackTruth, BadInputThrowsNamingTheProblem) {
  truth::TruthOptions o;
  o.stereo_tolerance = 0.0;
  try {
    truth::TrackEvaluator ev(rig(), o);
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("stereo_tolerance"), std::string::npos) << e.what();
  }
  truth::TrackEvaluator ev(rig());
  EXPECT_THROW(ev.addFrame(TrackedFrame{}, poses(core::Vec3::Zero()), cv::Mat(10, 10, CV_32FC1)),
               std::invalid_argument);
}
