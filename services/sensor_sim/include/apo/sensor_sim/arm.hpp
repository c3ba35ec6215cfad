#pragma once

/// The demonstrating person's arm as a moving occluder (§IV-A: "the appearance of the human arm
/// and hand"): a chain of capsules from the body through shoulder, elbow and wrist to the hand,
/// posed by two-link inverse kinematics for a hand position and approach direction.

#include <vector>

#include <Eigen/Core>

#include "apo/sensor_sim/brightness_renderer.hpp"

namespace apo::sensor_sim {

/// The person: where the shoulder is when standing, limb lengths and radii, albedos. Metres.
struct ArmParams {
  /// The shoulder when the person stands upright, in W (outside the camera's view).
  Eigen::Vector3d shoulder_m{0.45, -0.42, 0.42};
  /// Where the hand rests between tasks, in W (outside the view).
  Eigen::Vector3d rest_m{0.55, -0.35, 0.25};
  double upper_arm_m = 0.32;
  double forearm_m = 0.30;
  /// From the wrist to the grasp point (the centre between the finger tips).
  double hand_m = 0.09;
  double upper_arm_radius_m = 0.045;
  double forearm_radius_m = 0.037;
  double hand_radius_m = 0.03;
  /// Sleeve (upper arm, body link) and skin (forearm, hand) albedos.
  double sleeve_albedo = 0.25;
  double skin_albedo = 0.55;
  /// Amplitude of the hand's physiological tremor [m] (a few Hz; 0 turns it off).
  double tremor_m = 0.002;
};

/// The arm's capsules with the grasp point at p_W and the hand pointing along approach_W (from
/// the wrist towards the grasp point; normalized here). When the wrist is out of reach the
/// person leans: the shoulder moves towards the wrist until the arm reaches, and a body link
/// joins it to the standing shoulder. The elbow bends downwards. Order: body link (possibly
/// zero length), upper arm, forearm, hand.
std::vector<Capsule> arm_capsules(const ArmParams& arm, const Eigen::Vector3d& p_W,
                                  const Eigen::Vector3d& approach_W);

/// The tremor offset [m] of the hand at time t [s]: three incommensurate sines of amplitude
/// arm.tremor_m.
Eigen::Vector3d tremor(const ArmParams& arm, double t_s);

}  // namespace apo::sensor_sim
