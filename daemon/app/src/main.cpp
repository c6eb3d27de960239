// SPDX-License-Identifier: GPL-3.0-or-later
// parachuted: camera frames in, one shear modulus per cell out (LCM, HDF5, console).
//
// Exit status: 0 the run ended (end of stream, --duration-s, SIGINT or SIGTERM) and every
// result reached every sink; 1 the run ended but a sink failed or a sink queue overflowed (the
// losses are named on stderr and in the results file); 2 set-up error (one line on stderr).

#include <signal.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <limits>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "parachute/surface/UtcTimestamp.hpp"
#include "parachute/Version.hpp"
#include "parachute/camera/Camera.hpp"
#include "parachute/daemon/DaemonConfig.hpp"
#include "parachute/pipeline/Pipeline.hpp"
#include "parachute/sinks/ConsoleSink.hpp"
#include "parachute/sinks/Hdf5Sink.hpp"
#include "parachute/sinks/LcmSink.hpp"
#include "parachute/sinks/SinkHub.hpp"
#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace {

namespace fs = std::filesystem;
using namespace parachute;

// The signal handler's only link to the pipeline: a lock-free pointer and a flag.
std::atomic<pipeline::Pipeline*> g_pipeline{nullptr};
std::atomic<bool> g_stop_requested{false};
static_assert(std::atomic<pipeline::Pipeline*>::is_always_lock_free);

extern "C" void onStopSignal(int) {
  g_stop_requested.store(true);
  if (auto* p = g_pipeline.load()) p->requestStop();  // async-signal-safe by contract
}

void installSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = onStopSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}


fs::path exeDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path{} : exe.parent_path();
}

std::vector<fs::path> dataDirs() {
  std::vector<fs::path> dirs;
  if (const char* env = std::getenv("PARACHUTE_DATA_DIR")) dirs.emplace_back(env);
  const fs::path exe = exeDir();
  if (!exe.empty()) dirs.push_back(exe.parent_path() / "share" / "parachute");  // installed
#ifdef PARACHUTE_SOURCE_DATA_DIR
  dirs.emplace_back(PARACHUTE_SOURCE_DATA_DIR);  // build tree: <source>/data
#endif
  return dirs;
}

std::string cameraSettingsJson(const camera::CameraSettings& s) {
  nlohmann::json j;
  j["roi"] = {{"x", s.roi.x}, {"y", s.roi.y}, {"width", s.roi.width}, {"height", s.roi.height}};
  j["pixel_format"] = std::string(camera::toString(s.pixel_format));
  j["exposure_us"] = s.exposure_us;
  j["frame_rate_hz"] = s.frame_rate_hz;
  j["trigger"] = std::string(camera::toString(s.trigger));
  j["trigger_line"] = s.trigger_line;
  j["strobe"] = {{"enabled", s.strobe.enabled}, {"output_line", s.strobe.output_line},
                 {"delay_us", s.strobe.delay_us}, {"duration_us", s.strobe.duration_us},
                 {"active_high", s.strobe.active_high}};
  return j.dump();
}

// Stops the pipeline after `duration_s` unless the run ends first.
class DurationTimer {
 public:
  DurationTimer(double duration_s, pipeline::Pipeline& p) {
    if (duration_s <= 0) return;
    thread_ = std::thread([this, duration_s, &p] {
      std::unique_lock lock(mutex_);
      if (!cv_.wait_for(lock, std::chrono::duration<double>(duration_s), [this] { return done_; }))
        p.requestStop();
    });
  }
  ~DurationTimer() {
    {
      std::lock_guard lock(mutex_);
      done_ = true;
    }
    cv_.notify_all();
    if (thread_.joinable()) thread_.join();
  }

 private:
  std::mutex mutex_;
  std::condition_variable cv_;
  bool done_ = false;
  std::thread thread_;
};

