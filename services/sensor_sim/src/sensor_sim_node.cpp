#include "sensor_sim_node.hpp"

#include <chrono>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>

#include "apo/dds/topics.hpp"
#include "conversions.hpp"

namespace apo::sensor_sim {
namespace {

// How often the clock is saved: a restart repeats at most this many frames.
constexpr std::uint64_t kSaveEveryFrames = 10;

SensorSimParams params_from_context(const dds::ServiceContext& ctx,
                                    const std::optional<std::filesystem::path>& ground_truth) {
  const std::filesystem::path base = ctx.config_directory();
  SensorSimParams params = params_from_json(ctx.config(), ctx.config_source(), base);
  if (ground_truth) {
    params.ground_truth_file = *ground_truth;
  }
  return params;
}

Simulator make_simulator(const SensorSimParams& p) {
  return Simulator(load_scenario(p.scenario_file), {.frame_rate_hz = p.frame_rate_hz,
                                                    .lighting = p.lighting,
                                                    .range_noise = p.range_noise,
                                                    .seed = p.seed,
                                                    .repeat = p.repeat});
}

}  // namespace

SensorSimNode::SensorSimNode(dds::ServiceContext& ctx,
                             const std::optional<std::filesystem::path>& ground_truth_file)
    : SensorSimNode(ctx, params_from_context(ctx, ground_truth_file)) {}

SensorSimNode::SensorSimNode(dds::ServiceContext& ctx, SensorSimParams params)
    : health_(ctx.health()),
      params_(std::move(params)),
      simulator_(make_simulator(params_)),
      image_writer_(ctx.participant(), dds::kCameraImage),
      range_writer_(ctx.participant(), dds::kCameraRange),
      request_reader_(ctx.participant(), dds::kCaptureRequest),
      start_ns_(dds::now_ns()) {
  if (!params_.ground_truth_file.empty()) {
    write_ground_truth(simulator_.ground_truth(), params_.ground_truth_file);
    std::cerr << "[info] sensor-sim: ground truth of '" << simulator_.scenario().name
              << "' written to " << params_.ground_truth_file.string() << '\n';
  }
  if (const Playback& play = simulator_.playback(); play.passes > 1) {
    std::cerr << "[info] sensor-sim: '" << simulator_.scenario().name << "' plays tasks "
              << play.loop_first_task + 1 << " to " << play.scenario_tasks << " " << play.passes
              << " times: " << play.task_count() << " tasks, " << simulator_.duration_s() << " s\n";
  }
  if (const auto directory = state_directory()) {
    state_file_.emplace(*directory / "sensor-sim.state");
    restore_clock();
  }
  const CameraIntrinsics& k = simulator_.scenario().workcell.camera.intrinsics;
  prepare_image(frame_, k.width, k.height);
  const auto period = std::chrono::nanoseconds(
      static_cast<std::int64_t>(std::llround(1e9 / (params_.frame_rate_hz * params_.time_scale))));
  ctx.loop().every(period, [this] { on_tick(); });
  ctx.loop().on(request_reader_,
                [this](msg::CaptureRequest& request) { on_capture_request(request); });
}

void SensorSimNode::save_clock() {
  if (!state_file_) {
    return;
  }
  try {
    state_file_->save(clock_to_json(clock()));
  } catch (const std::exception& e) {
    std::cerr << "[warn] sensor-sim: " << e.what() << '\n';
    health_.record_error(e.what());
  }
}

ScenarioClock SensorSimNode::clock() const {
  return {.scenario = simulator_.scenario().name,
          .frame_rate_hz = params_.frame_rate_hz,
          .time_scale = params_.time_scale,
          .seed = params_.seed,
          .repeat = params_.repeat,
          .start_ns = start_ns_,
          .next_frame = next_frame_};
}

void SensorSimNode::restore_clock() {
  const LoadedState loaded = state_file_->load();
  std::string error = loaded.error;
  if (loaded.data) {
    try {
      const ScenarioClock saved = clock_from_json(loaded.data->state);
      if (!saved.same_play(clock())) {
        std::cerr << "[info] sensor-sim: the state file " << state_file_->path().string()
                  << " is of another play (scenario '" << saved.scenario
                  << "'); the scenario starts from its beginning\n";
        return;
      }
      start_ns_ = saved.start_ns;
      next_frame_ = saved.next_frame;
      resume_ = next_frame_ > 0;
      std::cerr << "[info] sensor-sim: clock restored from " << state_file_->path().string()
                << ": the scenario goes on at frame " << next_frame_
                << " (t = " << simulator_.frame_time_s(next_frame_)
                << " s) once a reader of its frames has matched\n";
      return;
    } catch (const std::exception& e) {
      error = "state file " + state_file_->path().string() + " ignored: " + e.what();
    }
  }
  if (!error.empty()) {
    std::cerr << "[warn] sensor-sim: " << error << "; the scenario starts from its beginning\n";
    health_.record_error(error);
  }
}

double SensorSimNode::now_s() const {
  return next_frame_ == 0 ? 0.0 : simulator_.frame_time_s(next_frame_ - 1);
}

void SensorSimNode::on_tick() {
  // The scenario's clock starts with the first subscriber, so nobody misses its beginning (until
  // then, captures are stamped from the node's start); after a restart it goes on once one has
  // matched again.
  if (next_frame_ == 0 || resume_) {
    if (image_writer_.matched_readers() == 0) {
      return;
    }
    if (next_frame_ == 0) {
      start_ns_ = dds::now_ns();
    }
    resume_ = false;
  }
  if (next_frame_ % kSaveEveryFrames == 0) {
    save_clock();
  }
  const std::uint64_t k = next_frame_;
  simulator_.render_frame(k, frame_.data().data(), frame_.step());
  msg::Header header;
  header.stamp_ns(start_ns_ +
                  static_cast<std::uint64_t>(std::llround(simulator_.frame_time_s(k) * 1e9)));
  header.sequence_number(k + 1);
  header.frame_id("camera");
  header.segment_id(0);
  frame_.header(header);
  frame_.frame_index(k);
  image_writer_.write(frame_);
  ++next_frame_;
}

void SensorSimNode::on_capture_request(const msg::CaptureRequest& request) {
  // At the time the request was made (its stamp is that of the frame that prompted it), so a
  // request answered again after a restart of this simulator gives the same image.
  const double t = clock().capture_time_s(request.header().stamp_ns(), now_s());
  // The same request (capture id) gives the same image.
  const std::uint64_t seed = params_.seed * 0x9E3779B97F4A7C15ULL + request.capture_id();
  to_msg(simulator_.capture_range(t, seed), range_);
  msg::Header header;
  header.stamp_ns(start_ns_ + static_cast<std::uint64_t>(std::llround(t * 1e9)));
  header.sequence_number(++range_sequence_);
  header.frame_id("sensor");
  header.segment_id(request.header().segment_id());
  range_.header(header);
  range_.capture_id(request.capture_id());
  range_.purpose(request.purpose());
  range_writer_.write(range_);
  std::cerr << "[info] sensor-sim: capture " << request.capture_id() << " (segment "
            << request.header().segment_id() << ") at t = " << t << " s\n";
}

}  // namespace apo::sensor_sim
