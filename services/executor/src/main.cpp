// apo-executor: task plans in, executed in a Bullet physics world and verified, execution results
// out (Ikeuchi & Suehiro 1994, Sec. IV-D, Figs. 18-20).

#include <memory>

#include "apo/dds/service.hpp"
#include "executor_node.hpp"

int main(int argc, char** argv) {
  const apo::dds::ServiceInfo info{
      .name = "executor",
      .implementation = "",
      .summary =
          "executes each task plan in a Bullet workcell and verifies the achieved relation "
          "(apo/plan/task_plan + apo/relation/transition + apo/world/model -> "
          "apo/execution/result)"};
  return apo::dds::service_main(argc, argv, info, [](apo::dds::ServiceContext& ctx) {
    return std::make_unique<apo::executor::ExecutorNode>(ctx);
  });
}