int runDaemon(daemon::DaemonConfig cfg) {  // by value: the shape correction is resolved into it
  // Surface.
  const daemon::SurfaceChoice choice = daemon::chooseSurface(cfg.surface, dataDirs());
  std::optional<surface::CalibrationSurface> surf;
  if (choice.file.empty())
    surf.emplace(surface::makeAnalyticSurface());
  else
    surf.emplace(surface::CalibrationSurface::load(choice.file));
  std::fprintf(stderr, "parachuted: surface: %s, checksum %s\n", choice.description.c_str(),
               surf->checksum().c_str());
  const auto& nodes = surf->nodes();
  const auto steady_nodes = std::count_if(nodes.begin(), nodes.end(), [](const surface::SurfaceNode& n) { return n.steady; });
  std::fprintf(stderr, "parachuted: surface: '%s', %ld of %zu nodes steady\n", surf->provenance().name.c_str(),
               static_cast<long>(steady_nodes), nodes.size());
  // parachute-sim surface --allow-incomplete records "complete": false (SurfaceBuilder.hpp).
  const auto surface_parameters = nlohmann::json::parse(surf->provenance().parameters_json, nullptr, false);
  if (surface_parameters.is_object() && !surface_parameters.value("complete", true))
    std::fprintf(stderr,
                 "parachuted: warning: surface: a preview of an unfinished sweep: cells are measured only where its "
                 "steady nodes reach, and their mu_s may change when the sweep is finished\n");
  for (const auto& w : surf->warnings()) std::fprintf(stderr, "parachuted: warning: surface: %s\n", w.c_str());

  // Camera.
  std::unique_ptr<camera::Camera> cam = camera::openCamera(daemon::effectiveCameraUri(cfg.camera.uri, choice));
  if (daemon::anyCameraSetting(cfg.camera))
    cam->configure(daemon::cameraSettings(cfg.camera, cam->settings()));
  const auto& info = cam->info();
  std::fprintf(stderr, "parachuted: camera: %s (%s, %dx%d, %s)\n", info.uri.c_str(), info.model.c_str(),
               info.sensor_width, info.sensor_height, info.live ? "live" : "replay");
  const double px = cfg.pipeline.geometry.pixel_size_um;
  if (info.pixel_size_um > 0 && std::abs(info.pixel_size_um - px) > 0.01 * px)
    std::fprintf(stderr,
                 "parachuted: warning: camera '%s' reports %.4g um/px but geometry.pixel_size_um = %.4g "
                 "(the configured value is used)\n",
                 info.uri.c_str(), info.pixel_size_um, px);

  // The shape correction: the surface's own model when it has one.
  const daemon::ShapeCorrectionChoice correction = daemon::chooseShapeCorrection(cfg.pipeline.measurement, choice);
  // Recorded as chosen (the results file's configuration says which model measured the cells).
  cfg.pipeline.measurement.shape_correction_file =
      !correction.file.empty() ? correction.file : cfg.pipeline.measurement.shape_correction ? "builtin" : "";
  std::fprintf(stderr, "parachuted: shape correction: %s\n", correction.description.c_str());

  // Hub and pipeline (the pipeline checks the configuration against the frame size).
  sinks::SinkHubOptions hub_options;
  hub_options.queue_capacity = static_cast<std::size_t>(cfg.sinks.queue_capacity);
  hub_options.trajectory_queue_capacity = static_cast<std::size_t>(cfg.sinks.trajectory_queue_capacity);
  hub_options.summary_interval = std::chrono::milliseconds(cfg.sinks.summary_interval_ms);
  hub_options.histogram = {cfg.sinks.hist_min_uN_m, cfg.sinks.hist_max_uN_m, cfg.sinks.hist_bins};
  sinks::SinkHub hub(hub_options);
  std::optional<pipeline::Pipeline> pipe;
  try {
    pipe.emplace(cfg.pipeline, *cam, *surf, hub);
  } catch (const std::invalid_argument& e) {
    throw daemon::explainInvalid(cfg, e.what());
  }
  if (cfg.pipeline.ring.slot_count == 0) {
    // The automatic ring's size, said once; the results file records the effective value.
    std::fprintf(stderr, "parachuted: ring: %d slots (automatic: %s)\n", pipe->config().ring.slot_count,
                 info.live ? ("200 ms of frames at " + std::to_string(std::lround(cam->settings().frame_rate_hz)) +
                              " Hz, at least 64")
                                 .c_str()
                           : "replay");
  }

  // Run metadata, then the sinks (LCM first: a bad URL must not leave a results file behind).
  results::RunMetadata md;
  md.started_utc = surface::utcTimestampNow();
  md.run_id = md.started_utc + "-" + std::to_string(::getpid());
  md.software_version = kVersion;
  md.git_commit = kGitCommit;
  md.camera_uri = info.uri;
  md.camera_model = info.model;
  md.camera_settings_json = cameraSettingsJson(cam->settings());
  md.entrance_x_px = std::numeric_limits<double>::quiet_NaN();
  md.axis_y_px = std::numeric_limits<double>::quiet_NaN();
  pipe->fillRunMetadata(md);
  if (cfg.pipeline.geometry.entrance_x_px) md.entrance_x_px = *cfg.pipeline.geometry.entrance_x_px;
  if (cfg.pipeline.geometry.axis_y_px) md.axis_y_px = *cfg.pipeline.geometry.axis_y_px;
  md.surface_path = choice.file.empty() ? "analytic:" : fs::absolute(choice.file).string();
  md.surface_name = surf->provenance().name;
  md.surface_checksum = surf->checksum();
  {
    daemon::DaemonConfig effective = cfg;  // as run: the automatic ring's size resolved
    effective.pipeline.ring.slot_count = pipe->config().ring.slot_count;
    md.config_toml = daemon::toToml(effective);
  }

  if (cfg.lcm.enabled) {
    sinks::LcmSinkOptions o;
    o.url = cfg.lcm.url;
    o.cells_channel = cfg.lcm.cells_channel;
    o.summary_channel = cfg.lcm.summary_channel;
    o.status_channel = cfg.lcm.status_channel;
    o.batch_max_cells = cfg.lcm.batch_max_cells;
    o.batch_flush = std::chrono::milliseconds(cfg.lcm.batch_flush_ms);
    hub.add(std::make_unique<sinks::LcmSink>(o, info.uri));
  }
  if (!cfg.output.hdf5.empty()) {
    sinks::Hdf5SinkOptions o;
    o.path = cfg.output.hdf5;
    o.flush_interval = std::chrono::milliseconds(cfg.output.flush_interval_ms);
    o.write_trajectory = cfg.output.trajectory;
    o.overwrite = cfg.output.overwrite;
    o.histogram = hub_options.histogram;
    hub.add(std::make_unique<sinks::Hdf5Sink>(o, md));
  }
  hub.add(std::make_unique<sinks::ConsoleSink>(
      sinks::ConsoleSinkOptions{cfg.console.print_cells, cfg.console.progress, cfg.console.summary}, stdout));

  pipe->onGeometry([&hub](const pipeline::ChannelGeometry& g) {
    sinks::GeometryRow row;
    row.wall_utime_us = std::chrono::duration_cast<std::chrono::microseconds>(
                            std::chrono::system_clock::now().time_since_epoch()).count();
    row.entrance_x_px = g.entrance_x_px;
    row.axis_y_px = g.axis_y_px;
    row.wall_top_y_px = g.wall_top_y_px;
    row.wall_bottom_y_px = g.wall_bottom_y_px;
    row.pixel_size_um = g.pixel_size_um;
    row.channel_size_um = g.channel_size_um;
    row.entrance_visible = g.entrance_visible ? 1 : 0;
    row.walls_detected = g.walls_detected ? 1 : 0;
    hub.publishGeometry(row);
  });

  std::fprintf(stderr, "parachuted: results: %s; LCM: %s\n",
               cfg.output.hdf5.empty() ? "(no file)" : cfg.output.hdf5.c_str(),
               cfg.lcm.enabled ? cfg.lcm.url.c_str() : "off");
  hub.start();
  g_pipeline.store(&*pipe);
  if (g_stop_requested.load()) pipe->requestStop();  // a signal came during set-up

  std::optional<std::string> run_error;
  {
    DurationTimer timer(cfg.run.duration_s, *pipe);
    try {
      pipe->run();  // drains and publishes every measured cell before it returns
    } catch (const std::exception& e) {
      run_error = e.what();
    }
  }
  g_pipeline.store(nullptr);
  const auto reports = hub.close();  // every queued result reaches every sink, files closed

  for (const auto& w : pipe->warnings()) std::fprintf(stderr, "parachuted: warning: %s\n", w.c_str());
  int rc = 0;
  for (const auto& r : reports) {
    if (r.failure) {
      std::fprintf(stderr, "parachuted: error: %s\n", r.failure->c_str());
      rc = 1;
    }
    if (r.losses.total() > 0) {
      std::fprintf(stderr,
                   "parachuted: error: %s sink lost %llu cells, %llu trajectory points, %llu status events "
                   "(queue full; raise sinks.queue_capacity, or sinks.trajectory_queue_capacity for points)\n",
                   r.name.c_str(), static_cast<unsigned long long>(r.losses.cells),
                   static_cast<unsigned long long>(r.losses.trajectory),
                   static_cast<unsigned long long>(r.losses.status));
      rc = 1;
    }
  }
  if (run_error) {
    std::fprintf(stderr, "parachuted: error: %s\n", run_error->c_str());
    return 2;
  }
  return rc;
}

