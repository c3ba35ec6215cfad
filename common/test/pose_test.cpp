#include "apo/common/pose.hpp"

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "apo/common/params.hpp"
#include "test_helpers.hpp"

namespace apo {
namespace {

using nlohmann::json;
using test::thrown_message;
using ::testing::HasSubstr;

constexpr double kPi = std::numbers::pi;

Pose random_pose(std::mt19937& rng) {
  std::uniform_real_distribution<double> position(-1.0, 1.0);
  std::normal_distribution<double> normal;
  const Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
  return make_pose({position(rng), position(rng), position(rng)}, q);
}

// make_pose normalizes the quaternion it is given.
TEST(PoseTest, MakePoseNormalizesQuaternion) {
  const Pose X_WA = make_pose({1, 2, 3}, Eigen::Quaterniond(2, 0, 0, 0));
  EXPECT_TRUE(X_WA.linear().isIdentity(1e-15));
  EXPECT_EQ(X_WA.translation(), Eigen::Vector3d(1, 2, 3));
}

// make_pose rejects a zero quaternion.
TEST(PoseTest, MakePoseRejectsZeroQuaternion) {
  EXPECT_THROW(make_pose({0, 0, 0}, Eigen::Quaterniond(0, 0, 0, 0)), std::invalid_argument);
}

// Yaw rotates about z: x maps to y.
TEST(PoseTest, RpyYawRotatesAboutZ) {
  const Eigen::Matrix3d R_AB = rotation_from_rpy(0, 0, kPi / 2);
  EXPECT_TRUE((R_AB * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY(), 1e-15));
}

// rpy_from_rotation inverts rotation_from_rpy away from gimbal lock.
TEST(PoseTest, RpyRoundTrip) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  std::uniform_real_distribution<double> pitch(-1.5, 1.5);
  for (int i = 0; i < 100; ++i) {
    const Eigen::Vector3d rpy(angle(rng), pitch(rng), angle(rng));
    const Eigen::Vector3d back = rpy_from_rotation(rotation_from_rpy(rpy[0], rpy[1], rpy[2]));
    EXPECT_TRUE(back.isApprox(rpy, 1e-9)) << rpy.transpose() << " vs " << back.transpose();
  }
}

// is_rigid accepts rotations and rejects scaled, reflected and non-finite transforms.
TEST(PoseTest, IsRigidRejectsNonRigidTransforms) {
  std::mt19937 rng(1);
  const Pose X_WA = random_pose(rng);
  EXPECT_TRUE(is_rigid(X_WA));
  Pose scaled = X_WA;
  scaled.linear() *= 1.01;
  EXPECT_FALSE(is_rigid(scaled));
  Pose reflected = X_WA;
  reflected.linear().col(0) *= -1.0;
  EXPECT_FALSE(is_rigid(reflected));
  Pose broken = X_WA;
  broken.translation().x() = std::nan("");
  EXPECT_FALSE(is_finite(broken));
  EXPECT_FALSE(is_rigid(broken));
}

// pose_error reports the distance between origins and the relative rotation angle.
TEST(PoseTest, PoseErrorMeasuresTranslationAndAngle) {
  const Pose X_a = make_pose_rpy({0, 0, 0}, 0, 0, 0);
  const Pose X_b = make_pose_rpy({0.03, 0.04, 0}, 0, 0, 0.25);
  const PoseError error = pose_error(X_a, X_b);
  EXPECT_NEAR(error.translation_m, 0.05, 1e-15);
  EXPECT_NEAR(error.rotation_rad, 0.25, 1e-15);
}

// Under a 4-fold symmetry about z, a pose rotated 90 degrees about z has no rotation error,
// while the translation error stays.
TEST(PoseTest, SymmetricPoseErrorIgnoresSymmetryRotation) {
  std::vector<Eigen::Matrix3d> symmetries;
  symmetries.reserve(4);
  for (int k = 0; k < 4; ++k) {
    symmetries.push_back(rotation_from_rpy(0, 0, k * kPi / 2));
  }
  const Pose X_a = make_pose_rpy({0.1, 0, 0}, 0.3, 0.2, 0.1);
  Pose X_b = X_a;
  X_b.linear() = X_a.linear() * rotation_from_rpy(0, 0, kPi / 2);
  X_b.translation().x() += 0.01;
  EXPECT_NEAR(pose_error(X_a, X_b).rotation_rad, kPi / 2, 1e-12);
  const PoseError error = pose_error(X_a, X_b, symmetries);
  EXPECT_NEAR(error.rotation_rad, 0.0, 1e-7);
  EXPECT_NEAR(error.translation_m, 0.01, 1e-15);
}

// pose_to_json then pose_from_json gives the same pose.
TEST(PoseJsonTest, RoundTrip) {
  std::mt19937 rng(42);
  for (int i = 0; i < 50; ++i) {
    const Pose X_WA = random_pose(rng);
    const Pose back = pose_from_json(pose_to_json(X_WA));
    EXPECT_TRUE(back.isApprox(X_WA, 1e-14));
  }
}

// pose_to_json writes the quaternion with w >= 0.
TEST(PoseJsonTest, WritesCanonicalQuaternion) {
  const Pose X_WA = make_pose({0, 0, 0}, Eigen::Quaterniond(-0.5, 0.5, 0.5, 0.5));
  EXPECT_GE(pose_to_json(X_WA)["orientation"][0].get<double>(), 0.0);
}

// "rpy_rad" may stand in for "orientation".
TEST(PoseJsonTest, AcceptsRpy) {
  const Pose X_WA = pose_from_json(json{{"position", {1, 2, 3}}, {"rpy_rad", {0, 0, kPi / 2}}});
  EXPECT_TRUE(X_WA.isApprox(make_pose_rpy({1, 2, 3}, 0, 0, kPi / 2), 1e-15));
}

// A quaternion within 1e-6 of unit norm is normalized.
TEST(PoseJsonTest, NormalizesNearUnitQuaternion) {
  const Pose X_WA =
      pose_from_json(json{{"position", {0, 0, 0}}, {"orientation", {1.0000005, 0, 0, 0}}});
  EXPECT_TRUE(is_rigid(X_WA, 1e-15));
}

// A quaternion far from unit norm is an error naming the key.
TEST(PoseJsonTest, RejectsNonUnitQuaternion) {
  EXPECT_THAT(thrown_message<ParamError>([] {
                pose_from_json(json{{"position", {0, 0, 0}}, {"orientation", {0.5, 0, 0, 0}}},
                               "grasp.json");
              }),
              HasSubstr("grasp.json: key \"orientation\": quaternion norm 0.5 is not 1"));
}

// A quaternion of the wrong length is an error naming the key.
TEST(PoseJsonTest, RejectsWrongQuaternionLength) {
  EXPECT_EQ(thrown_message<ParamError>([] {
              pose_from_json(json{{"position", {0, 0, 0}}, {"orientation", {1, 0, 0}}}, "p");
            }),
            "p: key \"orientation\": expected 4 numbers [w, x, y, z], got 3");
}

// A position of the wrong length is an error naming the key.
TEST(PoseJsonTest, RejectsWrongPositionLength) {
  EXPECT_EQ(thrown_message<ParamError>([] {
              pose_from_json(json{{"position", {0, 0}}, {"orientation", {1, 0, 0, 0}}}, "p");
            }),
            "p: key \"position\": expected array of 3 numbers, got array of 2 elements");
}

// Non-finite numbers are rejected, naming the element.
TEST(PoseJsonTest, RejectsNonFiniteNumbers) {
  EXPECT_THAT(thrown_message<ParamError>([] {
                pose_from_json(
                    json{{"position", {0, std::nan(""), 0}}, {"orientation", {1, 0, 0, 0}}}, "p");
              }),
              HasSubstr("p: key \"position[1]\": expected a finite number"));
}

// Giving both orientation forms (or neither) is an error.
TEST(PoseJsonTest, RequiresExactlyOneOrientationForm) {
  EXPECT_THAT(
      thrown_message<ParamError>([] {
        pose_from_json(
            json{{"position", {0, 0, 0}}, {"orientation", {1, 0, 0, 0}}, {"rpy_rad", {0, 0, 0}}},
            "p");
      }),
      HasSubstr("exactly one of \"orientation\""));
  EXPECT_THAT(thrown_message<ParamError>([] {
                pose_from_json(json{{"position", {0, 0, 0}}}, "p");
              }),
              HasSubstr("exactly one of \"orientation\""));
}

// Unknown keys in a pose are errors.
TEST(PoseJsonTest, RejectsUnknownKey) {
  EXPECT_THAT(thrown_message<ParamError>([] {
                pose_from_json(
                    json{{"position", {0, 0, 0}}, {"orientation", {1, 0, 0, 0}}, {"scale", 2}},
                    "p");
              }),
              HasSubstr("unknown key \"scale\""));
}

}  // namespace
}  // namespace apo
