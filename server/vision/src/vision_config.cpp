// VisionConfig <-> JSON. Each params struct is described once, as (key, member) pairs; reading
// and writing both walk that list, so the file format and the structs cannot drift apart.
#include <algorithm>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "throng/vision/pipeline.hpp"

namespace throng::vision {

namespace {

using nlohmann::json;

template <class F>
void describe(CodebookParams& p, F&& f) {
  f("alpha", p.alpha);
  f("beta", p.beta);
  f("dark_margin", p.dark_margin);
  f("eps1", p.eps1);
  f("eps2", p.eps2);
  f("training_frames", p.training_frames);
  f("training_max_gap", p.training_max_gap);
  f("training_min_share", p.training_min_share);
  f("max_codewords", p.max_codewords);
  f("cache_codewords", p.cache_codewords);
  f("aux_codewords", p.aux_codewords);
  f("cache_add_frames", p.cache_add_frames);
  f("cache_drop_frames", p.cache_drop_frames);
  f("delete_frames", p.delete_frames);
  f("aux_period", p.aux_period);
  f("aux_max_gap", p.aux_max_gap);
  f("aux_min_hits", p.aux_min_hits);
  f("motion_threshold", p.motion_threshold);
  f("mean_max_weight", p.mean_max_weight);
  f("global_fraction", p.global_fraction);
  f("global_count_change", p.global_count_change);
  f("gain_cell", p.gain_cell);
  f("readapt_frames", p.readapt_frames);
  f("readapt_min_hits", p.readapt_min_hits);
  f("backend", p.backend);  // "cpu" | "gpu"
}

template <class F>
void describe(ShadowParams& p, F&& f) {
  f("enabled", p.enabled);
  f("min_ratio", p.min_ratio);
  f("max_ratio", p.max_ratio);
  f("max_chroma", p.max_chroma);
  f("min_texture_corr", p.min_texture_corr);
  f("flat_gradient", p.flat_gradient);
  f("window_px", p.window_px);
}

template <class F>
void describe(SizeModelParams& p, F&& f) {
  f("person_height_m", p.person_height_m);
  f("shoulder_width_m", p.shoulder_width_m);
  f("fov_deg", p.fov_deg);
  f("min_observations", p.min_observations);
  f("min_agreement", p.min_agreement);
  f("default_camera_height_m", p.default_camera_height_m);
  f("default_tilt_deg", p.default_tilt_deg);
  f("default_fov_deg", p.default_fov_deg);
}

template <class F>
void describe(TrackerParams& p, F&& f) {
  f("lk_window_px", p.lk_window_px);
  f("lk_pyramid_levels", p.lk_pyramid_levels);
  f("lk_iterations", p.lk_iterations);
  f("lk_epsilon", p.lk_epsilon);
  f("lk_fb_threshold_px", p.lk_fb_threshold_px);
  f("lk_max_error", p.lk_max_error);
  f("lk_min_eigen", p.lk_min_eigen);
  f("lk_velocity_gate_m_per_s", p.lk_velocity_gate_m_per_s);
  f("lk_flow_sigma_px", p.lk_flow_sigma_px);
  f("lk_velocity_min_sigma", p.lk_velocity_min_sigma);
  f("lk_velocity", p.lk_velocity);
  f("use_lk", p.use_lk);
  f("gate_m", p.gate_m);
  f("gate_growth_m_per_s", p.gate_growth_m_per_s);
  f("max_gate_m", p.max_gate_m);
  f("lk_gate_m", p.lk_gate_m);
  f("lk_capture_m", p.lk_capture_m);
  f("birth_separation_m", p.birth_separation_m);
  f("birth_min_score", p.birth_min_score);
  f("hits_to_confirm", p.hits_to_confirm);
  f("tentative_misses_to_delete", p.tentative_misses_to_delete);
  f("misses_to_lose", p.misses_to_lose);
  f("lost_timeout_s", p.lost_timeout_s);
  f("image_margin_px", p.image_margin_px);
  f("accel_noise", p.accel_noise);
  f("detection_sigma_m", p.detection_sigma_m);
  f("lk_sigma_m", p.lk_sigma_m);
  f("initial_speed_sigma", p.initial_speed_sigma);
  f("max_dt_s", p.max_dt_s);
  f("confidence_gain", p.confidence_gain);
  f("coast_lk_decay", p.coast_lk_decay);
  f("coast_decay", p.coast_decay);
  f("point_height_m", p.point_height_m);
  f("head_height_m", p.head_height_m);
  f("appearance_weight_m", p.appearance_weight_m);
  f("appearance_rate", p.appearance_rate);
}

template <class F>
void describe(BlobParams& p, F&& f) {
  f("open_radius", p.open_radius);
  f("close_radius", p.close_radius);
  f("footprint_width_m", p.footprint_width_m);
  f("footprint_depth_m", p.footprint_depth_m);
  f("body_height_m", p.body_height_m);
  f("shoulder_height_m", p.shoulder_height_m);
  f("lean", p.lean);
  f("point_height_m", p.point_height_m);
  f("head_radius_m", p.head_radius_m);
  f("feet_offset_m", p.feet_offset_m);
  f("end_percentile", p.end_percentile);
  f("radial_min_px", p.radial_min_px);
  f("border_px", p.border_px);
  f("head_weight", p.head_weight);
  f("min_area_ratio", p.min_area_ratio);
  f("split_ratio", p.split_ratio);
  f("max_split", p.max_split);
  f("min_area_px", p.min_area_px);
}

template <class F>
void describe(HeadDetectorParams& p, F&& f) {
  f("stride_px", p.stride_px);
  f("threshold_offset", p.threshold_offset);
  f("nms_m", p.nms_m);
  f("min_foreground", p.min_foreground);
  f("min_region_px", p.min_region_px);
  f("roi_margin", p.roi_margin);
  f("cap_by_area", p.cap_by_area);
  f("coarse_slack", p.coarse_slack);
  f("reject_headless", p.reject_headless);
  f("headless_min_margin", p.headless_min_margin);
  f("snap_m", p.snap_m);
  f("extra_per_region", p.extra_per_region);
}

template <class F>
void describe(HeadCnnParams& p, F&& f) {
  f("threshold", p.threshold);
  f("background_threshold", p.background_threshold);
  f("target_head_px", p.target_head_px);
  f("max_scale", p.max_scale);
  f("max_input_pixels", p.max_input_pixels);
  f("nms_fraction", p.nms_fraction);
  f("head_diameter_m", p.head_diameter_m);
  f("head_height_m", p.head_height_m);
}

// A section's "model": a non-empty file name.
std::optional<Error> read_model(const json& section, const std::string& pointer,
                                const std::string& origin, std::filesystem::path& out) {
  if (!section.contains("model")) return std::nullopt;
  if (!section["model"].is_string() || section["model"].get<std::string>().empty()) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: {}/model: must be a file name", origin, pointer)};
  }
  out = section["model"].get<std::string>();
  return std::nullopt;
}

template <class F>
void describe(VisionConfig& c, F&& f) {
  f("detector", c.detector);
  f("threads", c.threads);
  f("protect_tracks", c.protect_tracks);
  f("protect_margin_px", c.protect_margin_px);
  f("protect_min_travel_m", c.protect_min_travel_m);
}

// Reads one value of the member's type; numbers of the wrong kind (a float for an int) and
// other types are errors.
template <class T>
bool read_value(const json& v, T& out) {
  if constexpr (std::is_same_v<T, CodebookBackend>) {
    if (!v.is_string()) return false;
    const auto parsed = parse_codebook_backend(v.get<std::string>());
    if (!parsed) return false;
    out = *parsed;
  } else if constexpr (std::is_same_v<T, std::string>) {
    if (!v.is_string()) return false;
    out = v.get<std::string>();
  } else if constexpr (std::is_same_v<T, bool>) {
    if (!v.is_boolean()) return false;
    out = v.get<bool>();
  } else if constexpr (std::is_integral_v<T>) {
    if (!v.is_number_integer()) return false;
    if (v.is_number_unsigned() &&
        v.get<uint64_t>() > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()))
      return false;
    const auto x = v.get<int64_t>();
    if (x < std::numeric_limits<T>::min() || x > std::numeric_limits<T>::max()) return false;
    out = static_cast<T>(x);
  } else {
    if (!v.is_number()) return false;
    out = static_cast<T>(v.get<double>());
  }
  return true;
}

