#include "vsgrasp/drivers/arm_kinematics.h"

#include <urdf_parser/urdf_parser.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <kdl/jacobian.hpp>
#include <kdl/jntarray.hpp>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <tuple>

#include "vsgrasp/clouds/error.h"
#include "vsgrasp/drivers/arm.h"

namespace vsgrasp {

struct ArmKinematics::Impl {
  std::string path, base, tip;
  KDL::Chain chain;
  std::vector<std::string> names;
  Eigen::VectorXd lower, upper;
  // link -> how many chain segments lead to it (0: the base link), and how many joints.
  std::map<std::string, std::pair<int, int>> links;

  std::string where() const { return "arm kinematics (" + path + ", " + base + " -> " + tip + ")"; }

  void checkJoints(const Eigen::VectorXd& q, const char* what) const {
    if (q.size() != int(names.size()))
      throw Error(where() + ": " + what + " has " + std::to_string(q.size()) + " values, the chain has " +
                  std::to_string(names.size()) + " joints");
    for (int i = 0; i < q.size(); ++i)
      if (!std::isfinite(q[i])) throw Error(where() + ": " + what + " value of " + names[i] + " is not finite");
  }

  const std::pair<int, int>& link(const std::string& name) const {
    const auto it = links.find(name);
    if (it == links.end()) throw Error(where() + ": link '" + name + "' is not on the chain");
    return it->second;
  }

  KDL::JntArray jnt(const Eigen::VectorXd& q) const {
    KDL::JntArray a{unsigned(q.size())};
    a.data = q;
    return a;
  }
};

namespace {

Eigen::Isometry3d toEigen(const KDL::Frame& F) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) T.linear()(r, c) = F.M(r, c);
  T.translation() = Eigen::Vector3d(F.p.x(), F.p.y(), F.p.z());
  return T;
}

std::string readUrdf(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error("arm kinematics: cannot open URDF " + path);
  std::ostringstream text;
  text << in.rdbuf();
  if (text.str().empty()) throw Error("arm kinematics: URDF " + path + " is empty");
  return text.str();
}

}  // namespace

