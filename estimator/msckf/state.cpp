#include "estimator/msckf/state.h"

#include <cmath>

namespace esvio::msckf {

ImuState ImuState::boxplus(const Vec15& dx) const {
  ImuState o = *this;
  o.q_ItoG = (q_ItoG * core::expQuat(dx.segment<3>(0))).normalized();
  o.p_IinG += dx.segment<3>(3);
  o.v_IinG += dx.segment<3>(6);
  o.bg += dx.segment<3>(9);
  o.ba += dx.segment<3>(12);
  return o;
}

State::State(const StateOptions& opt, const core::RigCalibration& rig, const ImuState& imu0,
             const Mat15& P_imu, const CalibrationPriorStds& calib)
    : imu(imu0), imu_fej(imu0), opt_(opt), imu_noise_(rig.imu) {
  const double sigma_ext_rot = calib.sigma_ext_rot, sigma_ext_pos = calib.sigma_ext_pos;
  const double sigma_focal_center = calib.sigma_focal_center;
  const double sigma_distortion = calib.sigma_distortion;
  const double sigma_time_offset = calib.sigma_time_offset;
  P = P_imu;
  dt_cam_imu = rig.timeshift_cam_imu;
  for (int i = 0; i < 2; ++i) {
    cam[i].T_CtoI = rig.cam[i].T_CtoI;
    cam[i].model = rig.cam[i].model;
    if (opt_.calib_extrinsics) {
      cam[i].extrinsics = appendBlock(6);
      const int o = cam[i].extrinsics.offset;
      P.block<3, 3>(o, o).diagonal().setConstant(sigma_ext_rot * sigma_ext_rot);
      P.block<3, 3>(o + 3, o + 3).diagonal().setConstant(sigma_ext_pos * sigma_ext_pos);
    }
    if (opt_.calib_intrinsics) {
      cam[i].intrinsics = appendBlock(8);
      const int o = cam[i].intrinsics.offset;
      P.block<4, 4>(o, o).diagonal().setConstant(sigma_focal_center * sigma_focal_center);
      P.block<4, 4>(o + 4, o + 4).diagonal().setConstant(sigma_distortion * sigma_distortion);
    }
  }
  if (opt_.calib_time_offset) {
    time_offset = appendBlock(1);
    P(time_offset.offset, time_offset.offset) = sigma_time_offset * sigma_time_offset;
  }
}

Block State::appendBlock(int dim) {
  const int n = this->dim();
  Eigen::MatrixXd Pn = Eigen::MatrixXd::Zero(n + dim, n + dim);
  Pn.topLeftCorner(n, n) = P;
  P.swap(Pn);
  return Block{n, dim};
}

template <class F>
void State::forEachBlockMutable(F&& f) {
  f(imu_block);
  for (auto& [t, c] : clones) f(c.block);
  for (auto& [id, m] : map_points) f(m.block);
  for (auto& c : cam) {
    f(c.extrinsics);
    f(c.intrinsics);
  }
  f(time_offset);
}

void State::forEachBlock(const std::function<void(const Block&)>& f) const {
  const_cast<State*>(this)->forEachBlockMutable([&](Block& b) {
    if (b.active()) f(b);
  });
}

void State::removeBlock(Block* b) {
  if (!b->active()) return;
  const int o = b->offset, d = b->dim, n = dim();
  const int tail = n - o - d;
  Eigen::MatrixXd Pn(n - d, n - d);
  Pn.topLeftCorner(o, o) = P.topLeftCorner(o, o);
  Pn.topRightCorner(o, tail) = P.topRightCorner(o, tail);
  Pn.bottomLeftCorner(tail, o) = P.bottomLeftCorner(tail, o);
  Pn.bottomRightCorner(tail, tail) = P.bottomRightCorner(tail, tail);
  P.swap(Pn);
  *b = Block{};
  forEachBlockMutable([&](Block& other) {
    if (other.active() && other.offset > o) other.offset -= d;
  });
}

void State::boxplus(const Eigen::VectorXd& dx) {
  imu = imu.boxplus(dx.segment<15>(imu_block.offset));
  for (auto& [t, c] : clones) {
    const int o = c.block.offset;
    c.T_ItoG.q = (c.T_ItoG.q * core::expQuat(dx.segment<3>(o))).normalized();
    c.T_ItoG.p += dx.segment<3>(o + 3);
  }
  for (auto& [id, m] : map_points) m.p_FinG += dx.segment<3>(m.block.offset);
  for (auto& c : cam) {
    if (c.extrinsics.active()) {
      const int o = c.extrinsics.offset;
      c.T_CtoI.q = (c.T_CtoI.q * core::expQuat(dx.segment<3>(o))).normalized();
      c.T_CtoI.p += dx.segment<3>(o + 3);
    }
    if (c.intrinsics.active()) {
      const int o = c.intrinsics.offset;
      c.model.setIntrinsics(c.model.intrinsics() + dx.segment<4>(o));
      c.model.setDistortion(c.model.distortion() + dx.segment<4>(o + 4));
    }
  }
  if (time_offset.active()) dt_cam_imu += dx(time_offset.offset);
}

bool State::augmentClone(double t_cam, const Vec3& w_I) {
  if (clones.count(t_cam)) return false;
  const int n = dim();
  // J maps the current error state to the new clone's error (6 x n).
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, n);
  J.block<3, 3>(0, imu_block.offset) = Mat3::Identity();
  J.block<3, 3>(3, imu_block.offset + 3) = Mat3::Identity();
  if (time_offset.active()) {
    J.block<3, 1>(0, time_offset.offset) = w_I;
    J.block<3, 1>(3, time_offset.offset) = imu.v_IinG;
  }
  const Eigen::MatrixXd JP = J * P;  // 6 x n
  Block b = appendBlock(6);
  P.block(b.offset, 0, 6, n) = JP;
  P.block(0, b.offset, n, 6) = JP.transpose();
  P.block<6, 6>(b.offset, b.offset) = JP * J.transpose();
  clones[t_cam] = Clone{imu.T_ItoG(), b, imu.T_ItoG()};
  return true;
}

