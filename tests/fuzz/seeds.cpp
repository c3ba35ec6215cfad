// fuzz_seeds OUT_DIR: writes the seed corpora of the fuzz targets into OUT_DIR/{cdr,json,mcap}
// (tests/fuzz/seeds runs it into tests/fuzz/corpus). Everything comes from real samples, shrunk
// so a corpus stays a few KB:
//   cdr   the serialized payload of each message sample (idl/include/apo/msg/testing), images
//         cut to a few pixels;
//   json  the shipped models, workcells, scenarios, launch files and service configs (compact),
//         the paper's initial world model, and the JSON of each message sample, each prefixed
//         with its loader's selector byte (fuzz_json.cpp);
//   mcap  small recordings of the smaller samples as `apo bag record` writes them (zstd, lz4, none),
//         and one cut off in its last chunk as a crash leaves it.

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "apo/common/model_library.hpp"
#include "apo/common/params.hpp"
#include "apo/common/workcell.hpp"
#include "apo/common/world_model.hpp"
#include "apo/msg/json.hpp"
#include "apo/msg/testing/samples.hpp"
#include "apo/recorder/writer.hpp"
#include "recorder/src/conversions.hpp"

namespace {

using namespace apo;
namespace fs = std::filesystem;

const fs::path kSource = APO_SOURCE_DIR;

void write(const fs::path& file, const std::string& bytes) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << bytes;
  if (!out) {
    throw std::runtime_error("cannot write " + file.string());
  }
}

std::string as_string(const std::vector<std::uint8_t>& v) { return {v.begin(), v.end()}; }

// The samples, images shrunk to a few pixels.
template <msg::Message T>
T small_sample() {
  T m = msg::testing::sample<T>();
  if constexpr (std::is_same_v<T, msg::Image>) {
    m.width(4);
    m.height(3);
    m.step(4);
    m.data().resize(12);
  } else if constexpr (std::is_same_v<T, msg::RangeImage>) {
    m.intrinsics().width(3);
    m.intrinsics().height(2);
    m.depth_m().resize(6);
    m.depth_m()[1] = std::nanf("");
  }
  return m;
}

template <class F>
void for_each_type(F&& f) {
  f(small_sample<msg::Image>(), "image");
  f(small_sample<msg::RangeImage>(), "range_image");
  f(small_sample<msg::CaptureRequest>(), "capture_request");
  f(small_sample<msg::SegmentEvent>(), "segment_event");
  f(small_sample<msg::WorldModel>(), "world_model");
  f(small_sample<msg::RelationTransition>(), "relation_transition");
  f(small_sample<msg::TaskPlan>(), "task_plan");
  f(small_sample<msg::ExecutionResult>(), "execution_result");
  f(small_sample<msg::ServiceStatus>(), "service_status");
}

void cdr(const fs::path& dir) {
  for_each_type([&](const auto& m, const char* name) {
    write(dir / name, as_string(recorder::to_cdr(m)));
  });
}

void json_doc(const fs::path& dir, const std::string& name, unsigned selector,
              const nlohmann::json& j) {
  write(dir / name, std::string(1, static_cast<char>(selector)) + j.dump());
}

void json(const fs::path& dir) {
  const fs::path deploy = kSource / "deploy";
  const auto file = [&](const std::string& name, unsigned selector, const fs::path& path) {
    json_doc(dir, name, selector, load_json_file(path));
  };
  file("model_work_table", 0, deploy / "models/work_table.json");
  file("workcell_paper", 1, deploy / "workcells/paper.json");
  file("scenario_corner", 2, deploy / "scenarios/corner.json");
  file("launch_pipeline", 3, deploy / "launch/pipeline.json");
  file("launch_discovery", 3, deploy / "launch/discovery.json");
  const fs::path services = kSource / "services";
  file("config_segmenter", 4, services / "segmenter/config/segmenter.json");
  file("config_planner", 5, services / "planner/config/planner.json");
  file("config_executor", 6, services / "executor/config/executor.json");
  file("config_relation_classifier", 7,
       services / "relation_classifier/config/relation_classifier.json");
  file("config_sensor_sim", 8, services / "sensor_sim/config/sensor_sim.json");
  file("config_recorder", 9, services / "recorder/config/recorder.json");
  file("config_recognizer", 10, services / "recognizer/config/recognizer_pcl.json");
  const ModelLibrary models = ModelLibrary::load_directory(deploy / "models");
  const Workcell workcell = Workcell::load(deploy / "workcells/paper.json", models);
  json_doc(dir, "world_model", 11, world_model_to_json(initial_world_model(workcell)));
  // The codec is one template over the fields: the small messages cover it.
  unsigned selector = 12;
  for_each_type([&](const auto& m, const char* name) {
    const std::string doc = msg::to_json(m).dump();
    if (doc.size() < 500) {
      json_doc(dir, std::string("msg_") + name, selector, msg::to_json(m));
    }
    ++selector;
  });
}

// A recording of every sample on its topic, as the recorder writes it.
void record(const fs::path& file, recorder::Compression compression, int rounds) {
  recorder::WriterOptions options;
  options.compression = compression;
  options.chunk_size = 256;
  options.profile = "apo";
  recorder::McapWriter writer(file, options);
  std::map<std::string, std::uint16_t> channels;
  std::uint64_t t = 1'700'000'000'000'000'000ULL;
  std::uint32_t sequence = 0;
  for (int round = 0; round < rounds; ++round) {
    for_each_type([&](const auto& m, const char*) {
      using T = std::decay_t<decltype(m)>;
      if (recorder::to_cdr(m).size() > 128) {
        return;  // the small types make the point; the large ones only make the seed large
      }
      const std::string type = msg::MessageTraits<T>::kName;
      for (const recorder::TopicSpec& topic : recorder::pipeline_topics()) {
        if (topic.type_name != type) {
          continue;
        }
        auto [it, added] = channels.try_emplace(topic.name, 0);
        if (added) {
          // The real schema is the IDL text (KBs); a stub keeps the seed small.
          const std::uint16_t schema = writer.add_schema(type, "omgidl", "struct X {};");
          it->second = writer.add_channel(schema, topic.name, "cdr",
                                          recorder::channel_metadata(topic));
        }
        t += 1'000'000;
        writer.write({.channel_id = it->second, .sequence = ++sequence, .log_time = t,
                      .publish_time = t},
                     recorder::to_cdr(m));
      }
    });
  }
  writer.write_metadata({.name = "apo", .metadata = {{"scenario", "paper"}}});
  writer.close();
}

void mcap(const fs::path& dir) {
  record(dir / "zstd.mcap", recorder::Compression::kZstd, 2);
  record(dir / "lz4.mcap", recorder::Compression::kLz4, 1);
  record(dir / "none.mcap", recorder::Compression::kNone, 1);
  // Cut inside its last chunk, as a crash leaves a file: no Data End, no summary, no footer.
  const fs::path cut = dir / "cut.mcap";
  record(cut, recorder::Compression::kNone, 1);
  fs::resize_file(cut, fs::file_size(cut) * 2 / 3);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: fuzz_seeds OUT_DIR\n";
    return 2;
  }
  try {
    const fs::path out = argv[1];
    for (const char* t : {"cdr", "json", "mcap"}) {
      fs::create_directories(out / t);
    }
    cdr(out / "cdr");
    json(out / "json");
    mcap(out / "mcap");
  } catch (const std::exception& e) {
    std::cerr << "fuzz_seeds: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
