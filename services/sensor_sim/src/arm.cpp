#include "apo/sensor_sim/arm.hpp"

#include <algorithm>
#include <cmath>

namespace apo::sensor_sim {
namespace {

constexpr double kTwoPi = 6.283185307179586;
// The arm never straightens fully: at most this fraction of its length.
constexpr double kMaxExtension = 0.97;

}  // namespace

std::vector<Capsule> arm_capsules(const ArmParams& arm, const Eigen::Vector3d& p_W,
                                  const Eigen::Vector3d& approach_W) {
  const Eigen::Vector3d approach =
      approach_W.norm() > 1e-9 ? approach_W.normalized() : Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d wrist = p_W - arm.hand_m * approach;
  const double l1 = arm.upper_arm_m;
  const double l2 = arm.forearm_m;
  const double reach = kMaxExtension * (l1 + l2);

  // Lean: move the shoulder along the line to the wrist until the wrist is within reach.
  Eigen::Vector3d shoulder = arm.shoulder_m;
  const Eigen::Vector3d to_wrist = wrist - arm.shoulder_m;
  const double distance = to_wrist.norm();
  if (distance > reach) {
    shoulder = wrist - to_wrist / distance * reach;
  }
  // Two-link IK in the plane of shoulder, wrist and the downward pole.
  const Eigen::Vector3d axis = wrist - shoulder;
  const double d = std::max(axis.norm(), 1e-6);
  const Eigen::Vector3d x = axis / d;
  Eigen::Vector3d pole(0.0, 0.0, -1.0);
  pole -= pole.dot(x) * x;
  if (pole.norm() < 1e-6) {
    pole = Eigen::Vector3d::UnitX() - x.x() * x;
  }
  const Eigen::Vector3d y = pole.normalized();
  const double dc = std::clamp(d, std::abs(l1 - l2) + 1e-6, l1 + l2 - 1e-6);
  const double along = (l1 * l1 - l2 * l2 + dc * dc) / (2.0 * dc);
  const double across = std::sqrt(std::max(0.0, l1 * l1 - along * along));
  const Eigen::Vector3d elbow = shoulder + along * x + across * y;

  return {
      Capsule{.a_W = arm.shoulder_m,
              .b_W = shoulder,
              .radius_m = arm.upper_arm_radius_m,
              .albedo = arm.sleeve_albedo},
      Capsule{.a_W = shoulder,
              .b_W = elbow,
              .radius_m = arm.upper_arm_radius_m,
              .albedo = arm.sleeve_albedo},
      Capsule{
          .a_W = elbow, .b_W = wrist, .radius_m = arm.forearm_radius_m, .albedo = arm.skin_albedo},
      // The hand ends a finger's radius short of the grasp point, so the fingers wrap the object.
      Capsule{.a_W = wrist,
              .b_W = p_W - 0.5 * arm.hand_radius_m * approach,
              .radius_m = arm.hand_radius_m,
              .albedo = arm.skin_albedo},
  };
}

Eigen::Vector3d tremor(const ArmParams& arm, double t_s) {
  if (arm.tremor_m <= 0.0) {
    return Eigen::Vector3d::Zero();
  }
  return arm.tremor_m * Eigen::Vector3d(std::sin(kTwoPi * 4.1 * t_s),
                                        std::sin(kTwoPi * 5.3 * t_s + 1.0),
                                        std::sin(kTwoPi * 3.7 * t_s + 2.0));
}

}  // namespace apo::sensor_sim
