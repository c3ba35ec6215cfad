#pragma once

/// apo-segmenter's parameters (config/segmenter.json), parsed in one place.

#include <string>

#include <nlohmann/json.hpp>

#include "apo/segmenter/segmenter.hpp"

namespace apo::segmenter {

/// Parses a config document: "motion" {"downsample", "pixel_threshold", "compensate_gain"},
/// "start_threshold", "start_frames", "end_threshold", "end_frames", "settle_time_s",
/// "initial_settle_s", "max_frame_gap". Missing keys keep the defaults of SegmenterParams.
/// @throws ParamError naming `source` and the key for unknown keys, wrong types and values that
/// Segmenter::validate rejects.
SegmenterParams params_from_json(const nlohmann::json& json, const std::string& source);

}  // namespace apo::segmenter
