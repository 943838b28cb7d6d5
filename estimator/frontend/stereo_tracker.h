#pragma once
// Feature tracking on stereo time-surface images (paper Sec. "Tracking"):
//  1. temporal: pyramidal KLT from the previous left image to the current one; features whose
//     KLT fails are dropped at once; then a forward-backward check (track back, compare with the
//     start), a residual check (KLT patch error against the frame's median) and RANSAC on the
//     epipolar geometry between the two frames (fundamental matrix on normalised undistorted
//     points, so it is an essential-matrix test);
//  2. new features: the tracked ones are masked (a disc of min_distance) and Shi-Tomasi corners
//     (the selection of cv::goodFeaturesToTrack, with the quality threshold taken over the whole
//     image) are added from the unmasked regions until max_features exist;
//  3. stereo: KLT left -> right for tracked and new features, a right -> left check, and the
//     rig's epipolar constraint x1^T E x0 = 0 with E = [t]x R from T_C0toC1 (x_C1 = R x_C0 + t),
//     measured as the distance of the right point to the epipolar line in pixels, plus positive
//     triangulated depth in [stereo_min_depth, stereo_max_depth] and, for tracks matched in the
//     previous frame, a bounded depth change (the same residual check as in 1. too).
// Features keep one id across time and both cameras; right matches are redone every frame.
// track() runs the stages in order; they are public for benchmarks.
#include <array>
#include <cstdint>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "estimator/core/rig.h"
#include "estimator/frontend/corner_response.h"
#include "estimator/frontend/image_geometry.h"
#include "estimator/frontend/tracked_frame.h"

namespace esvio::frontend {

struct StereoTrackerOptions {
  /// Track on undistorted pinhole images (same intrinsics as the raw camera); output stays raw.
  bool undistort = false;
  /// Gaussian smoothing of the time surface before tracking: kernel size (odd, 0 = none).
  int smoothing_kernel = 3;

  int max_features = 150;
  double min_distance = 10.0;   ///< px between features (detector spacing and mask radius)
  double quality_level = 0.01;  ///< Shi-Tomasi: fraction of the image's best corner response
  int block_size = 3;           ///< Shi-Tomasi structure-tensor window
  int border = 4;               ///< px kept free at the image border
  /// Tracked features closer than this to an older one are merged into the older [px].
  double duplicate_distance = 2.0;

  /// px, square. 21 rather than 15: time-surface patches are smooth ramps with little
  /// structure, and the larger window cut the office scene's stereo outliers by a sixth.
  int klt_window = 21;
  int klt_levels = 2;  ///< pyramid levels above the base (forImageWidth: 3 from 960 px)
  int klt_iterations = 30;
  double klt_epsilon = 0.01;
  /// Forward-backward distance [px]. 0.5 rather than 1: the tracks that come back within 1 px
  /// but not within 0.5 px carry most of the temporal error tail (office: mean 1.01 -> 0.88 px).
  double fb_threshold = 0.5;
  /// KLT residual check: a track whose final patch residual (OpenCV's mean absolute grey
  /// difference per window pixel) exceeds this many times the frame's median residual is
  /// dropped (0 = off). Time-surface patches change shape with the motion, so the residual has
  /// no fixed scale; relative to the median it flags the patches that no longer match (a
  /// feature slid along an edge or onto another structure), which make the error tail.
  double klt_error_ratio = 2.0;

  /// Drift correction against the feature's first appearance [px, 0 = off]: after the
  /// frame-to-frame KLT, each track is aligned once more (base level only) from the image it was
  /// detected in, starting at its tracked position; when that alignment converges within this
  /// radius of the tracked position it replaces it. Frame-to-frame KLT accumulates the small
  /// bias of every step (a time-surface patch changes shape with the motion), while the first
  /// appearance is a fixed reference; when it no longer matches (the alignment moves further,
  /// fails, or its residual exceeds anchor_error_ratio x the frame's median frame-to-frame
  /// residual) the frame-to-frame position is kept, so no track is lost by the check.
  /// Off by default: it lowers the drift and, without the residual gate, lowered the events ATE
  /// by 21-51 % on three datasets, but it then follows anchors born inside an event burst (ATE
  /// after a burst 0.0047 -> 0.0233 m); with the gate the gain is mixed
  /// (estimator/frontend/README.md).
  double anchor_refine_radius = 0.0;
  /// Residual gate of the anchor alignment (0 = none), as a multiple of the frame's median
  /// frame-to-frame KLT residual.
  double anchor_error_ratio = 2.0;

