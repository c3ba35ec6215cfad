#pragma once

// apo-recorder: always-on recording of the pipeline's topics into MCAP files (config/
// recorder.json), split by size or age. The recording runs on the Recorder's own thread and
// participant (raw types cannot share a participant with the generated ones of the heartbeat);
// this node only owns it.

#include <memory>

#include "apo/dds/service.hpp"
#include "apo/recorder/params.hpp"
#include "recording.hpp"

namespace apo::recorder {

class RecorderNode : public dds::Node {
 public:
  // Parses ctx.config() and starts recording with `dds` (the service's own DDS options).
  // @throws ParamError on a bad config, std::invalid_argument on an unknown topic, and when the
  // first file cannot be created.
  RecorderNode(dds::ServiceContext& ctx, const dds::DdsOptions& dds);

  const Recorder& recorder() const { return *recorder_; }

 private:
  std::unique_ptr<Recorder> recorder_;
};

}  // namespace apo::recorder
