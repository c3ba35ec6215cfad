#include "apo/sensor_sim/scene.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace apo::sensor_sim {
namespace {

ConvexPiece piece_from_points(const std::vector<Eigen::Vector3d>& points, const std::string& what) {
  const ConvexHull hull = convex_hull(points);
  if (hull.facets.size() < 4 || !(hull.volume_m3 > 0.0)) {
    throw std::invalid_argument(what + " has no volume");
  }
  ConvexPiece piece;
  for (const int i : hull.extreme_points) {
    piece.vertices_O.push_back(points[static_cast<std::size_t>(i)]);
  }
  for (const HullFacet& facet : hull.facets) {
    piece.normals_O.push_back(facet.normal);
    piece.offsets_m.push_back(facet.offset_m);
  }
  return piece;
}

}  // namespace

RenderShape make_render_shape(const ObjectModel& model) {
  RenderShape shape;
  shape.model_id = model.id;
  shape.albedo = model.albedo;
  if (!model.convex_parts.empty()) {
    for (const ConvexPart& part : model.convex_parts) {
      shape.pieces.push_back(
          piece_from_points(part.vertices_O, "model '" + model.id + "' part '" + part.name + "'"));
    }
    return shape;
  }
  // Without a decomposition the shape itself must be convex: its hull has its volume.
  const ConvexPiece piece = piece_from_points(model.shape.vertices_O, "model '" + model.id + "'");
  const double hull_volume = convex_hull(model.shape.vertices_O).volume_m3;
  if (std::abs(hull_volume - model.shape.volume()) > 1e-9 + 1e-6 * hull_volume) {
    throw std::invalid_argument("model '" + model.id +
                                "' is not convex and has no convex parts to render");
  }
  shape.pieces.push_back(piece);
  return shape;
}

Scene Scene::from_world_model(const WorldModel& world, const ModelLibrary& models) {
  Scene scene;
  for (const ObjectInstance& object : world.objects) {
    scene.add(object.instance_id, models.get(object.model_id), object.X_WO);
  }
  return scene;
}

int Scene::add(std::string instance_id, const ObjectModel& model, const Pose& X_WO) {
  auto it = shapes_.find(model.id);
  if (it == shapes_.end()) {
    it = shapes_.emplace(model.id, std::make_shared<const RenderShape>(make_render_shape(model)))
             .first;
  }
  return add(SceneObject{.instance_id = std::move(instance_id), .shape = it->second, .X_WO = X_WO});
}

int Scene::add(SceneObject object) {
  if (object.shape == nullptr) {
    throw std::invalid_argument("scene object '" + object.instance_id + "' has no shape");
  }
  if (find(object.instance_id) >= 0) {
    throw std::invalid_argument("scene object '" + object.instance_id +
                                "' is already in the scene");
  }
  shapes_.try_emplace(object.shape->model_id, object.shape);
  objects_.push_back(std::move(object));
  return static_cast<int>(objects_.size()) - 1;
}

void Scene::remove(int index) { objects_.erase(objects_.begin() + index); }

void Scene::set_pose(int index, const Pose& X_WO) {
  objects_.at(static_cast<std::size_t>(index)).X_WO = X_WO;
}

int Scene::find(std::string_view instance_id) const {
  for (std::size_t i = 0; i < objects_.size(); ++i) {
    if (objects_[i].instance_id == instance_id) {
      return static_cast<int>(i);
    }
  }
  return -1;
}

}  // namespace apo::sensor_sim
