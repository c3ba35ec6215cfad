// Malformed bytes on the wire: the input is a sample's serialized payload (encapsulation header
// and CDR body, as Fast DDS hands it to the generated type), decoded into every message type in
// turn by its generated PubSubType. Whatever decodes goes where a reader sends it: the validator,
// and on success the conversions of the stages that take the topic, the JSON codec of
// `apo topic echo/pub`, a re-serialization, and for a plan the executor's pre-execution checks.
//
// Properties checked (a violation aborts, which the fuzzer reports as a crash):
//   - nothing crashes, leaks or trips ASan/UBSan, whatever the bytes;
//   - a valid sample survives serialize -> deserialize -> serialize byte for byte;
//   - a valid sample's JSON decodes again (from_json(to_json(m)) does not throw).

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <optional>
#include <span>
#include <vector>

#include <fastdds/rtps/common/SerializedPayload.h>

#include "apo/common/model_library.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/dds/conversions.hpp"
#include "apo/executor/params.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/types.hpp"
#include "apo/msg/validate.hpp"
#include "apo/relation_classifier/msg_conversions.hpp"
// Each stage's conversions.hpp, by its path under services/.
#include "executor/src/conversions.hpp"
#include "executor/src/plan_check.hpp"
#include "planner/src/conversions.hpp"
#include "recognizer/src/conversions.hpp"
#include "segmenter/src/conversions.hpp"
#include "sensor_sim/src/conversions.hpp"

namespace {

using namespace apo;

[[noreturn]] void fail(const char* what, const char* type) {
  std::fprintf(stderr, "fuzz_cdr: %s: %s\n", type, what);
  std::abort();
}

// One TopicDataType per message type, as a participant registers it once.
template <msg::Message T>
typename msg::MessageTraits<T>::PubSubType& type_support() {
  static typename msg::MessageTraits<T>::PubSubType type;
  return type;
}

// `bytes` must be exactly the payload (libFuzzer's buffer is: nothing past its end for ASan to
// miss); deserialize does not write to it.
template <msg::Message T>
std::optional<T> decode(std::span<const std::uint8_t> bytes) {
  auto& type = type_support<T>();
  eprosima::fastrtps::rtps::SerializedPayload_t payload;
  payload.data = const_cast<std::uint8_t*>(bytes.data());
  payload.length = static_cast<std::uint32_t>(bytes.size());
  payload.max_size = payload.length;
  T m;
  bool ok = false;
  try {
    ok = type.deserialize(&payload, &m);
  } catch (const std::exception&) {
    ok = false;  // fastcdr's exceptions are std::exceptions; PubSubType catches its own
  }
  payload.data = nullptr;  // borrowed
  if (!ok) {
    return std::nullopt;
  }
  return m;
}

template <msg::Message T>
std::vector<std::uint8_t> encode(const T& m) {
  auto& type = type_support<T>();
  T copy = m;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(type.getSerializedSizeProvider(&copy)());
  if (!type.serialize(&copy, &payload)) {
    fail("a valid sample does not serialize", msg::MessageTraits<T>::kName);
  }
  return {payload.data, payload.data + payload.length};
}

// What the executor checks a plan against: the shipped models and the paper's workcell.
struct Deploy {
  ModelLibrary models = ModelLibrary::load_directory(APO_SOURCE_DIR "/deploy/models");
  Workcell workcell = Workcell::load(APO_SOURCE_DIR "/deploy/workcells/paper.json", models);
  WorldModel pre_world = initial_world_model(workcell);
  executor::ExecutorParams params;
};

const Deploy& deploy() {
  static const Deploy d;
  return d;
}

// What the readers of each topic do with a valid sample, beyond validation.
void consume(const msg::Image& m) { (void)segmenter::frame_view(m); }
void consume(const msg::RangeImage& m) {
  (void)recognizer::from_msg(m);
  (void)sensor_sim::from_msg(m);
}
void consume(const msg::CaptureRequest&) {}
void consume(const msg::SegmentEvent& m) { (void)segmenter::from_msg(m); }
void consume(const msg::WorldModel& m) { (void)dds::from_msg(m); }
void consume(const msg::RelationTransition& m) {
  try {
    (void)relation_classifier::from_msg(m);
    (void)executor::observation_from_msg(m);
  } catch (const std::invalid_argument&) {
    // A face index beyond int: the documented rejection of from_msg.
  }
}
void consume(const msg::TaskPlan& m) {
  (void)planner::from_msg(m);
  const planner::TaskPlan plan = executor::plan_from_msg(m);
  const Deploy& d = deploy();
  (void)executor::prepare_plan(plan, d.pre_world, std::nullopt, d.models, d.workcell, d.params);
}
void consume(const msg::ExecutionResult&) {}
void consume(const msg::ServiceStatus&) {}

template <msg::Message T>
void run(std::span<const std::uint8_t> bytes) {
  const char* name = msg::MessageTraits<T>::kName;
  std::optional<T> m = decode<T>(bytes);
  if (!m) {
    return;
  }
  if (!msg::validate(*m).ok()) {
    return;  // dropped and counted by the reader
  }
  consume(*m);
  const std::vector<std::uint8_t> once = encode(*m);
  std::optional<T> again = decode<T>(once);
  if (!again) {
    fail("a valid sample's serialization does not decode", name);
  }
  if (encode(*again) != once) {
    fail("a valid sample does not survive serialize -> deserialize", name);
  }
  try {
    (void)msg::from_json<T>(msg::to_json(*m));
  } catch (const msg::JsonError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    fail("a valid sample's JSON does not decode", name);
  }
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  (void)deploy();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  run<msg::Image>(bytes);
  run<msg::RangeImage>(bytes);
  run<msg::CaptureRequest>(bytes);
  run<msg::SegmentEvent>(bytes);
  run<msg::WorldModel>(bytes);
  run<msg::RelationTransition>(bytes);
  run<msg::TaskPlan>(bytes);
  run<msg::ExecutionResult>(bytes);
  run<msg::ServiceStatus>(bytes);
  return 0;
}
