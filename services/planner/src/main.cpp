// apo-planner: relation transitions and world models in, task plans out (Ikeuchi & Suehiro 1994,
// Sec. III-D and IV-D).

#include <memory>

#include "apo/dds/service.hpp"
#include "planner_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "planner",
      .implementation = "",
      .summary =
          "instantiates the task models of each relation transition (apo/relation/transition "
          "+ apo/world/model -> apo/plan/task_plan)"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::planner::PlannerNode>(ctx);
  });
}
