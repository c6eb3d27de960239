// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/daemon/DaemonConfig.hpp"

#include "parachute/camera/CameraUri.hpp"

#include <toml++/toml.h>

#include <charconv>
#include <cmath>
#include <functional>
#include <map>
#include <sstream>

namespace parachute::daemon {

namespace {

using pipeline::Polarity;

std::string formatDouble(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, res.ptr);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

std::string quote(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", c);
          out += esc;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string typeName(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a float";
    case toml::node_type::boolean: return "a bool";
    case toml::node_type::table: return "a table";
    case toml::node_type::array: return "an array";
    default: return "a date/time";
  }
}

[[noreturn]] void wrongType(const std::string& where, const std::string& key, const char* expected,
                            const toml::node& n) {
  throw ConfigError(where + ": " + key + " must be " + expected + ", got " + typeName(n));
}

double readDouble(const toml::node& n, const std::string& key, const std::string& where) {
  if (const auto* f = n.as_floating_point()) return f->get();
  if (const auto* i = n.as_integer()) return static_cast<double>(i->get());
  wrongType(where, key, "a number", n);
}
int readInt(const toml::node& n, const std::string& key, const std::string& where) {
  const auto* i = n.as_integer();
  if (!i) wrongType(where, key, "an integer", n);
  const std::int64_t v = i->get();
  if (v < INT32_MIN || v > INT32_MAX)
    throw ConfigError(where + ": " + key + " = " + std::to_string(v) + ": does not fit a 32-bit integer");
  return static_cast<int>(v);
}
bool readBool(const toml::node& n, const std::string& key, const std::string& where) {
  const auto* b = n.as_boolean();
  if (!b) wrongType(where, key, "true or false", n);
  return b->get();
}
std::string readString(const toml::node& n, const std::string& key, const std::string& where) {
  const auto* s = n.as_string();
  if (!s) wrongType(where, key, "a string", n);
  return s->get();
}

struct Entry {
  ConfigKey info;
  bool is_string = false;
  std::function<void(DaemonConfig&, const toml::node&, const std::string&)> set;
  std::function<std::optional<std::string>(const DaemonConfig&)> get;  // TOML literal; nullopt = unset
};

Entry entryOf(ConfigKey info, bool is_string) {
  Entry e;
  e.info = std::move(info);
  e.is_string = is_string;
  return e;
}

// Accessors take a mutable config; get() uses them on a const_cast copy-free reference, which
// is safe because get() only reads.
template <class F>
DaemonConfig& mut(const DaemonConfig& c) {
  return const_cast<DaemonConfig&>(c);
}

template <class F>
Entry dbl(std::string name, std::string unit, std::string doc, F ref) {
  Entry e = entryOf({name, "float", std::move(unit), "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readDouble(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> { return formatDouble(ref(mut<F>(c))); };
  return e;
}
template <class F>
Entry optDbl(std::string name, std::string unit, std::string doc, F ref) {
  Entry e = entryOf({name, "float", std::move(unit), "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readDouble(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> {
    const auto& v = ref(mut<F>(c));
    if (!v) return std::nullopt;
    return formatDouble(*v);
  };
  return e;
}
template <class F>
Entry integer(std::string name, std::string unit, std::string doc, F ref) {
  Entry e = entryOf({name, "integer", std::move(unit), "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readInt(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> { return std::to_string(ref(mut<F>(c))); };
  return e;
}
template <class F>
Entry optInt(std::string name, std::string unit, std::string doc, F ref) {
  Entry e = entryOf({name, "integer", std::move(unit), "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readInt(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> {
    const auto& v = ref(mut<F>(c));
    if (!v) return std::nullopt;
    return std::to_string(*v);
  };
  return e;
}
template <class F>
Entry boolean(std::string name, std::string doc, F ref) {
  Entry e = entryOf({name, "bool", "", "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readBool(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> { return ref(mut<F>(c)) ? "true" : "false"; };
  return e;
}
template <class F>
Entry optBool(std::string name, std::string doc, F ref) {
  Entry e = entryOf({name, "bool", "", "", std::move(doc)}, false);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readBool(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> {
    const auto& v = ref(mut<F>(c));
    if (!v) return std::nullopt;
    return std::string(*v ? "true" : "false");
  };
  return e;
}
template <class F>
Entry str(std::string name, std::string doc, F ref) {
  Entry e = entryOf({name, "string", "", "", std::move(doc)}, true);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readString(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> { return quote(ref(mut<F>(c))); };
  return e;
}
template <class F>
Entry optStr(std::string name, std::string doc, F ref) {
  Entry e = entryOf({name, "string", "", "", std::move(doc)}, true);
  e.set = [ref, name](DaemonConfig& c, const toml::node& n, const std::string& w) { ref(c) = readString(n, name, w); };
  e.get = [ref](const DaemonConfig& c) -> std::optional<std::string> {
    const auto& v = ref(mut<F>(c));
    if (!v) return std::nullopt;
    return quote(*v);
  };
  return e;
}

#define REF(expr) [](DaemonConfig& c) -> auto& { return c.expr; }

std::vector<Entry> buildEntries() {
  std::vector<Entry> v;
  // [camera]
  v.push_back(str("camera.uri", "camera to open: synthetic:?..., tiff:FILE, avi:FILE, genicam:NAME", REF(camera.uri)));
  v.push_back(optDbl("camera.exposure_us", "us", "exposure time; unset = the camera's", REF(camera.exposure_us)));
  v.push_back(optDbl("camera.frame_rate_hz", "Hz", "internal trigger rate (replay: pacing rate); unset = the camera's", REF(camera.frame_rate_hz)));
  v.push_back(optStr("camera.pixel_format", "mono8, mono12 or mono16; unset = the camera's", REF(camera.pixel_format)));
  v.push_back(optStr("camera.trigger", "internal, external_line or software; unset = the camera's", REF(camera.trigger)));
  v.push_back(optInt("camera.trigger_line", "", "input line for trigger = external_line", REF(camera.trigger_line)));
  v.push_back(optInt("camera.roi_x", "px", "ROI left edge on the sensor", REF(camera.roi_x)));
  v.push_back(optInt("camera.roi_y", "px", "ROI top edge on the sensor", REF(camera.roi_y)));
  v.push_back(optInt("camera.roi_width", "px", "ROI width; 0 = full sensor", REF(camera.roi_width)));
  v.push_back(optInt("camera.roi_height", "px", "ROI height; 0 = full sensor", REF(camera.roi_height)));
  v.push_back(optBool("camera.strobe_enabled", "LED strobe output synchronised with exposure", REF(camera.strobe_enabled)));
  v.push_back(optInt("camera.strobe_line", "", "strobe output line", REF(camera.strobe_line)));
  v.push_back(optDbl("camera.strobe_delay_us", "us", "strobe delay after exposure start", REF(camera.strobe_delay_us)));
  v.push_back(optDbl("camera.strobe_duration_us", "us", "strobe pulse length", REF(camera.strobe_duration_us)));
  v.push_back(optBool("camera.strobe_active_high", "strobe polarity", REF(camera.strobe_active_high)));
  // [surface]
  v.push_back(str("surface.path", "calibration surface: \"default\" (shipped), \"analytic:\" (demo function) or a file", REF(surface.path)));
  // [geometry]
  v.push_back(dbl("geometry.pixel_size_um", "um", "object-side pixel size (> 0)", REF(pipeline.geometry.pixel_size_um)));
  v.push_back(dbl("geometry.channel_size_um", "um", "H, width and height of the square channel (> 0)", REF(pipeline.geometry.channel_size_um)));
  v.push_back(optDbl("geometry.entrance_x_px", "px", "channel entrance in frame pixels; unset = detected", REF(pipeline.geometry.entrance_x_px)));
  v.push_back(optDbl("geometry.axis_y_px", "px", "channel axis; unset = detected", REF(pipeline.geometry.axis_y_px)));
  v.push_back(optDbl("geometry.wall_top_y_px", "px", "wall at smaller y; unset = detected", REF(pipeline.geometry.wall_top_y_px)));
  v.push_back(optDbl("geometry.wall_bottom_y_px", "px", "wall at larger y; unset = detected", REF(pipeline.geometry.wall_bottom_y_px)));
  v.push_back(dbl("geometry.wall_distance_tolerance", "", "warn when the wall distance differs from H / pixel size by more than this fraction, in (0, 1)", REF(pipeline.geometry.wall_distance_tolerance)));
  // [background]
  v.push_back(integer("background.history_frames", "frames", "samples in the moving median, odd, in [3, 63]", REF(pipeline.background.history_frames)));
  v.push_back(integer("background.sample_interval_frames", "frames", "one background sample every this many frames (>= 1)", REF(pipeline.background.sample_interval_frames)));
  v.push_back(integer("background.min_samples", "frames", "samples needed before segmentation starts, in [1, history_frames]", REF(pipeline.background.min_samples)));
  // [segmentation]
  v.push_back(dbl("segmentation.threshold_sigma", "", "threshold in units of the robust noise sigma (> 0)", REF(pipeline.segmentation.threshold_sigma)));
  v.push_back(dbl("segmentation.threshold_min_grey", "grey levels", "lower bound of the threshold (>= 0)", REF(pipeline.segmentation.threshold_min_grey)));
  {
    Entry e = entryOf({"segmentation.polarity", "string", "", "", "object pixels: dark, bright or both (|frame - background|)"}, true);
    e.set = [](DaemonConfig& c, const toml::node& n, const std::string& w) {
      const std::string text = readString(n, "segmentation.polarity", w);
      try {
        c.pipeline.segmentation.polarity = pipeline::parsePolarity(text.c_str());
      } catch (const std::invalid_argument&) {
        throw ConfigError(w + ": segmentation.polarity = \"" + text + "\": must be dark, bright or both");
      }
    };
    e.get = [](const DaemonConfig& c) -> std::optional<std::string> {
      return quote(pipeline::toString(c.pipeline.segmentation.polarity));
    };
    v.push_back(std::move(e));
  }
  v.push_back(dbl("segmentation.min_area_um2", "um^2", "smaller objects are rejected as debris (>= 0)", REF(pipeline.segmentation.min_area_um2)));
  v.push_back(dbl("segmentation.max_area_um2", "um^2", "larger objects are rejected as doublets/clumps (> min_area_um2)", REF(pipeline.segmentation.max_area_um2)));
  v.push_back(integer("segmentation.opening_radius_px", "px", "morphological opening radius, 0 = off, <= 3", REF(pipeline.segmentation.opening_radius_px)));
  v.push_back(boolean("segmentation.fill_holes", "fill background enclosed by an object", REF(pipeline.segmentation.fill_holes)));
  v.push_back(integer("segmentation.band_margin_px", "px", "search rows between the walls widened by this; < 0 = whole frame", REF(pipeline.segmentation.band_margin_px)));
  v.push_back(integer("segmentation.max_objects", "", "objects per frame, in [1, 1024]", REF(pipeline.segmentation.max_objects)));
  // [tracking]
  v.push_back(dbl("tracking.position_sd_um", "um", "centroid measurement noise (> 0)", REF(pipeline.tracking.position_sd_um)));
  v.push_back(dbl("tracking.velocity_prior_mm_s", "mm/s", "assumed speed of a newly seen cell (>= 0)", REF(pipeline.tracking.velocity_prior_mm_s)));
  v.push_back(dbl("tracking.velocity_prior_sd_mm_s", "mm/s", "uncertainty of that speed (> 0)", REF(pipeline.tracking.velocity_prior_sd_mm_s)));
  v.push_back(dbl("tracking.velocity_sd_mm_s", "mm/s", "frame-to-frame speed change of a tracked cell (> 0)", REF(pipeline.tracking.velocity_sd_mm_s)));
  v.push_back(dbl("tracking.lateral_sd_um", "um", "allowed lateral motion per frame (> 0)", REF(pipeline.tracking.lateral_sd_um)));
  v.push_back(dbl("tracking.gate_chi2", "", "largest chi^2 of an accepted link, 2 dof (> 0)", REF(pipeline.tracking.gate_chi2)));
  v.push_back(integer("tracking.max_missed_frames", "frames", "a track ends after more missed frames (>= 0)", REF(pipeline.tracking.max_missed_frames)));
  v.push_back(integer("tracking.max_tracks", "", "simultaneously open tracks, in [1, 1024]", REF(pipeline.tracking.max_tracks)));
  v.push_back(integer("tracking.trajectory_capacity", "points", "trajectory points kept per track (>= 16)", REF(pipeline.tracking.trajectory_capacity)));
  // [measurement]
  v.push_back(dbl("measurement.steady_x_um", "um", "x_ss: frames with x >= x_ss past the entrance count (>= 0, inside the ROI)", REF(pipeline.measurement.steady_x_um)));
  v.push_back(integer("measurement.min_frames", "frames", "fewer steady frames flag the cell too-few-frames (>= 2)", REF(pipeline.measurement.min_frames)));
  v.push_back(dbl("measurement.max_ta_sd", "", "frame-to-frame Ta SD above this flags unsteady (> 0)", REF(pipeline.measurement.max_ta_sd)));
  v.push_back(dbl("measurement.max_ta_drift", "", "Ta change across the steady region above this flags unsteady (> 0)", REF(pipeline.measurement.max_ta_drift)));
  v.push_back(dbl("measurement.max_lateral_offset_um", "um", "mean |y - axis| above this flags off-centre (> 0)", REF(pipeline.measurement.max_lateral_offset_um)));
  v.push_back(dbl("measurement.viscosity_mPa_s", "mPa s", "eta of the suspending medium (> 0); PBS at room temperature ~1", REF(pipeline.measurement.viscosity_mPa_s)));
  v.push_back(boolean("measurement.publish_trajectory", "publish each measured cell's trajectory points", REF(pipeline.measurement.publish_trajectory)));
  v.push_back(boolean("measurement.shape_correction", "correct Ta, eps and area for the pixel grid and optics (0.325 um/px model; docs/accuracy.md)", REF(pipeline.measurement.shape_correction)));
  v.push_back(str("measurement.shape_correction_file", "with shape_correction: \"\" = the model that comes with the surface file (SURFACE.shape-correction.json beside it) if there is one, else the built-in model; \"builtin\"; or a model file from parachute-bench-accuracy --fit-correction", REF(pipeline.measurement.shape_correction_file)));
  // [ring]
  v.push_back(integer("ring.slot_count", "frames", "preallocated frame slots, in [2, 65536]; 0 = automatic: 128 for replay (fewer for frames over 2 MB: 256 MB of slots, at least 8), 200 ms of frames for a live camera (at least 64, at most 1 GiB)", REF(pipeline.ring.slot_count)));
  v.push_back(integer("ring.max_frame_width_px", "px", "slot capacity; 0 = the camera's frame size", REF(pipeline.ring.max_frame_width_px)));
  v.push_back(integer("ring.max_frame_height_px", "px", "slot capacity; 0 = the camera's frame size", REF(pipeline.ring.max_frame_height_px)));
  // [output]
  v.push_back(str("output.hdf5", "results file (HDF5, SWMR); \"\" = none", REF(output.hdf5)));
  v.push_back(integer("output.flush_interval_ms", "ms", "rows are appended and the file flushed this often, in [10, 60000]", REF(output.flush_interval_ms)));
  v.push_back(boolean("output.trajectory", "write the per-frame /trajectory table", REF(output.trajectory)));
  v.push_back(boolean("output.overwrite", "replace an existing results file (false: refuse)", REF(output.overwrite)));
  // [lcm]
  v.push_back(boolean("lcm.enabled", "publish results over LCM", REF(lcm.enabled)));
  v.push_back(str("lcm.url", "LCM provider URL", REF(lcm.url)));
  v.push_back(str("lcm.cells_channel", "channel of parachute.cell_batch_t", REF(lcm.cells_channel)));
  v.push_back(str("lcm.summary_channel", "channel of parachute.population_summary_t", REF(lcm.summary_channel)));
  v.push_back(str("lcm.status_channel", "channel of parachute.daemon_status_t", REF(lcm.status_channel)));
  v.push_back(integer("lcm.batch_max_cells", "cells", "a cell batch is sent when it holds this many, in [1, 4096]", REF(lcm.batch_max_cells)));
  v.push_back(integer("lcm.batch_flush_ms", "ms", "... or when its oldest cell waited this long, in [1, 10000]", REF(lcm.batch_flush_ms)));
  // [console]
  v.push_back(boolean("console.print_cells", "one line per cell result", REF(console.print_cells)));
  v.push_back(boolean("console.progress", "a progress line about once a second", REF(console.progress)));
  v.push_back(boolean("console.summary", "the final summary with a histogram", REF(console.summary)));
  // [sinks]
  v.push_back(integer("sinks.queue_capacity", "events", "per-sink queue; a full queue drops (and counts) events, in [16, 67108864]", REF(sinks.queue_capacity)));
  v.push_back(integer("sinks.trajectory_queue_capacity", "points", "trajectory-point queue of the HDF5 sink (80 bytes a point, kept apart so its overflow never costs a cell result), in [16, 67108864]", REF(sinks.trajectory_queue_capacity)));
  v.push_back(integer("sinks.summary_interval_ms", "ms", "population summary period, in [10, 60000]", REF(sinks.summary_interval_ms)));
  v.push_back(dbl("sinks.hist_min_uN_m", "uN/m", "lower edge of the log-spaced mu_s histogram (> 0)", REF(sinks.hist_min_uN_m)));
  v.push_back(dbl("sinks.hist_max_uN_m", "uN/m", "upper edge (> hist_min_uN_m)", REF(sinks.hist_max_uN_m)));
  v.push_back(integer("sinks.hist_bins", "", "histogram bins, in [1, 10000]", REF(sinks.hist_bins)));
  // [run]
  v.push_back(dbl("run.duration_s", "s", "stop after this long; 0 = at the camera's end of stream or a signal (>= 0)", REF(run.duration_s)));
  v.push_back(dbl("run.status_interval_s", "s", "status messages this often (> 0)", REF(pipeline.status_interval_s)));
  v.push_back(integer("run.realtime_priority", "", "live camera: SCHED_FIFO priority of the analysis thread (acquisition one above), in [0, 98], 0 = normal scheduling; refused without CAP_SYS_NICE (a warning)", REF(pipeline.realtime_priority)));
  v.push_back(integer("run.analysis_threads", "", "threads analysing frames, 0 (automatic: 2 when replaying a recording on two or more CPUs, 1 with a live camera), 1 or 2 (shared as run.analysis_split says; the same results bit for bit); 1 costs less CPU and latency per live frame", REF(pipeline.analysis_threads)));
  {
    Entry e = entryOf({"run.analysis_split", "string", "", "", "with two analysis threads: frames (each thread segments every other block of up to 32 frames, the two sharing one background; the fastest for replay, adds up to two blocks of latency) or stages (a pixel thread and an analysis thread, one hand-off per frame)"}, true);
    e.set = [](DaemonConfig& c, const toml::node& n, const std::string& w) {
      const std::string text = readString(n, "run.analysis_split", w);
      try {
        c.pipeline.analysis_split = pipeline::parseAnalysisSplit(text.c_str());
      } catch (const std::invalid_argument&) {
        throw ConfigError(w + ": run.analysis_split = \"" + text + "\": must be frames or stages");
      }
    };
    e.get = [](const DaemonConfig& c) -> std::optional<std::string> {
      return quote(pipeline::toString(c.pipeline.analysis_split));
    };
    v.push_back(std::move(e));
  }

  const DaemonConfig defaults;
  for (auto& e : v) {
    const auto d = e.get(defaults);
    e.info.default_text = d ? *d : "(unset)";
  }
  return v;
}
#undef REF

const std::vector<Entry>& entries() {
  static const std::vector<Entry> all = buildEntries();
  return all;
}

const Entry* findEntry(const std::string& key) {
  for (const auto& e : entries())
    if (e.info.name == key) return &e;
  return nullptr;
}

void setOrigin(DaemonConfig& c, const std::string& key, const std::string& origin) {
  c.origins.emplace_back(key, origin);
}

void walk(DaemonConfig& c, const toml::table& table, const std::string& prefix, const std::string& where) {
  for (auto&& [k, node] : table) {
    const std::string key = prefix.empty() ? std::string(k.str()) : prefix + "." + std::string(k.str());
    if (const auto* sub = node.as_table()) {
      if (!prefix.empty() || findEntry(key))
        throw ConfigError(where + ": unknown key '" + key + "' (a table where a value belongs)");
      walk(c, *sub, key, where);
      continue;
    }
    const Entry* e = findEntry(key);
    if (!e) {
      if (prefix.empty())
        throw ConfigError(where + ": unknown key '" + key + "' (keys belong in sections, e.g. [camera])");
      throw ConfigError(where + ": unknown key '" + key + "'");
    }
    e->set(c, node, where);
    setOrigin(c, key, where);
  }
}

}  // namespace

const std::vector<ConfigKey>& configKeys() {
  static const std::vector<ConfigKey> keys = [] {
    std::vector<ConfigKey> out;
    for (const auto& e : entries()) out.push_back(e.info);
    return out;
  }();
  return keys;
}

std::string DaemonConfig::originOf(const std::string& key) const {
  for (auto it = origins.rbegin(); it != origins.rend(); ++it)
    if (it->first == key) return it->second;
  return "default";
}

void applyFile(DaemonConfig& config, const std::filesystem::path& file) {
  const std::string where = "config '" + file.string() + "'";
  if (!std::filesystem::exists(file)) throw ConfigError(where + ": file not found");
  toml::table table;
  try {
    table = toml::parse_file(file.string());
  } catch (const toml::parse_error& e) {
    throw ConfigError(where + ": line " + std::to_string(e.source().begin.line) + ": " +
                      std::string(e.description()));
  }
  walk(config, table, "", where);
}

void applyValue(DaemonConfig& config, const std::string& key, const std::string& value,
                const std::string& origin) {
  const Entry* e = findEntry(key);
  if (!e) throw ConfigError(origin + " " + key + "=" + value + ": unknown key '" + key + "'");
  const std::string where = origin + " " + key + "=" + value;
  if (e->is_string) {
    std::string text = value;
    if (text.size() >= 2 && text.front() == '"' && text.back() == '"') text = text.substr(1, text.size() - 2);
    toml::value<std::string> node(text);
    e->set(config, node, where);
  } else {
    toml::table parsed;
    try {
      parsed = toml::parse("v = " + value);
    } catch (const toml::parse_error&) {
      toml::value<std::string> node(value);
      e->set(config, node, where);  // reports the type mismatch
      return;
    }
    const toml::node* node = parsed.get("v");
    e->set(config, *node, where);
  }
  setOrigin(config, key, origin);
}

void applyOverride(DaemonConfig& config, const std::string& assignment, const std::string& origin) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ConfigError(origin + " '" + assignment + "': expected section.key=value");
  applyValue(config, assignment.substr(0, eq), assignment.substr(eq + 1), origin);
}

namespace {
std::string writeToml(const DaemonConfig& config, bool documented);
}  // namespace

std::string toDocumentedToml(const DaemonConfig& config) { return writeToml(config, true); }
std::string toToml(const DaemonConfig& config) { return writeToml(config, false); }

namespace {
std::string writeToml(const DaemonConfig& config, bool documented) {
  std::ostringstream out;
  std::string section;
  for (const auto& e : entries()) {
    const auto dot = e.info.name.find('.');
    const std::string sec = e.info.name.substr(0, dot);
    const std::string key = e.info.name.substr(dot + 1);
    if (sec != section) {
      if (!section.empty()) out << '\n';
      out << '[' << sec << "]\n";
      section = sec;
    }
    if (documented) {
      out << "# " << e.info.doc;
      if (!e.info.unit.empty()) out << " [" << e.info.unit << "]";
      out << "; default " << e.info.default_text << '\n';
    }
    const auto v = e.get(config);
    if (v)
      out << key << " = " << *v << '\n';
    else
      out << "# " << key << " = (unset)\n";
  }
  return out.str();
}
}  // namespace

namespace {

[[noreturn]] void invalid(const DaemonConfig& c, const std::string& key, const std::string& value,
                          const std::string& what) {
  const std::string origin = c.originOf(key);
  throw ConfigError((origin == "default" ? std::string() : origin + ": ") + key + " = " + value + ": " + what);
}

void checkRange(const DaemonConfig& c, const std::string& key, long long v, long long lo, long long hi) {
  if (v < lo || v > hi)
    invalid(c, key, std::to_string(v), "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

}  // namespace

void DaemonConfig::validate() const {
  if (camera.uri.empty()) invalid(*this, "camera.uri", "\"\"", "must not be empty");
  if (camera.exposure_us && !(*camera.exposure_us > 0))
    invalid(*this, "camera.exposure_us", formatDouble(*camera.exposure_us), "must be > 0");
  if (camera.frame_rate_hz && !(*camera.frame_rate_hz > 0))
    invalid(*this, "camera.frame_rate_hz", formatDouble(*camera.frame_rate_hz), "must be > 0");
  for (const auto& [name, v] : {std::pair{"camera.roi_x", camera.roi_x}, std::pair{"camera.roi_y", camera.roi_y},
                                std::pair{"camera.roi_width", camera.roi_width},
                                std::pair{"camera.roi_height", camera.roi_height}})
    if (v && *v < 0) invalid(*this, name, std::to_string(*v), "must be >= 0");
  if (camera.strobe_duration_us && !(*camera.strobe_duration_us > 0))
    invalid(*this, "camera.strobe_duration_us", formatDouble(*camera.strobe_duration_us), "must be > 0");
  if (camera.strobe_delay_us && !(*camera.strobe_delay_us >= 0))
    invalid(*this, "camera.strobe_delay_us", formatDouble(*camera.strobe_delay_us), "must be >= 0");
  try {
    (void)cameraSettings(camera, camera::CameraSettings{});
  } catch (const ConfigError& e) {
    const std::string msg = e.what();
    const std::string key = msg.rfind("camera.pixel_format", 0) == 0 ? "camera.pixel_format" : "camera.trigger";
    const std::string origin = originOf(key);
    throw ConfigError((origin == "default" ? std::string() : origin + ": ") + msg);
  }
  if (surface.path.empty()) invalid(*this, "surface.path", "\"\"", "must not be empty (use \"default\")");

  try {
    pipeline.validate();
  } catch (const std::invalid_argument& e) {
    throw explainInvalid(*this, e.what());
  }

  checkRange(*this, "output.flush_interval_ms", output.flush_interval_ms, 10, 60000);
  if (lcm.enabled) {
    if (lcm.url.empty()) invalid(*this, "lcm.url", "\"\"", "must not be empty (or set lcm.enabled = false)");
    for (const auto& [k, v] : {std::pair{"lcm.cells_channel", &lcm.cells_channel},
                               std::pair{"lcm.summary_channel", &lcm.summary_channel},
                               std::pair{"lcm.status_channel", &lcm.status_channel}})
      if (v->empty()) invalid(*this, k, "\"\"", "must not be empty");
  }
  checkRange(*this, "lcm.batch_max_cells", lcm.batch_max_cells, 1, 4096);
  checkRange(*this, "lcm.batch_flush_ms", lcm.batch_flush_ms, 1, 10000);
  checkRange(*this, "sinks.queue_capacity", sinks.queue_capacity, 16, 1LL << 26);
  checkRange(*this, "sinks.trajectory_queue_capacity", sinks.trajectory_queue_capacity, 16, 1LL << 26);
  checkRange(*this, "sinks.summary_interval_ms", sinks.summary_interval_ms, 10, 60000);
  checkRange(*this, "sinks.hist_bins", sinks.hist_bins, 1, 10000);
  if (!(sinks.hist_min_uN_m > 0) || !std::isfinite(sinks.hist_min_uN_m))
    invalid(*this, "sinks.hist_min_uN_m", formatDouble(sinks.hist_min_uN_m), "must be > 0");
  if (!(sinks.hist_max_uN_m > sinks.hist_min_uN_m) || !std::isfinite(sinks.hist_max_uN_m))
    invalid(*this, "sinks.hist_max_uN_m", formatDouble(sinks.hist_max_uN_m),
            "must be > sinks.hist_min_uN_m = " + formatDouble(sinks.hist_min_uN_m));
  if (!(run.duration_s >= 0) || !std::isfinite(run.duration_s))
    invalid(*this, "run.duration_s", formatDouble(run.duration_s), "must be >= 0 (0 = until end of stream)");
}

ConfigError explainInvalid(const DaemonConfig& config, const std::string& pipeline_message) {
  // The pipeline names "<table>.<key> = <value>: ..."; add where the key was set.
  std::string msg = pipeline_message;
  const auto eq = msg.find(" = ");
  std::string key = eq == std::string::npos ? std::string() : msg.substr(0, eq);
  if (key == "status_interval_s" || key == "realtime_priority" || key == "analysis_threads") {
    key = "run." + key;
    msg = "run." + msg;
  }
  const std::string origin = key.empty() ? "default" : config.originOf(key);
  return ConfigError((origin == "default" ? std::string() : origin + ": ") + msg);
}

SurfaceChoice chooseSurface(const SurfaceConfig& config, const std::vector<std::filesystem::path>& search_dirs) {
  if (config.path == "analytic:")
    return {{}, "analytic demo surface (a known test function, NOT a physical calibration)"};
  if (config.path != "default") return {config.path, "surface file '" + config.path + "'"};
  for (const auto& dir : search_dirs) {
    const auto candidate = dir / "surfaces" / "default.h5";
    std::error_code ec;
    if (std::filesystem::is_regular_file(candidate, ec))
      return {candidate, "shipped surface '" + candidate.string() + "'"};
  }
  return {{}, "analytic demo surface (no shipped surfaces/default.h5 found; a known test function, "
              "NOT a physical calibration)"};
}

std::string effectiveCameraUri(const std::string& uri, const SurfaceChoice& surface) {
  const camera::CameraUri parsed = camera::CameraUri::parse(uri);
  if (parsed.scheme != "synthetic" || surface.file.empty() || parsed.get("surface")) return uri;
  const std::string file = std::filesystem::absolute(surface.file).string();
  if (file.find_first_of("&?") != std::string::npos) return uri;
  std::string out = uri + (uri.find('?') == std::string::npos ? "?" : uri.back() == '?' ? "" : "&") + "surface=" + file;
  bool population_given = false;
  for (const char* key : {"population", "mu_gsd", "eps_mean", "eps_sd", "u_min_mm_s", "u_max_mm_s"}) {
    population_given = population_given || parsed.get(key).has_value();
  }
  if (!population_given) out += "&population=fit";
  return out;
}

std::filesystem::path shapeCorrectionBeside(const std::filesystem::path& surface_file) {
  std::filesystem::path p = surface_file;
  p.replace_extension(".shape-correction.json");
  return p;
}

ShapeCorrectionChoice chooseShapeCorrection(const pipeline::MeasurementConfig& m, const SurfaceChoice& surface) {
  if (!m.shape_correction) return {"", "off (measurement.shape_correction = false)"};
  if (m.shape_correction_file == "builtin") return {"", "built-in model (measurement.shape_correction_file = \"builtin\")"};
  if (!m.shape_correction_file.empty()) {
    return {m.shape_correction_file, "model file '" + m.shape_correction_file + "' (measurement.shape_correction_file)"};
  }
  if (!surface.file.empty()) {
    const std::filesystem::path beside = shapeCorrectionBeside(surface.file);
    std::error_code ec;
    if (std::filesystem::is_regular_file(beside, ec)) return {beside.string(), "the surface's model '" + beside.string() + "'"};
  }
  return {"", "built-in model"};
}

bool anyCameraSetting(const CameraConfig& c) {
  return c.exposure_us || c.frame_rate_hz || c.pixel_format || c.trigger || c.trigger_line || c.roi_x ||
         c.roi_y || c.roi_width || c.roi_height || c.strobe_enabled || c.strobe_line || c.strobe_delay_us ||
         c.strobe_duration_us || c.strobe_active_high;
}

camera::CameraSettings cameraSettings(const CameraConfig& c, camera::CameraSettings s) {
  if (c.exposure_us) s.exposure_us = *c.exposure_us;
  if (c.frame_rate_hz) s.frame_rate_hz = *c.frame_rate_hz;
  if (c.pixel_format) {
    if (*c.pixel_format == "mono8") s.pixel_format = camera::PixelFormat::mono8;
    else if (*c.pixel_format == "mono12") s.pixel_format = camera::PixelFormat::mono12;
    else if (*c.pixel_format == "mono16") s.pixel_format = camera::PixelFormat::mono16;
    else throw ConfigError("camera.pixel_format = \"" + *c.pixel_format + "\": must be mono8, mono12 or mono16");
  }
  if (c.trigger) {
    if (*c.trigger == "internal") s.trigger = camera::TriggerMode::internal;
    else if (*c.trigger == "external_line") s.trigger = camera::TriggerMode::external_line;
    else if (*c.trigger == "software") s.trigger = camera::TriggerMode::software;
    else throw ConfigError("camera.trigger = \"" + *c.trigger + "\": must be internal, external_line or software");
  }
  if (c.trigger_line) s.trigger_line = *c.trigger_line;
  if (c.roi_x) s.roi.x = *c.roi_x;
  if (c.roi_y) s.roi.y = *c.roi_y;
  if (c.roi_width) s.roi.width = *c.roi_width;
  if (c.roi_height) s.roi.height = *c.roi_height;
  if (c.strobe_enabled) s.strobe.enabled = *c.strobe_enabled;
  if (c.strobe_line) s.strobe.output_line = *c.strobe_line;
  if (c.strobe_delay_us) s.strobe.delay_us = *c.strobe_delay_us;
  if (c.strobe_duration_us) s.strobe.duration_us = *c.strobe_duration_us;
  if (c.strobe_active_high) s.strobe.active_high = *c.strobe_active_high;
  return s;
}

}  // namespace parachute::daemon
