// apo-relation-classifier: world models in, assembly relation transitions out (Ikeuchi &
// Suehiro 1994, Sec. IV-C and IV-D).

#include <memory>

#include "apo/dds/service.hpp"
#include "relation_classifier_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "relation-classifier",
      .implementation = "",
      .summary =
          "classifies the assembly relation transition of each task (apo/world/model -> "
          "apo/relation/transition)"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::relation_classifier::RelationClassifierNode>(ctx);
  });
}
