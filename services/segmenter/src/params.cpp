#include "apo/segmenter/params.hpp"

#include "apo/common/params.hpp"

namespace apo::segmenter {

SegmenterParams params_from_json(const nlohmann::json& json, const std::string& source) {
  SegmenterParams p;
  ParamReader r(json, source);
  ParamReader motion = r.object("motion");
  motion.read("downsample", p.motion.downsample);
  motion.read("pixel_threshold", p.motion.pixel_threshold);
  motion.read("compensate_gain", p.motion.compensate_gain);
  r.read("start_threshold", p.start_threshold);
  r.read("start_frames", p.start_frames);
  r.read("end_threshold", p.end_threshold);
  r.read("end_frames", p.end_frames);
  r.read("settle_time_s", p.settle_time_s);
  r.read("initial_settle_s", p.initial_settle_s);
  r.read("max_frame_gap", p.max_frame_gap);
  r.finish();
  if (const std::vector<std::string> problems = Segmenter::validate(p); !problems.empty()) {
    r.fail(problems.front());
  }
  return p;
}

}  // namespace apo::segmenter
