// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The configuration of parachuted: a TOML file plus command-line overrides.
//
// Every key is listed once in a table (configKeys()) with its type, unit, default and meaning;
// the file reader, `--set section.key=value`, `--print-config` and the documentation all use
// that table. Precedence: built-in defaults < --config FILE < --set (in order) < the dedicated
// options (--camera, --surface, --output, --lcm-url, --duration-s, --print-cells).
//
// Errors are ConfigError with one line naming the file (or option) and the key:
//   "config 'run.toml': unknown key 'geometry.pixle_size_um'"
//   "config 'run.toml': geometry.pixel_size_um = -0.3: must be > 0"

#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "parachute/camera/Camera.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"

namespace parachute::daemon {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Camera settings applied on top of the camera's own after it is opened; an unset key keeps
/// the camera's value (a replay source accepts only settings that match its file).
struct CameraConfig {
  std::string uri = "synthetic:";
  std::optional<double> exposure_us;
  std::optional<double> frame_rate_hz;
  std::optional<std::string> pixel_format;  ///< mono8, mono12, mono16
  std::optional<std::string> trigger;       ///< internal, external_line, software
  std::optional<int> trigger_line;
  std::optional<int> roi_x, roi_y, roi_width, roi_height;
  std::optional<bool> strobe_enabled;
  std::optional<int> strobe_line;
  std::optional<double> strobe_delay_us, strobe_duration_us;
  std::optional<bool> strobe_active_high;
};

struct SurfaceConfig {
  /// "default": the shipped surface (data/surfaces/default.h5 beside the sources, or
  /// <prefix>/share/parachute/surfaces/default.h5), else the built-in analytic demo surface;
  /// "analytic:": the analytic demo surface; anything else: a surface file.
  std::string path = "default";
};

struct OutputConfig {
  std::string hdf5 = "parachute-results.h5";  ///< "" = no results file
  int flush_interval_ms = 1000;
  bool trajectory = true;
  bool overwrite = true;
};

struct LcmConfig {
  bool enabled = true;
  std::string url = "udpm://239.255.76.67:7667?ttl=0";
  std::string cells_channel = "PARACHUTE_CELLS";
  std::string summary_channel = "PARACHUTE_SUMMARY";
  std::string status_channel = "PARACHUTE_STATUS";
  int batch_max_cells = 64;
  int batch_flush_ms = 25;
};

struct ConsoleConfig {
  bool print_cells = false;
  bool progress = true;
  bool summary = true;
};

struct SinksConfig {
  int queue_capacity = 65536;
  int trajectory_queue_capacity = 262144;
  int summary_interval_ms = 1000;
  double hist_min_uN_m = 1.0;
  double hist_max_uN_m = 100.0;
  int hist_bins = 40;
};

struct RunConfig {
  double duration_s = 0.0;  ///< 0 = until the camera's end of stream or a signal
};

struct DaemonConfig {
  CameraConfig camera;
  SurfaceConfig surface;
  pipeline::PipelineConfig pipeline;
  OutputConfig output;
  LcmConfig lcm;
  ConsoleConfig console;
  SinksConfig sinks;
  RunConfig run;

  /// Checks every value (the pipeline's validate() and this app's own keys).
  /// Throws ConfigError naming the key, the value and where it was set.
  void validate() const;

  /// Where each key was last set: "config 'FILE'", "--set", "--camera", ... (absent: default).
  std::vector<std::pair<std::string, std::string>> origins;
  std::string originOf(const std::string& key) const;
};

/// One configuration key, for the reader, the writer and the documentation.
struct ConfigKey {
  std::string name;          ///< "section.key"
  std::string type;          ///< "float", "integer", "bool", "string"
  std::string unit;          ///< "" where none
  std::string default_text;  ///< TOML literal of the default, or "(unset: ...)"
  std::string doc;
};
const std::vector<ConfigKey>& configKeys();

/// Reads `file` into `config` (keys present override). Throws ConfigError naming the file on a
/// syntax error, an unknown key or a value of the wrong type.
void applyFile(DaemonConfig& config, const std::filesystem::path& file);

/// Applies "section.key=value". The value is read as TOML (1.5, true, "text") for non-string
/// keys; string keys take the text as is (quotes optional). `origin` names the option in errors.
void applyOverride(DaemonConfig& config, const std::string& assignment, const std::string& origin = "--set");

/// Sets one key from a value given as text (as applyOverride, without the "key=").
void applyValue(DaemonConfig& config, const std::string& key, const std::string& value,
                const std::string& origin);

/// The effective configuration as TOML (every key; unset optional keys as comments).
std::string toToml(const DaemonConfig& config);
/// The same with each key's meaning, unit and default as a comment above it.
std::string toDocumentedToml(const DaemonConfig& config);

/// Camera settings from `base` (the camera's own) with the configured keys applied.
/// Throws ConfigError on an unknown pixel format or trigger name.
camera::CameraSettings cameraSettings(const CameraConfig& config, camera::CameraSettings base);
bool anyCameraSetting(const CameraConfig& config);

}  // namespace parachute::daemon

namespace parachute::daemon {

/// Which calibration surface surface.path selects. `file` empty = the analytic demo surface.
struct SurfaceChoice {
  std::filesystem::path file;
  std::string description;  ///< for the start-up line
};
/// "default": the first of `search_dirs`/surfaces/default.h5 that exists, else analytic;
/// "analytic:": analytic; else the file itself (not checked here; load() reports it).
SurfaceChoice chooseSurface(const SurfaceConfig& config, const std::vector<std::filesystem::path>& search_dirs);

/// The camera URI the daemon opens: `uri` as configured, except that a synthetic camera given no
/// `surface` renders with the daemon's own surface file, so that the demo's cells are shaped by
/// the calibration that measures them (a cell shaped by another surface would be measured
/// wrongly or not at all), and, when no population key (population, mu_gsd, eps_mean, eps_sd,
/// u_min_mm_s, u_max_mm_s) is set either, with population=fit: its population moved inside
/// what that surface covers (synthetic::fitPopulationToSurface). Unchanged for the analytic
/// surface, for every other camera, and for a surface path that a URI cannot carry ('&', '?').
/// Throws CameraError on a malformed URI.
std::string effectiveCameraUri(const std::string& uri, const SurfaceChoice& surface);

/// The shape correction model that belongs to a surface file: SURFACE.shape-correction.json
/// (the file's extension replaced).
std::filesystem::path shapeCorrectionBeside(const std::filesystem::path& surface_file);

/// Which shape correction measurement.shape_correction(_file) selects. `file` empty = the
/// built-in model (or none, when shape_correction is off): the value for the pipeline's
/// measurement.shape_correction_file.
struct ShapeCorrectionChoice {
  std::string file;
  std::string description;  ///< for the start-up line
};
/// "" (default): the surface file's own model (shapeCorrectionBeside) when it exists, else the
/// built-in one; "builtin": the built-in one; else that file (not read here; the pipeline
/// reports a bad one).
ShapeCorrectionChoice chooseShapeCorrection(const pipeline::MeasurementConfig& measurement, const SurfaceChoice& surface);

/// Turns a pipeline std::invalid_argument ("<table>.<key> = <value>: ...") into a ConfigError
/// that also names where the key was set.
ConfigError explainInvalid(const DaemonConfig& config, const std::string& pipeline_message);

}  // namespace parachute::daemon