template <class P>
std::optional<Error> read_section(const json& obj, P& params, const std::string& pointer,
                                  const std::string& origin,
                                  const std::vector<std::string>& sections = {}) {
  if (!obj.is_object()) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: {} must be an object", origin, pointer.empty() ? "/" : pointer)};
  }
  for (const auto& [key, value] : obj.items()) {
    if (std::find(sections.begin(), sections.end(), key) != sections.end()) continue;
    bool known = false;
    bool ok = true;
    describe(params, [&](const char* name, auto& member) {
      if (key != name) return;
      known = true;
      ok = read_value(value, member);
    });
    if (!known) {
      return Error{ErrorCode::BadInput,
                   fmt::format("{}: {}/{}: unknown key", origin, pointer, key)};
    }
    if (!ok) {
      return Error{ErrorCode::BadInput, fmt::format("{}: {}/{}: wrong type or out of range ({})",
                                                    origin, pointer, key, value.dump())};
    }
  }
  return std::nullopt;
}

template <class P>
json write_section(const P& params) {
  json out = json::object();
  P copy = params;
  describe(copy, [&](const char* name, auto& member) {
    if constexpr (std::is_same_v<std::decay_t<decltype(member)>, CodebookBackend>)
      out[name] = to_string(member);
    else
      out[name] = member;
  });
  return out;
}

}  // namespace

