#include "apo/common/pose.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "apo/common/params.hpp"

namespace apo {
namespace {

// A quaternion read from a file is accepted if its norm is this close to 1 (then normalized):
// tight enough to catch typos, loose enough for values printed with 7 digits.
constexpr double kQuaternionNormTolerance = 1e-6;

std::string number(double value) {
  std::ostringstream out;
  out.precision(10);
  out << value;
  return out.str();
}

}  // namespace

Pose make_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  const double norm = q.norm();
  if (!p.allFinite() || !q.coeffs().allFinite() || norm < std::numeric_limits<double>::min()) {
    throw std::invalid_argument(
        "make_pose: translation and quaternion must be finite, and the "
        "quaternion non-zero");
  }
  Pose pose = Pose::Identity();
  pose.linear() = q.normalized().toRotationMatrix();
  pose.translation() = p;
  return pose;
}

Pose make_pose_rpy(const Eigen::Vector3d& p, double roll_rad, double pitch_rad, double yaw_rad) {
  if (!p.allFinite() || !std::isfinite(roll_rad) || !std::isfinite(pitch_rad) ||
      !std::isfinite(yaw_rad)) {
    throw std::invalid_argument("make_pose_rpy: arguments must be finite");
  }
  Pose pose = Pose::Identity();
  pose.linear() = rotation_from_rpy(roll_rad, pitch_rad, yaw_rad);
  pose.translation() = p;
  return pose;
}

Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad) {
  return (Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch_rad, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll_rad, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R) {
  // R = Rz(y) Ry(p) Rx(r): R(2,0) = -sin(p), R(2,1) = cos(p) sin(r), R(2,2) = cos(p) cos(r),
  // R(1,0) = sin(y) cos(p), R(0,0) = cos(y) cos(p).
  const double pitch = std::asin(std::clamp(-R(2, 0), -1.0, 1.0));
  const double cos_pitch = std::hypot(R(2, 1), R(2, 2));
  if (cos_pitch < 1e-12) {
    // Gimbal lock: only roll - yaw (or roll + yaw) is defined; put it all in yaw.
    const double yaw = std::atan2(-R(0, 1), R(1, 1));
    return {0.0, pitch, yaw};
  }
  return {std::atan2(R(2, 1), R(2, 2)), pitch, std::atan2(R(1, 0), R(0, 0))};
}

bool is_finite(const Pose& X) { return X.matrix().allFinite(); }

bool is_rotation(const Eigen::Matrix3d& R, double tolerance) {
  if (!R.allFinite()) {
    return false;
  }
  const double orthonormal_error =
      (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  return orthonormal_error <= tolerance && std::abs(R.determinant() - 1.0) <= tolerance;
}

bool is_rigid(const Pose& X, double tolerance) {
  if (!is_finite(X)) {
    return false;
  }
  const Eigen::RowVector4d last_row = X.matrix().row(3);
  return last_row == Eigen::RowVector4d(0, 0, 0, 1) && is_rotation(X.linear(), tolerance);
}

double rotation_angle(const Eigen::Matrix3d& R) {
  // 2 atan2(|v|, |w|) stays accurate near 0 and pi, where acos((trace - 1) / 2) does not.
  const Eigen::Quaterniond q(R);
  return 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
}

PoseError pose_error(const Pose& X_a, const Pose& X_b) {
  return {(X_a.translation() - X_b.translation()).norm(),
          rotation_angle(X_a.linear().transpose() * X_b.linear())};
}

PoseError pose_error(const Pose& X_a, const Pose& X_b,
                     const std::vector<Eigen::Matrix3d>& symmetries) {
  PoseError best = pose_error(X_a, X_b);
  const Eigen::Matrix3d R_ab = X_a.linear().transpose() * X_b.linear();
  for (const Eigen::Matrix3d& symmetry : symmetries) {
    // X_b * S has the same origin as X_b, so only the rotation part changes.
    best.rotation_rad = std::min(best.rotation_rad, rotation_angle(R_ab * symmetry));
  }
  return best;
}

nlohmann::json pose_to_json(const Pose& X) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0.0) {
    q.coeffs() = -q.coeffs();
  }
  const Eigen::Vector3d& p = X.translation();
  return {{"position", {p.x(), p.y(), p.z()}}, {"orientation", {q.w(), q.x(), q.y(), q.z()}}};
}

Eigen::Quaterniond read_unit_quaternion(ParamReader& reader, const std::string& key) {
  std::vector<double> wxyz;
  reader.require(key, wxyz);
  if (wxyz.size() != 4) {
    reader.fail(key, "expected 4 numbers [w, x, y, z], got " + std::to_string(wxyz.size()));
  }
  Eigen::Quaterniond q(wxyz[0], wxyz[1], wxyz[2], wxyz[3]);
  const double norm = q.norm();
  if (std::abs(norm - 1.0) > kQuaternionNormTolerance) {
    reader.fail(key, "quaternion norm " + number(norm) + " is not 1 (tolerance " +
                         number(kQuaternionNormTolerance) + ")");
  }
  q.normalize();
  return q;
}

Pose read_pose(ParamReader& reader) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  reader.require("position", p);
  const bool has_quaternion = reader.has("orientation");
  const bool has_rpy = reader.has("rpy_rad");
  if (has_quaternion == has_rpy) {
    reader.fail("expected exactly one of \"orientation\" [w, x, y, z] and \"rpy_rad\" [r, p, y]");
  }
  if (has_quaternion) {
    return make_pose(p, read_unit_quaternion(reader, "orientation"));
  }
  Eigen::Vector3d rpy = Eigen::Vector3d::Zero();
  reader.require("rpy_rad", rpy);
  return make_pose_rpy(p, rpy[0], rpy[1], rpy[2]);
}

Pose pose_from_json(const nlohmann::json& j, const std::string& source) {
  ParamReader reader(j, source);
  Pose pose = read_pose(reader);
  reader.finish();
  return pose;
}

}  // namespace apo
