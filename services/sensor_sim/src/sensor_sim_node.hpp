#pragma once

// The DDS side of apo-sensor-sim: camera frames out (apo/camera/image) at the frame rate, range
// images (apo/camera/range) in answer to capture requests (apo/camera/capture_request). The
// scenario, the rendering and the ground truth are in the core.

#include <cstdint>
#include <filesystem>
#include <optional>

#include "apo/common/state_file.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/sensor_sim/clock.hpp"
#include "apo/sensor_sim/params.hpp"
#include "apo/sensor_sim/simulator.hpp"

namespace apo::sensor_sim {

class SensorSimNode : public dds::Node {
 public:
  // Parses ctx.config() (relative paths against the config file's folder), loads the scenario and
  // writes the ground truth if asked (`ground_truth_file` overrides the config's); throws on any
  // problem.
  explicit SensorSimNode(dds::ServiceContext& ctx,
                         const std::optional<std::filesystem::path>& ground_truth_file = {});
  SensorSimNode(dds::ServiceContext& ctx, SensorSimParams params);

  // Frames published so far.
  std::uint64_t frames_published() const { return next_frame_; }

 private:
  void on_tick();
  void on_capture_request(const msg::CaptureRequest& request);
  // Simulated time of the latest published frame [s].
  double now_s() const;
  // The clock of this play; the state file ($STATE_DIRECTORY/sensor-sim.state) keeps it once
  // the scenario has started, and a restart goes on with it.
  ScenarioClock clock() const;
  void restore_clock();
  void save_clock();

  dds::Health& health_;
  SensorSimParams params_;
  Simulator simulator_;
  dds::Writer<msg::Image> image_writer_;
  dds::Writer<msg::RangeImage> range_writer_;
  dds::Reader<msg::CaptureRequest> request_reader_;
  msg::Image frame_;
  msg::RangeImage range_;
  std::uint64_t next_frame_ = 0;
  std::uint64_t start_ns_ = 0;
  std::uint64_t range_sequence_ = 0;
  std::optional<StateFile> state_file_;
  // Restored: wait for a reader of the frames before going on.
  bool resume_ = false;
};

}  // namespace apo::sensor_sim