  bool temporal_ransac = true;
  double ransac_threshold = 1.0;  ///< px (distance to the epipolar line)
  double ransac_confidence = 0.99;

  bool stereo = true;
  double stereo_fb_threshold = 0.5;        ///< right -> left check [px]
  double stereo_error_ratio = 2.0;         ///< as klt_error_ratio, for the left -> right KLT
  double stereo_epipolar_threshold = 1.0;  ///< distance to the rig's epipolar line [px]
  double stereo_min_depth = 0.1;           ///< m, left camera
  double stereo_max_depth = 200.0;         ///< m
  /// A tracked feature matched in the previous frame must keep its depth within this relative
  /// change (0 = off): between frames at 20-30 Hz the depth of a point changes by v dt / Z, a
  /// few per cent, while a right match that slid along a repeated pattern or an edge parallel
  /// to the baseline jumps by a whole period.
  double stereo_depth_change = 0.1;
  /// Depth of the first right-camera guess for a new feature when the previous frame gave no
  /// stereo depths [m].
  double stereo_init_depth = 3.0;

  /// Empty when valid, else "field: reason".
  std::string validate() const;

  /// The defaults (tuned for 640 px wide sensors) with the pixel scales (feature spacing, KLT
  /// window, pyramid depth, feature count) scaled to an image `width` px wide.
  static StereoTrackerOptions forImageWidth(int width);
};

/// Counts of the last frame (what each check removed).
struct TrackerStats {
  int tracked = 0;  ///< features carried over from the previous frame
  /// The temporal KLT started from a rotation prediction (setRotationPrior) this frame.
  bool rotation_prior = false;
  int anchor_refined = 0;  ///< tracks moved onto their first appearance (anchor_refine_radius)
  int lost_klt = 0;
  int lost_fb = 0;
  int lost_error = 0;  ///< KLT residual above klt_error_ratio x median
  int lost_ransac = 0;
  int lost_duplicate = 0;
  int detected = 0;
  int stereo_matched = 0;
  int stereo_lost_klt = 0;
  int stereo_lost_fb = 0;
  int stereo_lost_error = 0;
  int stereo_lost_epipolar = 0;
  int stereo_lost_depth = 0;  ///< depth out of range or jumped (stereo_depth_change)
};

class StereoTracker {
 public:
  /// Throws std::invalid_argument naming the bad option or calibration field.
  StereoTracker(const core::RigCalibration& rig, const StereoTrackerOptions& options = {});

  /// Tracks one stereo pair of raw time-surface images (CV_8UC1, sensor size) at camera time t.
  TrackedFrame track(double t, const cv::Mat& left, const cv::Mat& right);

  /// For the next frame only: the left camera's rotation since the previous frame
  /// (x_Ccur = R_CprevToCcur x_Cprev for a point at infinity, e.g. from the gyro). The temporal
  /// KLT then starts each feature at its pure-rotation prediction instead of where it was.
  void setRotationPrior(const core::Mat3& R_CprevToCcur);

  /// 1 (the default), or 2: track() computes the detector's corner response (left) and the right
  /// pyramid on a second thread, which then joins the temporal KLT, and starts the stereo KLT of
  /// the tracks carried over there while new ones are detected; the KLT batches are shared
  /// chunk by chunk. Nothing depends on what it overlaps or on who ran a chunk, so the tracks
  /// are bit-identical. EventFrontend sets it from frontend.threads. Throws std::invalid_argument
  /// for anything else.
  void setThreads(int threads);

  // Stages of track(), in this order.
  void beginFrame(double t, const cv::Mat& left, const cv::Mat& right);
  void trackTemporal();
  void detectNew();
  void matchStereo();
  TrackedFrame endFrame();

