#pragma once

#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

namespace apo {

class ParamReader;

/// A rigid transform. Named in Drake's monogram notation: `X_WO` is the pose of frame O in frame
/// W, so `p_WP = X_WO * p_OP` and `X_WC = X_WO * X_OC`. Translations in metres.
using Pose = Eigen::Isometry3d;

/// The pose with translation `p` [m] and rotation `q`; `q` is normalized.
/// @throws std::invalid_argument if `q` or `p` is not finite or `q` has zero norm.
Pose make_pose(const Eigen::Vector3d& p, const Eigen::Quaterniond& q);

/// The pose with translation `p` [m] and rotation rotation_from_rpy(roll, pitch, yaw).
/// @throws std::invalid_argument if an argument is not finite.
Pose make_pose_rpy(const Eigen::Vector3d& p, double roll_rad, double pitch_rad, double yaw_rad);

/// R = Rz(yaw) * Ry(pitch) * Rx(roll): roll about x, then pitch about the fixed y, then yaw about
/// the fixed z.
Eigen::Matrix3d rotation_from_rpy(double roll_rad, double pitch_rad, double yaw_rad);

/// The inverse of rotation_from_rpy: [roll, pitch, yaw] with pitch in [-pi/2, pi/2].
Eigen::Vector3d rpy_from_rotation(const Eigen::Matrix3d& R);

/// True if every coefficient of the 4x4 matrix is finite.
bool is_finite(const Pose& X);

/// True if R is orthonormal within `tolerance` (max |R^T R - I|) and det(R) is +1 within
/// `tolerance`.
bool is_rotation(const Eigen::Matrix3d& R, double tolerance = 1e-9);

/// True if X is finite, its rotation passes is_rotation(tolerance) and its last row is
/// [0 0 0 1].
bool is_rigid(const Pose& X, double tolerance = 1e-9);

/// The angle [rad, in [0, pi]] of the rotation R.
double rotation_angle(const Eigen::Matrix3d& R);

/// How far apart two poses are: the distance between the origins and the angle of the relative
/// rotation.
struct PoseError {
  double translation_m = 0.0;
  double rotation_rad = 0.0;
};

/// The error between X_a and X_b (both poses of the same frame in the same frame).
PoseError pose_error(const Pose& X_a, const Pose& X_b);

/// The error between X_a and X_b for an object whose shape maps onto itself under each of
/// `symmetries` (rotations about the object frame's origin, identity included): the smallest
/// rotation error over X_b * S for S in symmetries. With no symmetries it is pose_error(X_a, X_b).
PoseError pose_error(const Pose& X_a, const Pose& X_b,
                     const std::vector<Eigen::Matrix3d>& symmetries);

/// `{"position": [x, y, z], "orientation": [w, x, y, z]}` with w >= 0.
nlohmann::json pose_to_json(const Pose& X);

/// Parses `{"position": [x, y, z], "orientation": [w, x, y, z]}` or
/// `{"position": [...], "rpy_rad": [roll, pitch, yaw]}`. Exactly one of orientation and rpy_rad.
/// A quaternion whose norm is within 1e-6 of 1 is normalized; any other norm is an error.
/// @throws ParamError naming `source` and the key.
Pose pose_from_json(const nlohmann::json& j, const std::string& source = "pose");

/// As pose_from_json, reading the keys of `reader`'s object (so errors carry its path, e.g.
/// `grasps[1].pose.orientation`). The caller's finish() checks for unknown keys.
Pose read_pose(ParamReader& reader);

/// Reads the quaternion [w, x, y, z] at `key` of `reader`, with the unit-norm rule of
/// pose_from_json.
Eigen::Quaterniond read_unit_quaternion(ParamReader& reader, const std::string& key);

}  // namespace apo
