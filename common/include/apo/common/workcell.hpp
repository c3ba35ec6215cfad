#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"

namespace apo {

/// Pinhole intrinsics [pixels]: pixel (u, v) = (fx x / z + cx, fy y / z + cy) for a point
/// (x, y, z) in the sensor frame S, whose z axis is the optical axis (x right, y down in the
/// image).
struct CameraIntrinsics {
  int width = 640;
  int height = 480;
  double fx = 800.0;
  double fy = 800.0;
  double cx = 319.5;
  double cy = 239.5;
};

/// A camera or range finder: intrinsics, pose X_WS of the sensor frame S in the world, and the
/// range it measures [m] (distance along the optical axis).
struct Sensor {
  CameraIntrinsics intrinsics;
  Pose X_WS = Pose::Identity();
  double min_range_m = 0.2;
  double max_range_m = 3.0;
};

/// The pixel p_W projects to, or nullopt if it is behind the sensor or outside the image.
std::optional<Eigen::Vector2d> project_to_image(const Sensor& sensor, const Eigen::Vector3d& p_W);

/// A parallel-jaw gripper in its frame G (see Grasp): two finger boxes of finger_size_m (along
/// G's x, y, z) centred at (0, +-(opening / 2 + finger_y / 2), 0), and a palm box of palm_size_m
/// centred at (0, 0, -(finger_z + palm_z) / 2), touching the fingers' back ends. Metres.
struct Gripper {
  Eigen::Vector3d finger_size_m{0.02, 0.01, 0.04};
  Eigen::Vector3d palm_size_m{0.04, 0.11, 0.03};
  double max_opening_m = 0.085;
};

/// An object instance with a known place: a fixed object (table) or a movable object's start
/// pose. `rests_on` (start objects only) is the instance it stands on, in relation A.
struct PlacedObject {
  std::string instance_id;
  std::string model_id;
  Pose X_WO = Pose::Identity();
  std::string rests_on;
};

/// What the paper gives the system a priori (§IV-D): the work table where the person assembles
/// and the robot repeats, the warehouse table the parts come from (not observed), the movable
/// objects and where they start, the free space above transport_height_m, the sensors and the
/// gripper. World frame W: z up, metres. Format in common/README.md.
struct Workcell {
  std::string name;
  std::string description;
  std::vector<PlacedObject> fixed_objects;
  std::vector<PlacedObject> start_objects;
  /// Instance ids (among fixed_objects) of the two tables.
  std::string work_table_instance_id;
  std::string warehouse_instance_id;
  /// Everything at world z above this height [m] is free space (the S-to-S transport level).
  double transport_height_m = 0.35;
  Sensor camera;
  Sensor range_sensor;
  Gripper gripper;

  /// Loads and validates a workcell file against `models`.
  /// @throws ParamError naming the file and the key or the problem.
  static Workcell load(const std::filesystem::path& file, const ModelLibrary& models);

  /// Parses and validates a workcell document; `source` names it in messages.
  /// @throws ParamError as load.
  static Workcell from_json(const nlohmann::json& j, const std::string& source,
                            const ModelLibrary& models);

  /// Every problem; empty if valid. Checks that instance ids are unique and every model id
  /// exists, poses are rigid, the table ids name fixed objects, each start object rests on its
  /// support (bottom at the support's top within 1e-4 m), no two objects interpenetrate
  /// (conservative: world bounding boxes overlapping by more than 1e-4 m on every axis), the
  /// transport height is above every object, sensors and gripper are sane, and each start
  /// object has a grasp the gripper can open for.
  std::vector<std::string> validate(const ModelLibrary& models) const;

  /// The fixed or start object `instance_id`, or nullptr.
  const PlacedObject* find(std::string_view instance_id) const;
};

}  // namespace apo