ArmKinematics::ArmKinematics(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ArmKinematics::ArmKinematics(const ArmKinematics& o) : impl_(std::make_unique<Impl>(*o.impl_)) {}
ArmKinematics& ArmKinematics::operator=(const ArmKinematics& o) {
  if (this != &o) impl_ = std::make_unique<Impl>(*o.impl_);
  return *this;
}
ArmKinematics::ArmKinematics(ArmKinematics&&) noexcept = default;
ArmKinematics& ArmKinematics::operator=(ArmKinematics&&) noexcept = default;
ArmKinematics::~ArmKinematics() = default;

ArmKinematics ArmKinematics::fromUrdf(const std::string& path, const std::string& base, const std::string& tip) {
  auto k = std::make_unique<Impl>();
  k->path = path, k->base = base, k->tip = tip;
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(readUrdf(path));
  if (!model) throw Error("arm kinematics: URDF " + path + " is malformed (not a valid <robot> description)");
  for (const std::string& name : {base, tip})
    if (!model->getLink(name)) throw Error(k->where() + ": no link '" + name + "' in the URDF");
  // Walk up from the tip to the base; the chain is that path reversed. (The conversion
  // kdl_parser does, for one chain: Debian's libkdl_parser links the ROS 1 runtime.)
  std::vector<urdf::JointConstSharedPtr> path_joints;
  for (urdf::LinkConstSharedPtr l = model->getLink(tip); l->name != base; l = l->getParent()) {
    if (!l->parent_joint || !l->getParent())
      throw Error(k->where() + ": no chain of joints from link '" + base + "' down to link '" + tip + "'");
    path_joints.push_back(l->parent_joint);
  }
  std::reverse(path_joints.begin(), path_joints.end());
  k->links[base] = {0, 0};
  std::vector<double> lower, upper;
  for (const urdf::JointConstSharedPtr& j : path_joints) {
    const urdf::Pose& o = j->parent_to_joint_origin_transform;
    const KDL::Frame origin(KDL::Rotation::Quaternion(o.rotation.x, o.rotation.y, o.rotation.z, o.rotation.w),
                            KDL::Vector(o.position.x, o.position.y, o.position.z));
    const KDL::Vector axis = origin.M * KDL::Vector(j->axis.x, j->axis.y, j->axis.z);
    KDL::Joint joint(j->name, KDL::Joint::None);
    double lo = -std::numeric_limits<double>::infinity(), hi = -lo;
    switch (j->type) {
      case urdf::Joint::FIXED:
        break;
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS:
      case urdf::Joint::PRISMATIC:
        joint = KDL::Joint(j->name, origin.p, axis,
                           j->type == urdf::Joint::PRISMATIC ? KDL::Joint::TransAxis : KDL::Joint::RotAxis);
        if (j->type != urdf::Joint::CONTINUOUS && j->limits) lo = j->limits->lower, hi = j->limits->upper;
        if (!(lo <= hi)) throw Error(k->where() + ": joint '" + j->name + "' has its lower limit above its upper one");
        k->names.push_back(j->name);
        lower.push_back(lo), upper.push_back(hi);
        break;
      default:
        throw Error(k->where() + ": joint '" + j->name + "' is neither fixed, revolute, continuous nor prismatic");
    }
    k->chain.addSegment(KDL::Segment(j->child_link_name, joint, origin));
    k->links[j->child_link_name] = {int(k->chain.getNrOfSegments()), int(k->names.size())};
  }
  if (k->names.empty()) throw Error(k->where() + ": no chain of joints from link '" + base + "' to link '" + tip + "'");
  k->lower = Eigen::Map<const Eigen::VectorXd>(lower.data(), Eigen::Index(lower.size()));
  k->upper = Eigen::Map<const Eigen::VectorXd>(upper.data(), Eigen::Index(upper.size()));
  return ArmKinematics(std::move(k));
}

int ArmKinematics::joints() const { return int(impl_->names.size()); }
const std::vector<std::string>& ArmKinematics::jointNames() const { return impl_->names; }
const Eigen::VectorXd& ArmKinematics::lower() const { return impl_->lower; }
const Eigen::VectorXd& ArmKinematics::upper() const { return impl_->upper; }
const std::string& ArmKinematics::baseLink() const { return impl_->base; }
const std::string& ArmKinematics::tipLink() const { return impl_->tip; }

Eigen::Isometry3d ArmKinematics::forward(const Eigen::VectorXd& q) const { return forward(q, impl_->tip); }

Eigen::Isometry3d ArmKinematics::forward(const Eigen::VectorXd& q, const std::string& link) const {
  impl_->checkJoints(q, "joint vector");
  const int segments = impl_->link(link).first;
  // Solvers are made per call (they only keep a reference to the chain): const calls stay thread-safe.
  KDL::ChainFkSolverPos_recursive fk(impl_->chain);
  KDL::Frame F;
  if (fk.JntToCart(impl_->jnt(q), F, segments) < 0) throw Error(impl_->where() + ": forward kinematics failed");
  return toEigen(F);
}

Eigen::Matrix<double, 6, Eigen::Dynamic> ArmKinematics::jacobian(const Eigen::VectorXd& q) const {
  impl_->checkJoints(q, "joint vector");
  KDL::ChainJntToJacSolver solver(impl_->chain);
  KDL::Jacobian J{unsigned(joints())};
  if (solver.JntToJac(impl_->jnt(q), J) < 0) throw Error(impl_->where() + ": Jacobian failed");
  return J.data;
}

Eigen::Matrix<double, 3, Eigen::Dynamic> ArmKinematics::positionJacobian(const Eigen::VectorXd& q,
                                                                         const std::string& link) const {
  impl_->checkJoints(q, "joint vector");
  const auto [segments, moving] = impl_->link(link);
  KDL::ChainJntToJacSolver solver(impl_->chain);
  KDL::Jacobian J{unsigned(joints())};
  if (solver.JntToJac(impl_->jnt(q), J, segments) < 0) throw Error(impl_->where() + ": Jacobian failed");
  Eigen::Matrix<double, 3, Eigen::Dynamic> Jp = J.data.topRows<3>();
  Jp.rightCols(joints() - moving).setZero();  // the joints beyond the link do not move it
  return Jp;
}

Eigen::VectorXd ArmKinematics::inverse(const Eigen::Isometry3d& target, const Eigen::VectorXd& seed,
                                       const IkOptions& o) const {
  const Impl& k = *impl_;
  k.checkJoints(seed, "IK seed");
  if (!target.matrix().allFinite()) throw Error(k.where() + ": IK target pose is not finite");
  if (o.max_iterations < 1 || !(o.damping >= 0) || !(o.max_step_rad > 0))
    throw Error(k.where() + ": IK options need max_iterations >= 1, damping >= 0, max_step_rad > 0");
  if (!(o.limit_gain >= 0) || !(o.limit_margin_rad > 0))
    throw Error(k.where() + ": IK options need limit_gain >= 0 and limit_margin_rad > 0");
  const bool elbow = o.elbow_gain != 0;
  int elbow_segments = 0, elbow_joints = 0;
  if (elbow) {
    if (o.elbow_away.norm() < 1e-9) throw Error(k.where() + ": IK elbow_away must not be zero");
    std::tie(elbow_segments, elbow_joints) = k.link(o.elbow_link);
  }
  const int n = joints();
  KDL::ChainFkSolverPos_recursive fk(k.chain);
  KDL::ChainJntToJacSolver jac(k.chain);
  KDL::JntArray qk{unsigned(n)};
  KDL::Jacobian Jk{unsigned(n)};
  KDL::Frame F;
  const Eigen::Vector3d away = o.elbow_away.normalized();
  Eigen::VectorXd q = seed;
  double pos_err = 1e9, rot_err = 1e9;
  for (int it = 0; it < o.max_iterations; ++it) {
    qk.data = q;
    fk.JntToCart(qk, F);
    const Eigen::Isometry3d T = toEigen(F);
    const Eigen::Vector3d ep = target.translation() - T.translation();
    const Eigen::AngleAxisd aa(target.linear() * T.linear().transpose());
    const Eigen::Vector3d er = aa.angle() * aa.axis();
    pos_err = ep.norm(), rot_err = er.norm();
    if (pos_err < o.converged_m && rot_err < o.converged_rad) break;
    jac.JntToJac(qk, Jk);
    const Eigen::Matrix<double, 6, Eigen::Dynamic>& J = Jk.data;
    Eigen::Matrix<double, 6, 1> e;
    e << ep, 0.5 * er;  // half weight on rotation (rad against m)
    const Eigen::Matrix<double, 6, 6> JJt =
        J * J.transpose() + o.damping * o.damping * Eigen::Matrix<double, 6, 6>::Identity();
    const Eigen::LDLT<Eigen::Matrix<double, 6, 6>> ldlt(JJt);
    Eigen::VectorXd dq = J.transpose() * ldlt.solve(e);
    // Null-space preferences, each applied as g - J^T (J J^T + lambda^2 I)^-1 J g: the tip
    // pose is unaffected (to first order), no second Jacobian, no n x n projector.
    Eigen::VectorXd pref = Eigen::VectorXd::Zero(n);
    if (o.limit_gain > 0)
      for (int i = 0; i < n; ++i) {
        const double m = std::min(o.limit_margin_rad, 0.5 * (k.upper[i] - k.lower[i]));
        const double low = std::max(0.0, m - (q[i] - k.lower[i])), high = std::max(0.0, m - (k.upper[i] - q[i]));
        pref[i] = o.limit_gain * (low - high) / m;
      }
    if (elbow) {
      // Push the elbow along `away`: its velocity from the tip's twist, v_e = v + w x (p_e - p).
      KDL::Frame E;
      fk.JntToCart(qk, E, elbow_segments);
      const Eigen::Vector3d r = Eigen::Vector3d(E.p.x(), E.p.y(), E.p.z()) - T.translation();
      Eigen::VectorXd grad = Eigen::VectorXd::Zero(n);
      for (int i = 0; i < elbow_joints; ++i) grad[i] = away.dot(J.col(i).head<3>() + J.col(i).tail<3>().cross(r));
      pref += o.elbow_gain * grad;
    }
    if (o.limit_gain > 0 || elbow) dq += pref - J.transpose() * ldlt.solve(J * pref);
    for (int i = 0; i < n; ++i)
      q[i] = std::clamp(q[i] + std::clamp(dq[i], -o.max_step_rad, o.max_step_rad), k.lower[i], k.upper[i]);
  }
  if (o.strict && (pos_err > o.accept_m || rot_err > o.accept_rad))
    throw OutOfReach("arm: pose out of reach (" + std::to_string(1000 * pos_err) + " mm, " + std::to_string(rot_err) +
                     " rad from the target)");
  return q;
}

}  // namespace vsgrasp
