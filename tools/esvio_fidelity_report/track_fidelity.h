#pragma once
// The front-end's view of simulator fidelity (issue 12): the same event front-end, with the same
// options, run on the signal events of two simulations of one scene, rig, motion and seed, each
// scored against the same ground truth (frontend_eval::TrackEvaluator: the true trajectory and
// depth re-rendered at every frame time). If the fast simulator's events are faithful, the
// tracker cannot tell: its temporal error must match the dense reference's.
#include "estimator/frontend/event_frontend.h"
#include "estimator/frontend_eval/track_truth.h"
#include "simulator/motion/se3_spline.h"
#include "simulator/render/scene.h"
#include "simulator/sim/fidelity.h"

namespace esvio::tools {

/// Front-end quality on one run. Frames at options.frame_rate from the run's first event; the
/// gyro prediction (when on) gets the trajectory's exact angular velocity at 1 kHz (IMU clock,
/// t_imu = t_cam + rig.timeshift_cam_imu), so both runs see the same prior.
frontend::truth::TrackQuality trackRun(const sim::RunRecord& run, const core::RigCalibration& rig,
                                       const render::Scene& scene, const sim::Se3Spline& trajectory,
                                       const frontend::EventFrontendOptions& options);

}  // namespace esvio::tools
