// apo-segmenter: cuts the camera's brightness stream into assembly tasks and requests the range
// capture that closes each one (Ikeuchi & Suehiro 1994, Sec. IV-A).

#include <memory>

#include "apo/dds/service.hpp"
#include "segmenter_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "segmenter",
      .implementation = "",
      .summary =
          "temporal segmentation of the brightness stream (apo/camera/image -> "
          "apo/segment/event, apo/camera/capture_request)"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::segmenter::SegmenterNode>(ctx);
  });
}
