// apo-recognizer-ppf: range images in, world models out (Ikeuchi & Suehiro 1994, Sec. IV-B), with
// the OpenCV surface_matching fitter (point pair features + ICP). Same topics and node as
// apo-recognizer-pcl; either replaces the other.

#include <memory>

#include "apo/dds/service.hpp"
#include "apo/recognizer/ppf_fitter.hpp"
#include "recognizer_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "recognizer",
      .implementation = "ppf",
      .summary =
          "recognizes the manipulated object and its pose from the range captures "
          "(apo/camera/range -> apo/world/model), OpenCV point pair feature fitter"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::recognizer::RecognizerNode>(ctx, [](apo::ParamReader& params) {
      return std::make_unique<apo::recognizer::PpfFitter>(
          apo::recognizer::read_ppf_fitter_params(params));
    });
  });
}