bool State::marginalizeClone(double t_cam) {
  auto it = clones.find(t_cam);
  if (it == clones.end()) return false;
  removeBlock(&it->second.block);
  clones.erase(it);
  return true;
}

bool State::addMapPoint(uint64_t id, const Vec3& p_FinG, const Eigen::MatrixXd& P_xf,
                        const Eigen::Matrix3d& P_ff) {
  if (map_points.count(id)) return false;
  const int n = dim();
  if (P_xf.size() != 0 && (P_xf.rows() != n || P_xf.cols() != 3)) return false;
  Block b = appendBlock(3);
  if (P_xf.size() != 0) {
    P.block(0, b.offset, n, 3) = P_xf;
    P.block(b.offset, 0, 3, n) = P_xf.transpose();
  }
  P.block<3, 3>(b.offset, b.offset) = P_ff;
  map_points[id] = MapPoint{p_FinG, b};
  return true;
}

bool State::marginalizeMapPoint(uint64_t id) {
  auto it = map_points.find(id);
  if (it == map_points.end()) return false;
  removeBlock(&it->second.block);
  map_points.erase(it);
  return true;
}

bool State::enforceSymmetry() {
  P = 0.5 * (P + P.transpose()).eval();
  if (!P.allFinite()) return false;
  return (P.diagonal().array() > 0.0).all();
}

core::RigCalibration State::rig() const {
  core::RigCalibration r;
  for (int i = 0; i < 2; ++i) {
    r.cam[i].model = cam[i].model;
    r.cam[i].T_CtoI = cam[i].T_CtoI;
  }
  r.timeshift_cam_imu = dt_cam_imu;
  r.imu = imu_noise_;
  return r;
}

}  // namespace esvio::msckf
