#include "apo/recognizer/reference.hpp"

#include <cstring>
#include <stdexcept>

namespace apo::recognizer {
namespace {

static_assert(sizeof(float) == 4, "float32 depths");

std::uint64_t unsigned_key(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number_integer() || j[key].get<std::int64_t>() < 0) {
    throw std::runtime_error(std::string("recognizer state: '") + key +
                             "' is missing or not an unsigned integer");
  }
  return j[key].get<std::uint64_t>();
}

double number_key(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j[key].is_number()) {
    throw std::runtime_error(std::string("recognizer state: '") + key +
                             "' is missing or not a number");
  }
  return j[key].get<double>();
}

}  // namespace

StateData reference_to_state(const Reference& r) {
  const CameraIntrinsics& k = r.image.intrinsics;
  StateData out;
  out.state = {{"format", "apo-recognizer/1"},
               {"segment_id", r.segment_id},
               {"capture_id", r.capture_id},
               {"stamp_ns", r.stamp_ns},
               {"intrinsics",
                {{"width", k.width},
                 {"height", k.height},
                 {"fx", k.fx},
                 {"fy", k.fy},
                 {"cx", k.cx},
                 {"cy", k.cy}}},
               {"X_WS", pose_to_json(r.image.X_WS)},
               {"min_depth_m", r.image.min_depth_m},
               {"max_depth_m", r.image.max_depth_m},
               {"world", world_model_to_json(r.world)}};
  out.blob.resize(r.image.depth_m.size() * sizeof(float));
  if (!out.blob.empty()) {
    std::memcpy(out.blob.data(), r.image.depth_m.data(), out.blob.size());
  }
  return out;
}

Reference reference_from_state(const StateData& state, const ModelLibrary& models) {
  const nlohmann::json& j = state.state;
  if (!j.is_object() || !j.contains("format") || j["format"] != "apo-recognizer/1") {
    throw std::runtime_error("not a recognizer state (format apo-recognizer/1)");
  }
  Reference r;
  r.segment_id = unsigned_key(j, "segment_id");
  r.capture_id = unsigned_key(j, "capture_id");
  r.stamp_ns = unsigned_key(j, "stamp_ns");
  if (!j.contains("intrinsics") || !j["intrinsics"].is_object()) {
    throw std::runtime_error("recognizer state: 'intrinsics' is missing");
  }
  const nlohmann::json& k = j["intrinsics"];
  const std::uint64_t width = unsigned_key(k, "width");
  const std::uint64_t height = unsigned_key(k, "height");
  if (width == 0 || height == 0 || width > 8192 || height > 8192) {
    throw std::runtime_error("recognizer state: image size out of range");
  }
  r.image.intrinsics.width = static_cast<int>(width);
  r.image.intrinsics.height = static_cast<int>(height);
  r.image.intrinsics.fx = number_key(k, "fx");
  r.image.intrinsics.fy = number_key(k, "fy");
  r.image.intrinsics.cx = number_key(k, "cx");
  r.image.intrinsics.cy = number_key(k, "cy");
  r.image.min_depth_m = static_cast<float>(number_key(j, "min_depth_m"));
  r.image.max_depth_m = static_cast<float>(number_key(j, "max_depth_m"));
  try {
    r.image.X_WS = pose_from_json(j.at("X_WS"), "recognizer state X_WS");
    r.world = world_model_from_json(j.at("world"), "recognizer state world");
  } catch (const std::exception& e) {
    throw std::runtime_error(std::string("recognizer state: ") + e.what());
  }
  if (const std::vector<std::string> problems = r.world.validate(models); !problems.empty()) {
    throw std::runtime_error("recognizer state: world: " + problems.front());
  }
  const std::size_t pixels = static_cast<std::size_t>(width * height);
  if (state.blob.size() != pixels * sizeof(float)) {
    throw std::runtime_error("recognizer state: the depth image has " +
                             std::to_string(state.blob.size()) + " bytes, " +
                             std::to_string(width) + " x " + std::to_string(height) +
                             " float32 need " + std::to_string(pixels * sizeof(float)));
  }
  r.image.depth_m.resize(pixels);
  std::memcpy(r.image.depth_m.data(), state.blob.data(), state.blob.size());
  return r;
}

bool needs_recognition(std::uint64_t segment_id, const Reference* restored) {
  return restored == nullptr || segment_id > restored->segment_id;
}

}  // namespace apo::recognizer
