#pragma once

/// The geometry the simulated sensors see: rigid polyhedral objects placed in the world frame W,
/// each made of convex pieces (the model's convex parts) for ray casting.

#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "apo/common/model_library.hpp"
#include "apo/common/pose.hpp"
#include "apo/common/world_model.hpp"

namespace apo::sensor_sim {

/// A convex piece of a model in its frame O: the intersection of the half-spaces
/// normals_O[i] . p_O <= offsets_m[i] (outward unit normals), with the corners that span it.
struct ConvexPiece {
  std::vector<Eigen::Vector3d> vertices_O;
  std::vector<Eigen::Vector3d> normals_O;
  std::vector<double> offsets_m;
};

/// What the renderers need of one object model: its convex pieces and its albedo.
struct RenderShape {
  std::string model_id;
  std::vector<ConvexPiece> pieces;
  /// Diffuse reflectance in [0, 1] (ObjectModel::albedo).
  double albedo = 0.5;
};

/// The render shape of `model`: one piece per convex part, or the shape itself if the model has
/// no convex parts and its shape is convex.
/// @throws std::invalid_argument if the model has no convex parts and a non-convex shape, or a
/// part is degenerate (zero volume).
RenderShape make_render_shape(const ObjectModel& model);

/// One object placed in a scene.
struct SceneObject {
  std::string instance_id;
  std::shared_ptr<const RenderShape> shape;
  Pose X_WO = Pose::Identity();
};

/// A set of placed objects. Render shapes are built once per model id and shared by all
/// instances (and by copies of the scene), so models added under one id must be the same.
class Scene {
 public:
  Scene() = default;

  /// The scene of `world`: every object of the world model with its model from `models`.
  /// @throws std::out_of_range for a model id the library does not have.
  static Scene from_world_model(const WorldModel& world, const ModelLibrary& models);

  /// Adds an instance of `model` at X_WO; returns its index in objects().
  /// @throws std::invalid_argument as make_render_shape, or if `instance_id` is already used.
  int add(std::string instance_id, const ObjectModel& model, const Pose& X_WO);

  /// Adds an object with a ready-made shape; returns its index.
  /// @throws std::invalid_argument if `instance_id` is already used or the shape is null.
  int add(SceneObject object);

  /// Removes the object at `index` (later indices shift down by one).
  void remove(int index);

  /// Moves the object at `index`.
  void set_pose(int index, const Pose& X_WO);

  /// The index of `instance_id`, or -1.
  int find(std::string_view instance_id) const;

  const std::vector<SceneObject>& objects() const { return objects_; }
  bool empty() const { return objects_.empty(); }

 private:
  std::vector<SceneObject> objects_;
  std::map<std::string, std::shared_ptr<const RenderShape>, std::less<>> shapes_;
};

}  // namespace apo::sensor_sim
