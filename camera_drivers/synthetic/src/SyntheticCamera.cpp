// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/camera/SyntheticCamera.hpp"

#include <cmath>
#include <sstream>
#include <thread>

#include "parachute/surface/AnalyticSurface.hpp"
#include "parachute/synthetic/Truth.hpp"

namespace parachute::camera {
namespace {

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

constexpr std::chrono::microseconds kEarlyDelivery{60};

PixelFormat formatFor(int bits) noexcept {
  return bits == 8 ? PixelFormat::mono8 : bits == 12 ? PixelFormat::mono12 : PixelFormat::mono16;
}

}  // namespace

synthetic::SceneConfig sceneConfigFromUri(const CameraUri& uri) {
  uri.requireOnly({"fps", "duration_s", "cells", "cells_per_s", "seed", "surface", "width", "height",
                   "pixel_size_um", "channel_um", "entrance_x_px", "channel_y_px", "mu_gmean_uN_m", "mu_gsd",
                   "eps_mean", "eps_sd", "u_min_mm_s", "u_max_mm_s", "offset_sd_um", "relax_um",
                   "viscosity_mPa_s", "clutter", "debris_per_s", "platelets_per_s", "doublets_per_s",
                   "tumblers_per_s", "close_pairs_per_s", "wall_debris", "bit_depth", "exposure_us", "noise",
                   "full_well_e", "read_noise_e", "psf_um", "drift", "paced", "population"});
  synthetic::SceneConfig c;
  c.frame_rate_hz = uri.getDouble("fps", c.frame_rate_hz);
  c.duration_s = uri.getDouble("duration_s", c.duration_s);
  c.cell_count = static_cast<int>(uri.getInt("cells", c.cell_count));
  c.cells_per_s = uri.getDouble("cells_per_s", c.cells_per_s);
  const long long seed = uri.getInt("seed", static_cast<long long>(c.seed));
  if (seed < 0) throw CameraError("camera '" + uri.text + "': parameter seed=" + std::to_string(seed) + " must be >= 0");
  c.seed = static_cast<std::uint64_t>(seed);
  c.roi_width_px = static_cast<int>(uri.getInt("width", c.roi_width_px));
  c.roi_height_px = static_cast<int>(uri.getInt("height", c.roi_height_px));
  c.pixel_size_um = uri.getDouble("pixel_size_um", c.pixel_size_um);
  c.channel_size_um = uri.getDouble("channel_um", c.channel_size_um);
  c.entrance_x_px = uri.getDouble("entrance_x_px", c.entrance_x_px);
  c.channel_y_px = uri.getDouble("channel_y_px", c.channel_y_px);
  c.shear_modulus_gmean_uN_m = uri.getDouble("mu_gmean_uN_m", c.shear_modulus_gmean_uN_m);
  c.shear_modulus_gsd = uri.getDouble("mu_gsd", c.shear_modulus_gsd);
  c.confinement_mean = uri.getDouble("eps_mean", c.confinement_mean);
  c.confinement_sd = uri.getDouble("eps_sd", c.confinement_sd);
  c.cell_velocity_min_mm_s = uri.getDouble("u_min_mm_s", c.cell_velocity_min_mm_s);
  c.cell_velocity_max_mm_s = uri.getDouble("u_max_mm_s", c.cell_velocity_max_mm_s);
  c.lateral_offset_sd_um = uri.getDouble("offset_sd_um", c.lateral_offset_sd_um);
  c.relaxation_length_um = uri.getDouble("relax_um", c.relaxation_length_um);
  c.viscosity_mPa_s = uri.getDouble("viscosity_mPa_s", c.viscosity_mPa_s);
  const double clutter = uri.getDouble("clutter", 1.0);
  if (!(clutter >= 0.0 && clutter <= 1000.0)) {
    throw CameraError("camera '" + uri.text + "': parameter clutter=" + num(clutter) + " is outside [0, 1000]");
  }
  c.debris_per_s = uri.getDouble("debris_per_s", c.debris_per_s * clutter);
  c.platelets_per_s = uri.getDouble("platelets_per_s", c.platelets_per_s * clutter);
  c.doublets_per_s = uri.getDouble("doublets_per_s", c.doublets_per_s * clutter);
  c.tumblers_per_s = uri.getDouble("tumblers_per_s", c.tumblers_per_s * clutter);
  c.close_pairs_per_s = uri.getDouble("close_pairs_per_s", c.close_pairs_per_s * clutter);
  c.wall_debris_count = static_cast<int>(uri.getInt("wall_debris", clutter > 0.0 ? c.wall_debris_count : 0));
  c.bit_depth = static_cast<int>(uri.getInt("bit_depth", c.bit_depth));
  c.exposure_us = uri.getDouble("exposure_us", c.exposure_us);
  c.noise_scale = uri.getDouble("noise", c.noise_scale);
  c.full_well_e = uri.getDouble("full_well_e", c.full_well_e);
  c.read_noise_e = uri.getDouble("read_noise_e", c.read_noise_e);
  c.psf_sigma_um = uri.getDouble("psf_um", c.psf_sigma_um);
  c.drift_amplitude_rel = uri.getDouble("drift", c.drift_amplitude_rel);
  const std::string population = uri.get("population").value_or("given");
  if (population != "given" && population != "fit") {
    throw CameraError("camera '" + uri.text + "': parameter population=" + population + " must be given or fit");
  }
  try {
    synthetic::validate(c);
  } catch (const synthetic::SceneError& e) {
    throw CameraError("camera '" + uri.text + "': " + e.what());
  }
  return c;
}

synthetic::SceneConfig sceneConfigFromUri(const CameraUri& uri, const surface::CalibrationSurface& surface) {
  const synthetic::SceneConfig c = sceneConfigFromUri(uri);
  if (uri.get("population").value_or("given") != "fit") return c;
  try {
    return synthetic::fitPopulationToSurface(c, surface);
  } catch (const synthetic::SceneError& e) {
    throw CameraError("camera '" + uri.text + "': " + e.what());
  }
}

std::unique_ptr<Camera> openSyntheticCamera(const CameraUri& uri) {
  const bool paced = uri.getBool("paced", true);
  std::shared_ptr<const synthetic::Scene> scene;
  std::string model = "Parachute synthetic camera";
  try {
    const auto path = uri.get("surface");
    const surface::CalibrationSurface surf = path && !path->empty() ? surface::CalibrationSurface::load(*path)
                                                                    : surface::makeAnalyticSurface();
    const synthetic::SceneConfig config = sceneConfigFromUri(uri, surf);
    if (uri.get("population") == "fit") {
      model += "; population fitted to surface '" + surf.provenance().name + "': " + synthetic::describePopulation(config);
    }
    scene = synthetic::Scene::generate(config, surf);
  } catch (const surface::SurfaceError& e) {
    throw CameraError("camera '" + uri.text + "': " + e.what());
  } catch (const synthetic::SceneError& e) {
    throw CameraError("camera '" + uri.text + "': " + e.what());
  }
  return std::make_unique<SyntheticCamera>(std::move(scene), paced, uri.text, std::move(model));
}

SyntheticCamera::SyntheticCamera(std::shared_ptr<const synthetic::Scene> scene, bool paced, std::string uri,
                                 std::string model)
    : scene_(std::move(scene)), paced_(paced) {
  const synthetic::SceneConfig& c = scene_->config();
  info_.uri = std::move(uri);
  info_.model = std::move(model);
  info_.sensor_width = c.roi_width_px;
  info_.sensor_height = c.roi_height_px;
  info_.native_format = formatFor(c.bit_depth);
  info_.live = paced_;
  info_.pixel_size_um = c.pixel_size_um;
  info_.frame_count = scene_->frameCount();
  settings_.roi = {0, 0, c.roi_width_px, c.roi_height_px};
  settings_.pixel_format = info_.native_format;
  settings_.exposure_us = c.exposure_us;
  settings_.frame_rate_hz = c.frame_rate_hz;
  settings_.trigger = TriggerMode::internal;
  settings_.strobe.enabled = false;
  settings_.strobe.duration_us = c.exposure_us;
  frame_count_ = static_cast<std::uint64_t>(info_.frame_count);
}

SyntheticCamera::~SyntheticCamera() = default;

void SyntheticCamera::configure(const CameraSettings& s) {
  const std::string who = " for camera '" + info_.uri + "'";
  if (streaming_) throw CameraError("cannot configure while streaming" + who);
  CameraSettings n = s;
  if (n.roi.width == 0) n.roi.width = info_.sensor_width - n.roi.x;
  if (n.roi.height == 0) n.roi.height = info_.sensor_height - n.roi.y;
  if (n.roi.x < 0 || n.roi.y < 0 || n.roi.width <= 0 || n.roi.height <= 0 ||
      n.roi.x + n.roi.width > info_.sensor_width || n.roi.y + n.roi.height > info_.sensor_height) {
    throw CameraError("ROI " + std::to_string(s.roi.width) + "x" + std::to_string(s.roi.height) + "+" +
                      std::to_string(s.roi.x) + "+" + std::to_string(s.roi.y) + " does not fit the " +
                      std::to_string(info_.sensor_width) + "x" + std::to_string(info_.sensor_height) +
                      " px sensor" + who);
  }
  if (!(n.frame_rate_hz > 0.0 && n.frame_rate_hz <= 200000.0)) {
    throw CameraError("frame rate " + num(n.frame_rate_hz) + " Hz is outside (0, 200000]" + who);
  }
  const double max_exposure = 1e6 / n.frame_rate_hz;
  if (!(n.exposure_us >= 1.0 && n.exposure_us <= max_exposure)) {
    throw CameraError("exposure " + num(n.exposure_us) + " us is outside [1, " + num(max_exposure) + "]" + who);
  }
  if (n.strobe.enabled && !(n.strobe.duration_us > 0.0 && n.strobe.duration_us <= n.exposure_us)) {
    throw CameraError("strobe duration " + num(n.strobe.duration_us) + " us is outside (0, exposure " +
                      num(n.exposure_us) + "]" + who);
  }
  if (n.trigger == TriggerMode::external_line) {
    throw CameraError("trigger mode external_line is not supported (internal, software)" + who);
  }
  settings_ = n;
  frame_count_ = static_cast<std::uint64_t>(scene_->frameCount(n.frame_rate_hz));
  info_.frame_count = static_cast<std::int64_t>(frame_count_);
}

void SyntheticCamera::start() {
  synthetic::RenderSettings r;
  r.x = settings_.roi.x;
  r.y = settings_.roi.y;
  r.width = settings_.roi.width;
  r.height = settings_.roi.height;
  r.bit_depth = bitDepth(settings_.pixel_format);
  r.frame_rate_hz = settings_.frame_rate_hz;
  // The LED flash, when it is shorter than the exposure, sets the motion blur.
  r.exposure_us = settings_.strobe.enabled ? std::min(settings_.exposure_us, settings_.strobe.duration_us)
                                           : settings_.exposure_us;
  try {
    renderer_ = std::make_unique<synthetic::FrameRenderer>(scene_, r);
  } catch (const synthetic::SceneError& e) {
    throw CameraError("camera '" + info_.uri + "' cannot start: " + e.what());
  }
  next_frame_ = 0;
  skipped_ = 0;
  delivered_ = 0;
  {
    std::lock_guard lock(trigger_mutex_);
    triggers_ = 0;
  }
  start_time_ = std::chrono::steady_clock::now();
  streaming_ = true;
}

void SyntheticCamera::stop() noexcept {
  streaming_ = false;
  trigger_cv_.notify_all();
}

void SyntheticCamera::softwareTrigger() noexcept {
  {
    std::lock_guard lock(trigger_mutex_);
    ++triggers_;
  }
  trigger_cv_.notify_one();
}

synthetic::SceneTruth SyntheticCamera::truth() const {
  return synthetic::makeTruth(*scene_, settings_.roi.width, settings_.roi.height, bitDepth(settings_.pixel_format),
                              settings_.frame_rate_hz, settings_.exposure_us);
}

FrameStatus SyntheticCamera::grab(FrameSlot& slot, std::chrono::microseconds timeout) noexcept {
  using clock = std::chrono::steady_clock;
  if (!streaming_ || !renderer_) return FrameStatus::timeout;
  if (next_frame_ >= frame_count_) return FrameStatus::end_of_stream;
  const int w = renderer_->width(), h = renderer_->height();
  if (slot.pixels == nullptr || w > slot.capacity_width || h > slot.capacity_height || slot.stride_px < w) {
    slot.info.status = FrameStatus::corrupt;
    slot.info.frame_id = next_frame_++;
    return FrameStatus::corrupt;
  }
  if (settings_.trigger == TriggerMode::software) {
    std::unique_lock lock(trigger_mutex_);
    if (!trigger_cv_.wait_for(lock, timeout, [&] { return triggers_ > 0 || !streaming_; }) || !streaming_) {
      return FrameStatus::timeout;
    }
    --triggers_;
  }
  // A paced camera renders first and then waits for the frame's due time, so it delivers on
  // the frame clock (a camera hands over a frame when its exposure has been read out).
  clock::time_point due{};
  if (paced_ && settings_.trigger != TriggerMode::software) {
    const auto period = std::chrono::duration<double>(1.0 / settings_.frame_rate_hz);
    due = start_time_ + std::chrono::duration_cast<clock::duration>(period * static_cast<double>(next_frame_));
    const auto now = clock::now();
    if (now > due + std::chrono::duration_cast<clock::duration>(2.0 * period)) {
      // Rendering fell behind the frame clock: a real camera would have overwritten these.
      const auto behind = static_cast<std::uint64_t>(std::chrono::duration<double>(now - start_time_) / period);
      if (behind > next_frame_) {
        skipped_.fetch_add(behind - next_frame_, std::memory_order_relaxed);
        next_frame_ = behind;
        if (next_frame_ >= frame_count_) return FrameStatus::end_of_stream;
        due = start_time_ + std::chrono::duration_cast<clock::duration>(period * static_cast<double>(next_frame_));
      }
    }
    if (due > now + timeout) {
      std::this_thread::sleep_for(timeout);
      return FrameStatus::timeout;
    }
  }
  const std::uint64_t k = next_frame_++;
  renderer_->render(static_cast<std::int64_t>(k), slot.pixels, slot.stride_px);
  if (paced_ && settings_.trigger != TriggerMode::software) {
    // Sleeps overshoot by the kernel's timer slack (about 50 us), a whole frame at 10-20 kHz:
    // wake that much early, and do not sleep at all for less. A frame may so arrive up to
    // kEarlyDelivery before it is due; frame k is never delivered before (k - 1) is due, and
    // over time the rate is exactly fps (due times are absolute).
    if (due - clock::now() > kEarlyDelivery) std::this_thread::sleep_until(due - kEarlyDelivery);
  }
  slot.info.frame_id = k;
  slot.info.timestamp_ns = static_cast<std::int64_t>(std::llround(static_cast<double>(k) * 1e9 / settings_.frame_rate_hz));
  slot.info.arrival_ns =
      std::chrono::duration_cast<std::chrono::nanoseconds>(clock::now().time_since_epoch()).count();
  slot.info.width = w;
  slot.info.height = h;
  slot.info.format = settings_.pixel_format;
  slot.info.status = FrameStatus::ok;
  delivered_.fetch_add(1, std::memory_order_relaxed);
  return FrameStatus::ok;
}

}  // namespace parachute::camera
