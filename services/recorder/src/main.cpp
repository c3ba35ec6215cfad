// apo-recorder: records the pipeline's topics to MCAP files, always on (deploy/systemd).

#include <memory>

#include "apo/dds/service.hpp"
#include "recorder_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "recorder",
      .implementation = "",
      .summary =
          "records the pipeline's topics to MCAP files (config: output_directory, topics, "
          "compression, chunking, splitting)"};
  // The recording participant uses the same DDS options as the service's own; service_main
  // reports a bad command line itself.
  apo::dds::DdsOptions dds;
  try {
    dds = apo::dds::parse_service_args(argc, argv).dds;
  } catch (const std::exception&) {
  }
  return apo::dds::service_main(argc, argv, info, [&](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::recorder::RecorderNode>(ctx, dds);
  });
}
