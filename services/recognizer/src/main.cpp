// apo-recognizer-pcl: range images in, world models out (Ikeuchi & Suehiro 1994, Sec. IV-B), with
// the face-based PCL fitter.

#include <memory>

#include "apo/dds/service.hpp"
#include "apo/recognizer/pcl_fitter.hpp"
#include "recognizer_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "recognizer",
      .implementation = "pcl",
      .summary =
          "recognizes the manipulated object and its pose from the range captures "
          "(apo/camera/range -> apo/world/model), face-based PCL fitter"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::recognizer::RecognizerNode>(ctx, [](apo::ParamReader& params) {
      return std::make_unique<apo::recognizer::PclFaceFitter>(
          apo::recognizer::read_pcl_fitter_params(params));
    });
  });
}
