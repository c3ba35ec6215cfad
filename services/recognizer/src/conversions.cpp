#include "conversions.hpp"

#include "apo/dds/conversions.hpp"

namespace apo::recognizer {

DepthImage from_msg(const msg::RangeImage& m) {
  DepthImage image;
  const msg::CameraIntrinsics& k = m.intrinsics();
  image.intrinsics = {.width = static_cast<int>(k.width()),
                      .height = static_cast<int>(k.height()),
                      .fx = k.fx(),
                      .fy = k.fy(),
                      .cx = k.cx(),
                      .cy = k.cy()};
  image.X_WS = dds::from_msg(m.X_WS());
  image.min_depth_m = m.min_depth_m();
  image.max_depth_m = m.max_depth_m();
  image.depth_m = m.depth_m();
  return image;
}

msg::WorldModel to_msg(const WorldModel& world, std::uint64_t capture_id) {
  msg::WorldModel m = dds::to_msg(world);
  m.capture_id(capture_id);
  return m;
}

}  // namespace apo::recognizer