void printKeys() {
  for (const auto& k : daemon::configKeys())
    std::printf("%-40s %-8s %-12s %-34s %s\n", k.name.c_str(), k.type.c_str(),
                k.unit.empty() ? "-" : k.unit.c_str(), k.default_text.c_str(), k.doc.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  installSignalHandlers();
  CLI::App app{"parachuted: measures the membrane shear modulus of each red blood cell flowing through a "
               "7 um channel, live or from recordings, and publishes it over LCM, to an HDF5 file and "
               "the console.\nWithout arguments: the synthetic camera and the shipped calibration surface."};
  std::string config_file, camera_uri, surface_path, output, lcm_url;
  std::vector<std::string> sets;
  std::optional<double> duration_s;
  bool print_cells = false, print_config = false, list_keys = false;
  app.add_option("--config", config_file, "TOML configuration file (see parachuted.toml)")->type_name("FILE");
  app.add_option("--camera", camera_uri, "camera URI (camera.uri): synthetic:?..., tiff:FILE, avi:FILE, genicam:NAME")
      ->type_name("URI");
  app.add_option("--surface", surface_path, "calibration surface file, \"default\" or \"analytic:\" (surface.path)")
      ->type_name("FILE");
  app.add_option("--output", output, "HDF5 results file (output.hdf5); \"\" = none")->type_name("FILE.h5");
  app.add_option("--lcm-url", lcm_url, "LCM URL (lcm.url)")->type_name("URL");
  app.add_option("--set", sets, "set any key, e.g. --set geometry.pixel_size_um=0.325 (repeatable)")
      ->type_name("SECTION.KEY=VALUE")
      ->expected(1)
      ->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
  app.add_option("--duration-s", duration_s, "stop after this many seconds (run.duration_s; 0 = end of stream)")
      ->type_name("S");
  app.add_flag("--print-cells", print_cells, "one line per cell (console.print_cells)");
  app.add_flag("--print-config", print_config, "print the effective configuration as TOML and exit");
  app.add_flag("--list-keys", list_keys, "list every configuration key (type, unit, default) and exit");
  app.set_version_flag("--version", std::string(parachute::kVersion) + " (" + parachute::kGitCommit + ")");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "parachuted: error: %s (see --help)\n", e.what());
    return 2;
  }
  if (list_keys) {
    printKeys();
    return 0;
  }
  try {
    daemon::DaemonConfig cfg;
    if (!config_file.empty()) daemon::applyFile(cfg, config_file);
    for (const auto& s : sets) daemon::applyOverride(cfg, s, "--set");
    if (app.count("--camera")) daemon::applyValue(cfg, "camera.uri", camera_uri, "--camera");
    if (app.count("--surface")) daemon::applyValue(cfg, "surface.path", surface_path, "--surface");
    if (app.count("--output")) daemon::applyValue(cfg, "output.hdf5", output, "--output");
    if (app.count("--lcm-url")) daemon::applyValue(cfg, "lcm.url", lcm_url, "--lcm-url");
    if (duration_s) {
      cfg.run.duration_s = *duration_s;
      cfg.origins.emplace_back("run.duration_s", "--duration-s");
    }
    if (print_cells) cfg.console.print_cells = true;
    cfg.validate();
    if (print_config) {
      std::fputs(daemon::toDocumentedToml(cfg).c_str(), stdout);
      return 0;
    }
    return runDaemon(cfg);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "parachuted: error: %s\n", e.what());
    return 2;
  }
}
