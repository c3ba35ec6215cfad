#include "apo/common/model_library.hpp"

#include <algorithm>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "apo/common/params.hpp"

namespace apo {
namespace {

// Two rotations are the same symmetry if they differ by less than this [rad].
constexpr double kSymmetryAngleTolerance = 1e-6;

std::string join(const std::vector<std::string>& items, std::string_view separator) {
  std::string out;
  for (const auto& item : items) {
    out += (out.empty() ? "" : std::string(separator)) + item;
  }
  return out;
}

std::string number(double value) {
  std::ostringstream out;
  out.precision(6);
  out << value;
  return out.str();
}

bool same_rotation(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rotation_angle(a.transpose() * b) <= kSymmetryAngleTolerance;
}

void validate_symmetries(const ObjectModel& model, double tol, std::vector<std::string>& problems) {
  const auto& symmetries = model.symmetries;
  if (symmetries.empty()) {
    problems.push_back("symmetries: the list is empty; it must contain at least the identity");
    return;
  }
  bool rotations_ok = true;
  for (std::size_t i = 0; i < symmetries.size(); ++i) {
    if (!is_rotation(symmetries[i], 1e-9)) {
      problems.push_back("symmetries[" + std::to_string(i) + "] is not a rotation");
      rotations_ok = false;
    }
  }
  if (!rotations_ok) {
    return;
  }
  if (std::none_of(symmetries.begin(), symmetries.end(), [](const Eigen::Matrix3d& S) {
        return same_rotation(S, Eigen::Matrix3d::Identity());
      })) {
    problems.push_back("symmetries: the identity is missing");
  }
  const auto& vertices = model.shape.vertices_O;
  for (std::size_t i = 0; i < symmetries.size(); ++i) {
    for (std::size_t j = i + 1; j < symmetries.size(); ++j) {
      if (same_rotation(symmetries[i], symmetries[j])) {
        problems.push_back("symmetries[" + std::to_string(i) + "] and symmetries[" +
                           std::to_string(j) + "] are the same rotation");
      }
    }
    for (std::size_t v = 0; v < vertices.size(); ++v) {
      const Eigen::Vector3d mapped = symmetries[i] * vertices[v];
      const bool lands_on_vertex =
          std::any_of(vertices.begin(), vertices.end(),
                      [&](const Eigen::Vector3d& w) { return (w - mapped).norm() <= tol; });
      if (!lands_on_vertex) {
        problems.push_back("symmetries[" + std::to_string(i) +
                           "] does not map the shape onto "
                           "itself: vertex " +
                           std::to_string(v) + " goes to (" + number(mapped.x()) + ", " +
                           number(mapped.y()) + ", " + number(mapped.z()) +
                           "), which is not a vertex");
        break;
      }
    }
  }
  // pose_error minimizes over the list, so it must be closed under composition.
  for (std::size_t i = 0; i < symmetries.size(); ++i) {
    for (std::size_t j = 0; j < symmetries.size(); ++j) {
      const Eigen::Matrix3d product = symmetries[i] * symmetries[j];
      if (std::none_of(symmetries.begin(), symmetries.end(),
                       [&](const Eigen::Matrix3d& S) { return same_rotation(S, product); })) {
        problems.push_back("symmetries are not a group: symmetries[" + std::to_string(i) +
                           "] * symmetries[" + std::to_string(j) + "] is not in the list");
        return;
      }
    }
  }
}

void validate_grasps(const ObjectModel& model, double tol, std::vector<std::string>& problems) {
  std::set<std::string> ids;
  Eigen::AlignedBox3d bounds = model.shape.bounds();
  bounds.min().array() -= tol;
  bounds.max().array() += tol;
  for (std::size_t i = 0; i < model.grasps.size(); ++i) {
    const Grasp& grasp = model.grasps[i];
    const std::string label = "grasps[" + std::to_string(i) + "] '" + grasp.id + "'";
    if (grasp.id.empty()) {
      problems.push_back(label + ": the id is empty");
    } else if (!ids.insert(grasp.id).second) {
      problems.push_back(label + ": another grasp has the same id");
    }
    if (!std::isfinite(grasp.opening_m) || grasp.opening_m <= 0.0) {
      problems.push_back(label + ": opening_m must be positive, got " + number(grasp.opening_m));
    }
    if (!is_rigid(grasp.X_OG)) {
      problems.push_back(label + ": the pose X_OG is not a rigid transform");
    } else if (!bounds.contains(grasp.X_OG.translation())) {
      problems.push_back(label + ": the grasp centre lies outside the object's bounding box");
    }
  }
}

}  // namespace

std::vector<std::string> ObjectModel::validate(double tolerance_m) const {
  std::vector<std::string> problems;
  if (id.empty()) {
    problems.push_back("id: the model id is empty");
  }
  if (!std::isfinite(mass_kg) || mass_kg <= 0.0) {
    problems.push_back("mass_kg must be positive, got " + number(mass_kg));
  }
  if (!std::isfinite(albedo) || albedo < 0.0 || albedo > 1.0) {
    problems.push_back("albedo must be in [0, 1], got " + number(albedo));
  }
  std::vector<std::string> shape_problems = shape.validate(tolerance_m);
  if (!shape_problems.empty()) {
    // Parts, grasps and symmetries are checked against the shape; a broken shape breaks them.
    problems.insert(problems.end(), shape_problems.begin(), shape_problems.end());
    return problems;
  }
  const auto part_problems = validate_convex_parts(shape, convex_parts, tolerance_m);
  problems.insert(problems.end(), part_problems.begin(), part_problems.end());
  validate_grasps(*this, tolerance_m, problems);
  validate_symmetries(*this, tolerance_m, problems);
  return problems;
}

const Grasp* ObjectModel::find_grasp(std::string_view grasp_id) const {
  const auto it =
      std::find_if(grasps.begin(), grasps.end(), [&](const Grasp& g) { return g.id == grasp_id; });
  return it == grasps.end() ? nullptr : &*it;
}

ObjectModel object_model_from_json(const nlohmann::json& j, const std::string& source) {
  ParamReader r(j, source);
  ObjectModel model;
  r.require("id", model.id);
  r.read("description", model.description);
  r.require("mass_kg", model.mass_kg);
  r.read("albedo", model.albedo);
  r.require("vertices", model.shape.vertices_O);
  const int vertex_count = static_cast<int>(model.shape.vertices_O.size());
  for (ParamReader& f : r.require_array("faces")) {
    Face face;
    f.require("name", face.name);
    f.require("loop", face.loop);
    for (std::size_t k = 0; k < face.loop.size(); ++k) {
      if (face.loop[k] < 0 || face.loop[k] >= vertex_count) {
        f.fail("loop[" + std::to_string(k) + "]", "vertex index " + std::to_string(face.loop[k]) +
                                                      " is out of range (" +
                                                      std::to_string(vertex_count) + " vertices)");
      }
    }
    model.shape.faces.push_back(std::move(face));
  }
  model.shape.update_face_planes();
  for (ParamReader& p : r.array("convex_parts")) {
    ConvexPart part;
    p.require("name", part.name);
    p.require("vertices", part.vertices_O);
    model.convex_parts.push_back(std::move(part));
  }
  for (ParamReader& g : r.array("grasps")) {
    Grasp grasp;
    g.require("id", grasp.id);
    ParamReader pose = g.require_object("pose");
    grasp.X_OG = read_pose(pose);
    g.require("opening_m", grasp.opening_m);
    model.grasps.push_back(std::move(grasp));
  }
  if (r.has("symmetries")) {
    model.symmetries.clear();
    for (ParamReader& s : r.require_array("symmetries")) {
      Eigen::Vector3d axis = Eigen::Vector3d::Zero();
      double angle_rad = 0.0;
      s.require("axis", axis);
      s.require("angle_rad", angle_rad);
      if (axis.norm() < 1e-9) {
        s.fail("axis", "the rotation axis must not be zero");
      }
      model.symmetries.push_back(
          Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix());
    }
  }
  r.finish();
  const std::vector<std::string> problems = model.validate();
  if (!problems.empty()) {
    throw ParamError(source + ": model '" + model.id + "': " + join(problems, "; "));
  }
  return model;
}

nlohmann::json object_model_to_json(const ObjectModel& model) {
  const auto point = [](const Eigen::Vector3d& p) { return nlohmann::json{p.x(), p.y(), p.z()}; };
  nlohmann::json j;
  j["id"] = model.id;
  j["description"] = model.description;
  j["mass_kg"] = model.mass_kg;
  j["albedo"] = model.albedo;
  j["vertices"] = nlohmann::json::array();
  for (const Eigen::Vector3d& v : model.shape.vertices_O) {
    j["vertices"].push_back(point(v));
  }
  j["faces"] = nlohmann::json::array();
  for (const Face& face : model.shape.faces) {
    j["faces"].push_back({{"name", face.name}, {"loop", face.loop}});
  }
  j["convex_parts"] = nlohmann::json::array();
  for (const ConvexPart& part : model.convex_parts) {
    nlohmann::json vertices = nlohmann::json::array();
    for (const Eigen::Vector3d& v : part.vertices_O) {
      vertices.push_back(point(v));
    }
    j["convex_parts"].push_back({{"name", part.name}, {"vertices", vertices}});
  }
  j["grasps"] = nlohmann::json::array();
  for (const Grasp& grasp : model.grasps) {
    j["grasps"].push_back(
        {{"id", grasp.id}, {"pose", pose_to_json(grasp.X_OG)}, {"opening_m", grasp.opening_m}});
  }
  j["symmetries"] = nlohmann::json::array();
  for (const Eigen::Matrix3d& symmetry : model.symmetries) {
    const Eigen::AngleAxisd axis_angle(symmetry);
    j["symmetries"].push_back(
        {{"axis", point(axis_angle.axis())}, {"angle_rad", axis_angle.angle()}});
  }
  return j;
}

ObjectModel load_object_model(const std::filesystem::path& file) {
  return object_model_from_json(load_json_file(file), file.string());
}

ModelLibrary ModelLibrary::load_directory(const std::filesystem::path& directory) {
  std::error_code error;
  if (!std::filesystem::is_directory(directory, error)) {
    throw ParamError("model directory '" + directory.string() + "' does not exist");
  }
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(directory)) {
    if (entry.is_regular_file() && entry.path().extension() == ".json") {
      files.push_back(entry.path());
    }
  }
  if (files.empty()) {
    throw ParamError("model directory '" + directory.string() + "' has no *.json model files");
  }
  std::sort(files.begin(), files.end());
  return load_files(files);
}

