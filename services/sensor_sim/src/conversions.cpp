#include "conversions.hpp"

#include "apo/dds/conversions.hpp"

namespace apo::sensor_sim {

void to_msg(const RangeImageData& image, msg::RangeImage& out) {
  msg::CameraIntrinsics k;
  k.width(static_cast<std::uint32_t>(image.intrinsics.width));
  k.height(static_cast<std::uint32_t>(image.intrinsics.height));
  k.fx(image.intrinsics.fx);
  k.fy(image.intrinsics.fy);
  k.cx(image.intrinsics.cx);
  k.cy(image.intrinsics.cy);
  out.intrinsics(k);
  out.X_WS(dds::to_msg(image.X_WS));
  out.min_depth_m(image.min_depth_m);
  out.max_depth_m(image.max_depth_m);
  out.depth_m().assign(image.depth_m.begin(), image.depth_m.end());
}

RangeImageData from_msg(const msg::RangeImage& m) {
  RangeImageData image;
  image.intrinsics = {.width = static_cast<int>(m.intrinsics().width()),
                      .height = static_cast<int>(m.intrinsics().height()),
                      .fx = m.intrinsics().fx(),
                      .fy = m.intrinsics().fy(),
                      .cx = m.intrinsics().cx(),
                      .cy = m.intrinsics().cy()};
  image.X_WS = dds::from_msg(m.X_WS());
  image.min_depth_m = m.min_depth_m();
  image.max_depth_m = m.max_depth_m();
  image.depth_m.assign(m.depth_m().begin(), m.depth_m().end());
  image.object_index.assign(image.depth_m.size(), -1);
  return image;
}

void prepare_image(msg::Image& out, int width, int height) {
  out.width(static_cast<std::uint32_t>(width));
  out.height(static_cast<std::uint32_t>(height));
  out.step(static_cast<std::uint32_t>(width));
  out.encoding(msg::PIXEL_MONO8);
  out.data().resize(static_cast<std::size_t>(width) * static_cast<std::size_t>(height));
}

}  // namespace apo::sensor_sim