  const TrackerStats& stats() const { return stats_; }
  const StereoTrackerOptions& options() const { return opt_; }
  const ImageGeometry& geometry(int cam) const { return geom_[cam]; }
  /// Working images of the current frame (after undistortion and smoothing), for tools.
  const cv::Mat& workingImage(int cam) const { return work_[cam]; }
  /// Drops every track (the next frame starts from detection).
  void reset();

  /// Distance [px in the right image] of the right point to the epipolar line of the left one.
  double epipolarDistance(const core::Vec2& xn0, const core::Vec2& xn1) const;
  /// Depths (left, right) of the stereo point by least squares; false when degenerate.
  bool stereoDepth(const core::Vec2& xn0, const core::Vec2& xn1, double* d0, double* d1) const;

 private:
  struct Track {
    uint64_t id;
    cv::Point2f uv;  ///< working left image
    int age;
    bool has_right = false;
    cv::Point2f uv_right;  ///< working right image
    double depth = 0.0;    ///< left depth when has_right
    long birth_frame = 0;  ///< frame index of the detection (anchor_refine_radius)
    cv::Point2f birth_uv;  ///< position at detection
  };
  void refineOnAnchors(std::vector<Track>* tracks, float err_limit);
  /// beginFrame in parts, so that track() can make the right image on a second thread: the
  /// checks of both images, the left working image and the frame's bookkeeping; one camera's
  /// working image (undistorted, smoothed).
  void startFrame(double t, const cv::Mat& left, const cv::Mat& right);
  void prepareWorking(int cam, const cv::Mat& raw);
  void buildPyramid(const cv::Mat& work, std::vector<cv::Mat>* pyr) const;
  /// The detector's Shi-Tomasi response of the working left image into corners_
  /// (response_ready_ after it).
  void cornerResponse();
  /// The temporal KLT in three parts, so that track() can share the KLT between two threads:
  /// the starting points and guesses of every track (false, and no tracks, when there is no
  /// previous frame or nothing to track); the forward-backward KLT of points [begin, end)
  /// (reads only the batch and the two left pyramids); then the checks.
  struct KltBatch;
  bool beginTemporal(KltBatch* batch);
  void temporalKlt(KltBatch* batch, size_t begin, size_t end) const;
  void finishTemporal(const KltBatch& batch);
  /// Stereo matching in three parts, so that track() can match the tracks carried over while
  /// new ones are detected: the first right guesses of tracks [begin, end) (reads tracks_); the
  /// KLT left -> right and back of a batch (reads only the batch and the two pyramids, so it may
  /// run while tracks_ grows); then the checks, in one go for all tracks (the error limit is a
  /// median over all of them).
  struct StereoBatch;
  StereoBatch stereoGuesses(size_t begin, size_t end) const;
  void stereoKlt(StereoBatch* batch, size_t begin, size_t end) const;
  void finishStereo(const StereoBatch& all);
  bool inside(const cv::Point2f& p) const;
  /// Where a feature at uv (working left image) goes under rotation_prior_; uv when it cannot.
  cv::Point2f predict(const cv::Point2f& uv) const;

  StereoTrackerOptions opt_;
  core::RigCalibration rig_;
  std::array<ImageGeometry, 2> geom_;
  core::Mat3 R_C0toC1_;
  core::Vec3 p_C0inC1_;
  core::Mat3 E_;  ///< [t]x R
  cv::Size win_;
  double t_ = 0.0;
  std::array<cv::Mat, 2> work_;
  ShiTomasiResponse corners_;  ///< the detector's response
  cv::Mat mask_;               ///< the detector's mask (tracked features excluded)
  int threads_ = 1;
  bool response_ready_ = false;   ///< corners_ is this frame's
  bool right_pyr_ready_ = false;  ///< right_pyr_ is this frame's
  std::vector<cv::Mat> prev_pyr_, cur_pyr_, right_pyr_;
  std::vector<Track> tracks_;
  uint64_t next_id_ = 0;
  double last_median_depth_ = 0.0;
  TrackerStats stats_;
  long frame_ = 0;  ///< index of the current frame
  std::map<long, cv::Mat>
      anchors_;  ///< working left image of each frame with live tracks born in it
  bool has_rotation_prior_ = false;
  core::Mat3 rotation_prior_ = core::Mat3::Identity();
};

}  // namespace esvio::frontend
