#include "recognizer_node.hpp"

#include <chrono>
#include <filesystem>
#include <iostream>
#include <sstream>
#include <utility>

#include "apo/dds/topics.hpp"
#include "apo/msg/validate.hpp"
#include "conversions.hpp"

namespace apo::recognizer {
namespace {

using Parsed = std::pair<RecognizerParams, std::unique_ptr<Fitter>>;

Parsed parse(const dds::ServiceContext& ctx, const FitterFactory& make_fitter) {
  const std::filesystem::path base = ctx.config_directory();
  ParamReader reader(ctx.config(), ctx.config_source());
  Parsed p;
  p.first = read_recognizer_params(reader, base);
  ParamReader fitter_params = reader.object("fitter");
  p.second = make_fitter(fitter_params);
  reader.finish();
  if (!p.second) {
    throw std::runtime_error("the fitter factory returned no fitter");
  }
  return p;
}

std::string describe(const Recognition& r, const ObjectInstance& o) {
  std::ostringstream s;
  s.precision(4);
  const Eigen::Vector3d p = o.X_WO.translation();
  const Eigen::Vector3d rpy = rpy_from_rotation(o.X_WO.linear());
  s << o.instance_id << " (" << o.model_id << ") at [" << p.x() << ", " << p.y() << ", " << p.z()
    << "] m, rpy [" << rpy.x() << ", " << rpy.y() << ", " << rpy.z() << "] rad; score "
    << r.fit.score << ", inlier ratio " << r.fit.inlier_ratio << ", rms " << r.fit.rms_m * 1e3
    << " mm";
  return s.str();
}

}  // namespace

RecognizerNode::RecognizerNode(dds::ServiceContext& ctx, const FitterFactory& make_fitter)
    : RecognizerNode(ctx, parse(ctx, make_fitter)) {}

RecognizerNode::RecognizerNode(dds::ServiceContext& ctx,
                               std::pair<RecognizerParams, std::unique_ptr<Fitter>> parsed)
    : RecognizerNode(ctx, std::move(parsed.first), std::move(parsed.second)) {}

RecognizerNode::RecognizerNode(dds::ServiceContext& ctx, RecognizerParams params,
                               std::unique_ptr<Fitter> fitter)
    : health_(ctx.health()),
      params_(std::move(params)),
      models_(ModelLibrary::load_directory(params_.model_directory)),
      workcell_(Workcell::load(params_.workcell_file, models_)),
      fitter_(std::move(fitter)),
      recognizer_(models_, workcell_, *fitter_, params_.config),
      writer_(ctx.participant(), dds::kWorldModel),
      reader_(ctx.participant(), dds::kCameraRange) {
  fitter_->prepare(models_);
  if (const auto directory = state_directory()) {
    state_file_.emplace(*directory / "recognizer.state");
    restore_reference();
  }
  ctx.loop().on(reader_, [this](msg::RangeImage& sample) { on_range(sample); });
}

void RecognizerNode::on_range(const msg::RangeImage& sample) {
  const std::uint64_t segment_id = sample.header().segment_id();
  const std::string what =
      (sample.purpose() == msg::CAPTURE_INITIAL ? "initial capture " : "post capture ") +
      std::to_string(sample.capture_id()) + " (segment " + std::to_string(segment_id) + ")";
  try {
    Capture capture{from_msg(sample), sample.capture_id(), sample.header().stamp_ns()};
    check_capture(capture.image, sample.purpose() == msg::CAPTURE_INITIAL ? "initial" : "post");
    const std::uint64_t segment = sample.purpose() == msg::CAPTURE_INITIAL ? 0 : segment_id;
    if (!needs_recognition(segment, restored_ ? &*restored_ : nullptr)) {
      std::cerr << "[info] recognizer: " << what
                << " skipped: recognized before the restart (its world models are published)\n";
      return;
    }
    if (sample.purpose() == msg::CAPTURE_INITIAL) {
      handle_initial(std::move(capture));
      return;
    }
    if (segment_id == 0) {
      throw InputError("a post-segment capture needs a segment id");
    }
    const auto known = post_captures_.find(segment_id);
    if (known != post_captures_.end() && known->second.capture_id == capture.capture_id) {
      return;  // a duplicate: its world models are published already
    }
    post_captures_[segment_id] = std::move(capture);
    // This segment, and the ones after it that were recognized from an older state.
    for (auto it = post_captures_.find(segment_id); it != post_captures_.end(); ++it) {
      if (!recognize(it->first)) {
        break;
      }
    }
    forget_old();
  } catch (const InputError& e) {
    const std::string error = "dropped " + what + ": " + e.what();
    std::cerr << "[warn] recognizer: " << error << '\n';
    health_.count_invalid(error);
  } catch (const std::exception& e) {
    const std::string error = "no world model for " + what + ": " + e.what();
    std::cerr << "[warn] recognizer: " << error << '\n';
    health_.record_error(error);
  }
}

void RecognizerNode::handle_initial(Capture capture) {
  WorldModel world = initial_world_model(workcell_, 1);
  for (const std::string& problem : recognizer_.check_initial(capture.image, world)) {
    std::cerr << "[warn] recognizer: " << problem << '\n';
    health_.record_error(problem);
  }
  const bool changed = !initial_ || initial_->capture.capture_id != capture.capture_id;
  if (!changed) {
    return;  // the same capture again (e.g. answered again by a restarted range finder)
  }
  initial_ = State{std::move(capture), world};
  publish(world, initial_->capture);
  if (!saved_segment_) {
    save_reference(0, initial_->capture, world);
  }
  std::cerr << "[info] recognizer: initial capture " << initial_->capture.capture_id
            << " confirms the a priori scene of workcell '" << workcell_.name << "'\n";
  if (changed) {
    // Segments that waited for it (or were recognized from nothing better).
    for (auto it = post_captures_.begin(); it != post_captures_.end(); ++it) {
      if (!recognize(it->first)) {
        break;
      }
    }
  }
}

bool RecognizerNode::recognize(std::uint64_t segment_id) {
  // The latest state before the segment: the post of the previous segment we have, else the
  // initial capture.
  const Capture* pre_capture = nullptr;
  const WorldModel* pre_world = nullptr;
  auto prev = post_captures_.lower_bound(segment_id);
  while (prev != post_captures_.begin()) {
    --prev;
    const auto w = post_worlds_.find(prev->first);
    if (w != post_worlds_.end()) {
      pre_capture = &prev->second;
      pre_world = &w->second;
      break;
    }
  }
  if (pre_capture == nullptr && initial_) {
    pre_capture = &initial_->capture;
    pre_world = &initial_->world;
  }
  if (pre_capture == nullptr) {
    std::cerr << "[info] recognizer: segment " << segment_id << " waits for the initial capture\n";
    return false;
  }
  WorldModel pre = *pre_world;
  pre.segment_id = segment_id;
  pre.phase = WorldPhase::kPre;
  pre.manipulated_instance_id.reset();
  const Capture& post_capture = post_captures_.at(segment_id);

  const auto start = std::chrono::steady_clock::now();
  const Recognition r =
      recognizer_.recognize(segment_id, pre_capture->image, post_capture.image, pre);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  publish(pre, *pre_capture);
  if (!r.post) {
    const std::string error = "segment " + std::to_string(segment_id) + ": " + r.error;
    std::cerr << "[warn] recognizer: " << error << '\n';
    health_.record_error(error);
    post_worlds_[segment_id] = pre;  // nothing known to have moved
    post_worlds_[segment_id].phase = WorldPhase::kPost;
    save_reference(segment_id, post_capture, post_worlds_[segment_id]);
    return true;
  }
  publish(*r.post, post_capture);
  post_worlds_[segment_id] = *r.post;
  save_reference(segment_id, post_capture, *r.post);
  std::cerr << "[info] recognizer: segment " << segment_id << ": "
            << describe(r, *r.post->manipulated()) << " (" << fitter_->name() << ", " << ms
            << " ms)\n";
  return true;
}

void RecognizerNode::publish(const WorldModel& world, const Capture& capture) {
  msg::WorldModel m = to_msg(world, capture.capture_id);
  m.header().stamp_ns(capture.stamp_ns != 0 ? capture.stamp_ns : dds::now_ns());
  m.header().sequence_number(++sequence_number_);
  if (const msg::Validation v = msg::validate(m); !v.ok()) {
    throw std::runtime_error("produced an invalid world model: " + v.error);
  }
  writer_.write(m);
}

void RecognizerNode::restore_reference() {
  const LoadedState loaded = state_file_->load();
  std::string error = loaded.error;
  if (loaded.data) {
    try {
      Reference r = reference_from_state(*loaded.data, models_);
      Capture capture{r.image, r.capture_id, r.stamp_ns};
      if (r.segment_id == 0) {
        initial_ = State{std::move(capture), r.world};
      } else {
        post_captures_[r.segment_id] = std::move(capture);
        post_worlds_[r.segment_id] = r.world;
      }
      saved_segment_ = r.segment_id;
      std::cerr << "[info] recognizer: reference restored from " << state_file_->path().string()
                << ": "
                << (r.segment_id == 0
                        ? std::string("the initial capture")
                        : "the post capture of segment " + std::to_string(r.segment_id))
                << " (capture " << r.capture_id << ")\n";
      restored_ = std::move(r);
      restored_->image.depth_m.clear();  // kept above; only its segment id is needed here
      return;
    } catch (const std::exception& e) {
      error = "state file " + state_file_->path().string() + " ignored: " + e.what();
    }
  }
  if (!error.empty()) {
    std::cerr << "[warn] recognizer: " << error << "; starting fresh\n";
    health_.record_error(error);
  }
}

void RecognizerNode::save_reference(std::uint64_t segment_id, const Capture& capture,
                                    const WorldModel& world) {
  if (!state_file_ || (saved_segment_ && *saved_segment_ > segment_id)) {
    return;  // a later segment's reference is saved already
  }
  try {
    const StateData state = reference_to_state(
        {segment_id, capture.capture_id, capture.stamp_ns, capture.image, world});
    state_file_->save(state.state, state.blob);
    saved_segment_ = segment_id;
  } catch (const std::exception& e) {
    std::cerr << "[warn] recognizer: " << e.what() << '\n';
    health_.record_error(e.what());
  }
}

void RecognizerNode::forget_old() {
  while (post_captures_.size() > static_cast<std::size_t>(params_.max_segments)) {
    post_worlds_.erase(post_captures_.begin()->first);
    post_captures_.erase(post_captures_.begin());
  }
}

}  // namespace apo::recognizer
