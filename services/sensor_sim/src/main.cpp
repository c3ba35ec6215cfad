// apo-sensor-sim: plays a demonstration scenario as camera frames and range images (Ikeuchi &
// Suehiro 1994, Sec. IV-A and IV-B). `--ground-truth FILE` writes the scenario's ground truth.

#include <iostream>
#include <memory>

#include "apo/dds/service.hpp"
#include "apo/sensor_sim/params.hpp"
#include "sensor_sim_node.hpp"

int main(int argc, char** argv) {
  std::optional<std::filesystem::path> ground_truth;
  try {
    if (auto file = apo::sensor_sim::take_option(argc, argv, "--ground-truth")) {
      ground_truth = *file;
    }
  } catch (const std::exception& e) {
    std::cerr << "apo-sensor-sim: " << e.what() << '\n';
    return 2;
  }
  const apo::dds::ServiceInfo info{
      .name = "sensor-sim",
      .implementation = "",
      .summary =
          "camera frames and range images of a scenario (apo/camera/image, "
          "apo/camera/capture_request -> apo/camera/range); --ground-truth FILE"};
  return apo::dds::service_main(argc, argv, info, [&](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::sensor_sim::SensorSimNode>(ctx, ground_truth);
  });
}
