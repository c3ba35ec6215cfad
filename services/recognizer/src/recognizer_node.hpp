#pragma once

// The DDS side of apo-recognizer: range images in (apo/camera/range), world models out
// (apo/world/model, a PRE and a POST sample per segment). One node serves every implementation:
// main() hands it a factory for its Fitter. The recognition itself is in the core (Recognizer).

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <utility>

#include "apo/common/params.hpp"
#include "apo/common/state_file.hpp"
#include "apo/dds/reader.hpp"
#include "apo/dds/service.hpp"
#include "apo/dds/writer.hpp"
#include "apo/recognizer/fitter.hpp"
#include "apo/recognizer/params.hpp"
#include "apo/recognizer/recognizer.hpp"
#include "apo/recognizer/reference.hpp"

namespace apo::recognizer {

// Builds the implementation's Fitter from the "fitter" object of the config file. The factory
// reads its keys from `fitter_params`; the node calls finish() afterwards, so a key the factory
// did not read is an error at startup.
using FitterFactory = std::function<std::unique_ptr<Fitter>(ParamReader& fitter_params)>;

class RecognizerNode : public dds::Node {
 public:
  // Parses ctx.config() (relative paths against the config file's folder), loads the models and
  // the workcell, builds the fitter and prepares it for the library; throws on any problem.
  RecognizerNode(dds::ServiceContext& ctx, const FitterFactory& make_fitter);
  RecognizerNode(dds::ServiceContext& ctx, RecognizerParams params, std::unique_ptr<Fitter> fitter);

 private:
  RecognizerNode(dds::ServiceContext& ctx,
                 std::pair<RecognizerParams, std::unique_ptr<Fitter>> parsed);

  struct Capture {
    DepthImage image;
    std::uint64_t capture_id = 0;
    std::uint64_t stamp_ns = 0;
  };
  // The state after a capture: the capture and the world it shows.
  struct State {
    Capture capture;
    WorldModel world;
  };

  void on_range(const msg::RangeImage& sample);
  void handle_initial(Capture capture);
  // Recognizes segment k from the latest state before it; false if there is none yet.
  bool recognize(std::uint64_t segment_id);
  void publish(const WorldModel& world, const Capture& capture);
  void forget_old();
  // The reference ($STATE_DIRECTORY/recognizer.state): restored at start, saved after the
  // initial capture and after every segment.
  void restore_reference();
  void save_reference(std::uint64_t segment_id, const Capture& capture, const WorldModel& world);

  dds::Health& health_;
  RecognizerParams params_;
  ModelLibrary models_;
  Workcell workcell_;
  std::unique_ptr<Fitter> fitter_;
  Recognizer recognizer_;
  dds::Writer<msg::WorldModel> writer_;
  dds::Reader<msg::RangeImage> reader_;
  // The initial capture with the a priori world (segment 0 stands for it), then per segment its
  // post capture with its post world (the pre world of the next segment).
  std::optional<State> initial_;
  std::map<std::uint64_t, Capture> post_captures_;
  std::map<std::uint64_t, WorldModel> post_worlds_;
  std::uint64_t sequence_number_ = 0;
  std::optional<StateFile> state_file_;
  // What was restored at start: captures of this segment and before were finished then.
  std::optional<Reference> restored_;
  // The segment of the reference saved last (nullopt: none yet).
  std::optional<std::uint64_t> saved_segment_;
};

}  // namespace apo::recognizer