ModelLibrary ModelLibrary::load_files(const std::vector<std::filesystem::path>& files) {
  ModelLibrary library;
  for (const auto& file : files) {
    library.add(load_object_model(file), file.string());
  }
  return library;
}

void ModelLibrary::add(ObjectModel model, const std::string& source) {
  const std::vector<std::string> problems = model.validate();
  if (!problems.empty()) {
    throw ParamError(source + ": model '" + model.id + "': " + join(problems, "; "));
  }
  const auto existing = sources_.find(model.id);
  if (existing != sources_.end()) {
    throw ParamError(source + ": model id '" + model.id + "' is already defined by " +
                     existing->second);
  }
  sources_.emplace(model.id, source);
  std::string id = model.id;
  models_.emplace(std::move(id), std::move(model));
}

const ObjectModel& ModelLibrary::get(std::string_view id) const {
  const ObjectModel* model = find(id);
  if (model == nullptr) {
    throw std::out_of_range("unknown model '" + std::string(id) + "' (known: " +
                            (models_.empty() ? std::string("none") : join(ids(), ", ")) + ")");
  }
  return *model;
}

const ObjectModel* ModelLibrary::find(std::string_view id) const {
  const auto it = models_.find(id);
  return it == models_.end() ? nullptr : &it->second;
}

bool ModelLibrary::contains(std::string_view id) const { return find(id) != nullptr; }

std::vector<std::string> ModelLibrary::ids() const {
  std::vector<std::string> result;
  result.reserve(models_.size());
  for (const auto& [id, model] : models_) {
    result.push_back(id);
  }
  return result;
}

std::size_t ModelLibrary::size() const { return models_.size(); }

}  // namespace apo
