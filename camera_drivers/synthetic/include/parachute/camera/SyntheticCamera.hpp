// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The synthetic camera: renders bright-field frames of red blood cells flowing through the
// channel, on the fly, with a known truth per object (parachute::synthetic::Scene).
//
//   synthetic:?key=value&key=value
//
// Keys (all optional; defaults are the paper's set-up, see docs/design/synthetic_camera.md):
//   scene      fps, duration_s, cells (exact cell count; overrides duration_s), cells_per_s, seed,
//              surface (path of a calibration surface; default: the analytic demo surface)
//   geometry   width, height (px), pixel_size_um, channel_um, entrance_x_px (may be < 0:
//              entrance upstream of the view), channel_y_px (channel axis; default: centre)
//   cells      mu_gmean_uN_m, mu_gsd, eps_mean, eps_sd, u_min_mm_s, u_max_mm_s,
//              offset_sd_um, relax_um, viscosity_mPa_s, population (given: as set, refused
//              when the surface cannot shape it; fit: eps, U_cell and mu_gsd moved inside what
//              the surface covers, mu_gmean kept: synthetic::fitPopulationToSurface; info().model
//              then says the fitted ranges)
//   clutter    clutter (scales every clutter rate; 0 = clean scene), debris_per_s,
//              platelets_per_s, doublets_per_s, tumblers_per_s, close_pairs_per_s, wall_debris
//   imaging    bit_depth (8, 12, 16), exposure_us (strobe: motion blur), noise (scale of shot and
//              read noise; 0 = noise-free), full_well_e, read_noise_e, psf_um, drift (relative
//              illumination drift amplitude)
//   pacing     paced (default true: grab() sleeps until each frame is due and info().live is
//              true; false: frames as fast as grab() is called, info().live = false)
//
// Every value is range-checked when the camera is opened; a bad one throws CameraError naming
// the URI, the key and the value. Unknown keys are rejected.

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>

#include "parachute/camera/Camera.hpp"
#include "parachute/camera/CameraUri.hpp"
#include "parachute/synthetic/FrameRenderer.hpp"
#include "parachute/synthetic/Scene.hpp"
#include "parachute/synthetic/Truth.hpp"

namespace parachute::camera {

/// Opens "synthetic:?..." (keys above). Generates the whole scene (every object's trajectory and
/// truth) at once; rendering happens frame by frame in grab(). Throws CameraError.
std::unique_ptr<Camera> openSyntheticCamera(const CameraUri& uri);

/// The scene configuration a "synthetic:?..." URI describes (exposed for tools and tests).
/// Throws CameraError naming the URI and key on a malformed or out-of-range value.
synthetic::SceneConfig sceneConfigFromUri(const CameraUri& uri);
/// The same, for cells shaped by `surface`: with population=fit, the population moved inside
/// what the surface covers (synthetic::fitPopulationToSurface). Throws CameraError.
synthetic::SceneConfig sceneConfigFromUri(const CameraUri& uri, const surface::CalibrationSurface& surface);

/// A Camera over a synthetic Scene. The sensor is the scene's view (config.roi_width_px x
/// roi_height_px); configure() may choose a sub-ROI, the pixel format, the exposure (motion blur)
/// and the frame rate (the scene's timeline is in seconds, so a different rate samples the same
/// scene more or less often).
///
/// Threading: configure/start/stop from the control thread; grab() from one acquisition thread.
/// start() allocates every buffer; grab() never allocates and never throws.
class SyntheticCamera final : public Camera {
 public:
  /// `paced`: live camera (grab() sleeps until the frame is due; frames that could not be
  /// rendered in time are skipped, as a real camera's overrun would, and counted).
  /// Throws CameraError when the scene cannot be rendered with these settings.
  /// `model`: what info().model says.
  SyntheticCamera(std::shared_ptr<const synthetic::Scene> scene, bool paced, std::string uri,
                  std::string model = "Parachute synthetic camera");
  ~SyntheticCamera() override;

  const CameraInfo& info() const noexcept override { return info_; }
  void configure(const CameraSettings& settings) override;
  const CameraSettings& settings() const noexcept override { return settings_; }
  void start() override;
  void stop() noexcept override;
  FrameStatus grab(FrameSlot& slot, std::chrono::microseconds timeout) noexcept override;

  /// The scene, with every object's truth. Immutable, shareable across threads.
  const synthetic::Scene& scene() const noexcept { return *scene_; }
  std::shared_ptr<const synthetic::Scene> sharedScene() const noexcept { return scene_; }
  /// Truth per object with first/last frame in view at the current frame rate.
  synthetic::SceneTruth truth() const;
  /// Frames a paced camera skipped because rendering fell behind the frame clock.
  std::uint64_t framesSkipped() const noexcept { return skipped_.load(std::memory_order_relaxed); }
  /// Frames delivered since start().
  std::uint64_t framesDelivered() const noexcept { return delivered_.load(std::memory_order_relaxed); }
  /// TriggerMode::software: each call releases one frame (the next of the scene's sequence).
  void softwareTrigger() noexcept override;

 private:
  std::shared_ptr<const synthetic::Scene> scene_;
  bool paced_;
  CameraInfo info_{};
  CameraSettings settings_{};
  std::unique_ptr<synthetic::FrameRenderer> renderer_;
  std::atomic<bool> streaming_{false};
  std::uint64_t next_frame_ = 0;
  std::uint64_t frame_count_ = 0;
  std::atomic<std::uint64_t> skipped_{0};
  std::atomic<std::uint64_t> delivered_{0};
  std::chrono::steady_clock::time_point start_time_{};
  std::mutex trigger_mutex_;
  std::condition_variable trigger_cv_;
  std::uint64_t triggers_ = 0;   // guarded by trigger_mutex_
};

}  // namespace parachute::camera
