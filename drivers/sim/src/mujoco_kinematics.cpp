#include "vsgrasp/sim/mujoco_kinematics.h"

#include <mujoco/mujoco.h>

#include <Eigen/Cholesky>
#include <algorithm>

#include "vsgrasp/sim/mujoco_world.h"

namespace vsgrasp {

MujocoKinematics::MujocoKinematics(MujocoWorld& w, const ArmMotionParams& motion)
    : m_(w.model()),
      d_(mj_makeData(w.model())),
      motion_(motion),
      site_(w.siteId("gripper_basis")),
      elbow_(w.bodyId("forearm")),
      jacp_(3 * m_->nv),
      jacr_(3 * m_->nv) {
  for (int i = 0; i < kArmJoints; ++i) {
    const int j = w.jointId(kArmJointNames[i]);
    qadr_[i] = m_->jnt_qposadr[j], dof_[i] = m_->jnt_dofadr[j];
    lo_[i] = m_->jnt_range[2 * j], hi_[i] = m_->jnt_range[2 * j + 1];
  }
}

MujocoKinematics::~MujocoKinematics() { mj_deleteData(d_); }

Eigen::Isometry3d MujocoKinematics::forward(const Eigen::VectorXd& q) {
  for (int i = 0; i < kArmJoints; ++i) d_->qpos[qadr_[i]] = q[i];
  mj_kinematics(m_, d_);
  return site();
}

Eigen::VectorXd MujocoKinematics::inverse(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed) {
  Eigen::VectorXd q = seed;
  for (int it = 0; it < 200; ++it) {
    for (int i = 0; i < kArmJoints; ++i) d_->qpos[qadr_[i]] = q[i];
    mj_kinematics(m_, d_);
    mj_comPos(m_, d_);
    const Eigen::Isometry3d T = site();
    const Eigen::Vector3d ep = target.translation() - T.translation();
    const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
    const Eigen::Vector3d er = aa.angle() * aa.axis();
    if (ep.norm() < 2e-4 && er.norm() < 2e-3) break;
    mj_jacSite(m_, d_, jacp_.data(), jacr_.data(), site_);
    Eigen::Matrix<double, 6, kArmJoints> J;
    for (int i = 0; i < kArmJoints; ++i)
      for (int r = 0; r < 3; ++r) J(r, i) = jacp_[r * m_->nv + dof_[i]], J(r + 3, i) = jacr_[r * m_->nv + dof_[i]];
    Eigen::Matrix<double, 6, 1> e;
    e << ep, 0.5 * er;
    const Eigen::Matrix<double, 6, 6> JJt = J * J.transpose() + 0.05 * 0.05 * Eigen::Matrix<double, 6, 6>::Identity();
    Eigen::Matrix<double, kArmJoints, 1> dq = J.transpose() * JJt.ldlt().solve(e);
    if (motion_.elbow_preference_gain > 0) {
      mj_jacBody(m_, d_, jacp_.data(), nullptr, elbow_);
      const Eigen::Vector3d away = motion_.elbow_away.normalized();
      Eigen::Matrix<double, kArmJoints, 1> grad;
      for (int i = 0; i < kArmJoints; ++i)
        grad(i) =
            away.x() * jacp_[dof_[i]] + away.y() * jacp_[m_->nv + dof_[i]] + away.z() * jacp_[2 * m_->nv + dof_[i]];
      const Eigen::Matrix<double, kArmJoints, kArmJoints> N =
          Eigen::Matrix<double, kArmJoints, kArmJoints>::Identity() - J.transpose() * JJt.ldlt().solve(J);
      dq += N * (motion_.elbow_preference_gain * grad);
    }
    for (int i = 0; i < kArmJoints; ++i) q[i] = std::clamp(q[i] + std::clamp(dq(i), -0.2, 0.2), lo_[i], hi_[i]);
  }
  return q;
}

Eigen::Isometry3d MujocoKinematics::site() const {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = d_->site_xmat[9 * site_ + 3 * r + c];
  T.translation() = Eigen::Map<const Eigen::Vector3d>(d_->site_xpos + 3 * site_);
  return T;
}

}  // namespace vsgrasp
