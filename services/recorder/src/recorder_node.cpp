#include "recorder_node.hpp"

#include <cstdlib>
#include <iostream>

namespace apo::recorder {

RecorderNode::RecorderNode(dds::ServiceContext& ctx, const dds::DdsOptions& dds) {
  const RecorderParams params = recorder_params_from_json(ctx.config(), ctx.config_source());
  const char* state = std::getenv("STATE_DIRECTORY");  // set by systemd for StateDirectory=
  const auto directory =
      resolve_output_directory(params.output_directory, state != nullptr ? state : "");
  recorder_ = std::make_unique<Recorder>(dds, ctx.info().name + "-capture",
                                         recording_options(params, directory), &ctx.health());
  const auto files = recorder_->files();
  std::cerr << "[info] recording to "
            << (files.empty() ? directory.string() : files.back().string()) << '\n';
}

}  // namespace apo::recorder