Result<VisionConfig> parse_vision_config(const std::string& json_text, const std::string& origin) {
  json doc;
  try {
    doc = json::parse(json_text);
  } catch (const json::parse_error& e) {
    return Error{ErrorCode::BadInput, fmt::format("{}: not JSON: {}", origin, e.what())};
  }
  VisionConfig config;
  const std::vector<std::string> sections{"codebook", "shadows", "size_model", "blobs",
                                          "tracker",  "heads",   "cnn",        "description"};
  if (auto err = read_section(doc, config, "", origin, sections)) return *err;
  if (doc.contains("description") && !doc["description"].is_string()) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /description must be a string", origin)};
  }
  if (doc.contains("codebook")) {
    if (auto err = read_section(doc["codebook"], config.codebook, "/codebook", origin)) return *err;
  }
  if (doc.contains("shadows")) {
    if (auto err = read_section(doc["shadows"], config.shadows, "/shadows", origin)) return *err;
  }
  if (doc.contains("size_model")) {
    if (auto err = read_section(doc["size_model"], config.size_model, "/size_model", origin))
      return *err;
  }
  if (doc.contains("blobs")) {
    if (auto err = read_section(doc["blobs"], config.blobs, "/blobs", origin)) return *err;
  }
  if (doc.contains("tracker")) {
    if (auto err = read_section(doc["tracker"], config.tracker, "/tracker", origin)) return *err;
  }
  if (doc.contains("heads")) {
    const json& heads = doc["heads"];
    if (auto err = read_section(heads, config.heads, "/heads", origin, {"model"})) return *err;
    if (auto err = read_model(heads, "/heads", origin, config.head_model)) return *err;
  }
  if (doc.contains("cnn")) {
    const json& cnn = doc["cnn"];
    if (auto err = read_section(cnn, config.cnn, "/cnn", origin, {"model"})) return *err;
    if (auto err = read_model(cnn, "/cnn", origin, config.cnn_model)) return *err;
  }
  if (config.detector != "slbp" && config.detector != "cnn" && config.detector != "blobs") {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: /detector: \"{}\" is not \"slbp\", \"cnn\" or \"blobs\"", origin,
                             config.detector)};
  }
  if (Status ok = validate_head_cnn_params(config.cnn); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /cnn: {}", origin, ok.error().message)};
  }
  if (Status ok = validate_head_params(config.heads); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /heads: {}", origin, ok.error().message)};
  }
  if (Status ok = CodebookModel::validate(config.codebook, cv::Size(640, 480)); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /codebook: {}", origin, ok.error().message)};
  }
  if (Status ok = validate_shadow_params(config.shadows); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /shadows: {}", origin, ok.error().message)};
  }
  if (Status ok = validate_size_model_params(config.size_model); !ok) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: /size_model: {}", origin, ok.error().message)};
  }
  if (Status ok = validate_blob_params(config.blobs); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /blobs: {}", origin, ok.error().message)};
  }
  if (Status ok = Tracker::validate(config.tracker); !ok) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /tracker: {}", origin, ok.error().message)};
  }
  if (config.protect_margin_px < 0 || config.protect_margin_px > 200) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: /protect_margin_px: must be in [0, 200]", origin)};
  }
  if (config.threads < 1 || config.threads > 64) {
    return Error{ErrorCode::BadInput, fmt::format("{}: /threads: must be in [1, 64]", origin)};
  }
  if (!(config.protect_min_travel_m >= 0 && config.protect_min_travel_m <= 100)) {
    return Error{ErrorCode::BadInput,
                 fmt::format("{}: /protect_min_travel_m: must be in [0, 100]", origin)};
  }
  return config;
}

Result<VisionConfig> load_vision_config(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) return Error{ErrorCode::NotFound, fmt::format("{}: cannot open", file.string())};
  std::stringstream text;
  text << in.rdbuf();
  auto config = parse_vision_config(text.str(), file.string());
  // A model named in a config file is found next to it, wherever the program runs from.
  if (config && !config->head_model.empty() && config->head_model.is_relative())
    config->head_model = file.parent_path() / config->head_model;
  if (config && !config->cnn_model.empty() && config->cnn_model.is_relative())
    config->cnn_model = file.parent_path() / config->cnn_model;
  return config;
}

std::string vision_config_json(const VisionConfig& config) {
  json out = write_section(config);
  out["codebook"] = write_section(config.codebook);
  out["shadows"] = write_section(config.shadows);
  out["size_model"] = write_section(config.size_model);
  out["blobs"] = write_section(config.blobs);
  out["tracker"] = write_section(config.tracker);
  out["heads"] = write_section(config.heads);
  out["heads"]["model"] =
      (config.head_model.empty() ? default_head_model_path() : config.head_model).string();
  out["cnn"] = write_section(config.cnn);
  out["cnn"]["model"] =
      (config.cnn_model.empty() ? default_head_cnn_path() : config.cnn_model).string();
  return out.dump(2);
}

}  // namespace throng::vision
