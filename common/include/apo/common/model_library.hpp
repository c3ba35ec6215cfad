#pragma once

#include <cstddef>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "apo/common/polyhedron.hpp"
#include "apo/common/pose.hpp"

namespace apo {

/// A candidate grasp of a parallel-jaw gripper (§IV-D: "each abstract object model has several
/// candidate configurations for grasping"). X_OG is the gripper frame G in the object frame O:
/// G's origin is the centre of the region between the finger pads, G's z axis is the approach
/// direction (from the palm into the object), G's y axis is the jaw closing axis.
struct Grasp {
  std::string id;
  Pose X_OG = Pose::Identity();
  /// Jaw opening [m] to approach with, wider than the object across the jaws.
  double opening_m = 0.0;
};

/// An abstract object model: the polyhedron and what the task models need to handle it. All in
/// the object frame O, metres and kilograms.
struct ObjectModel {
  std::string id;
  std::string description;
  Polyhedron shape;
  /// Optional convex decomposition of `shape` (together they fill it exactly).
  std::vector<ConvexPart> convex_parts;
  std::vector<Grasp> grasps;
  /// Rotations about O's origin that map the shape onto itself, identity included; they form a
  /// group. Used by pose_error and by recognition to treat equivalent poses as equal.
  std::vector<Eigen::Matrix3d> symmetries{Eigen::Matrix3d::Identity()};
  double mass_kg = 0.0;
  /// Diffuse reflectance in [0, 1], for rendering brightness images.
  double albedo = 0.5;

  /// Every problem with this model (its shape via Polyhedron::validate, its convex parts via
  /// validate_convex_parts, grasps, symmetries, mass, albedo); empty if valid.
  std::vector<std::string> validate(double tolerance_m = kGeometryTolerance) const;

  /// The grasp with id `grasp_id`, or nullptr.
  const Grasp* find_grasp(std::string_view grasp_id) const;
};

/// Parses a model in the format of common/README.md and validates it.
/// @throws ParamError naming `source`, the key path (e.g. `faces[3].loop[2]`) and the problem:
/// unknown key, wrong type, index out of range, non-planar or open shape (naming the face), ...
ObjectModel object_model_from_json(const nlohmann::json& j, const std::string& source);

/// The JSON form of `model`, readable by object_model_from_json.
nlohmann::json object_model_to_json(const ObjectModel& model);

/// Loads and validates one model file.
/// @throws ParamError naming the file.
ObjectModel load_object_model(const std::filesystem::path& file);

/// The library of abstract object models every stage loads (deploy/models/*.json), by model id.
class ModelLibrary {
 public:
  ModelLibrary() = default;

  /// Loads every `*.json` file of `directory` (in name order).
  /// @throws ParamError if the directory has no model files, a file is invalid, or two files
  /// define the same id.
  static ModelLibrary load_directory(const std::filesystem::path& directory);

  /// Loads the given model files.
  /// @throws ParamError as load_directory.
  static ModelLibrary load_files(const std::vector<std::filesystem::path>& files);

  /// Adds a model after validating it; `source` names it in messages.
  /// @throws ParamError if the model is invalid or its id is taken.
  void add(ObjectModel model, const std::string& source = "model");

  /// The model `id`.
  /// @throws std::out_of_range "unknown model 'x' (known: a, b, c)".
  const ObjectModel& get(std::string_view id) const;

  /// The model `id`, or nullptr if unknown.
  const ObjectModel* find(std::string_view id) const;

  bool contains(std::string_view id) const;

  /// Model ids in ascending order.
  std::vector<std::string> ids() const;

  std::size_t size() const;

 private:
  std::map<std::string, ObjectModel, std::less<>> models_;
  std::map<std::string, std::string, std::less<>> sources_;
};

}  // namespace apo
