// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The camera interface every backend implements (replay, synthetic, GenICam, a vendor sCMOS).
//
// Roles, after Aravis: opening by URI is discovery; configure()/start()/stop() are control;
// grab() is the stream. A backend knows nothing of the pipeline.

#include <chrono>
#include <cstdint>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>

#include "parachute/camera/Frame.hpp"

namespace parachute::camera {

/// Set-up and configuration failures. The message names the camera and the offending value,
/// e.g. "exposure 80000 us is outside [10, 40000] for camera 'replay:run3.tif'".
class CameraError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

enum class TriggerMode : std::uint8_t { internal, external_line, software };
constexpr std::string_view toString(TriggerMode t) noexcept {
  return t == TriggerMode::internal ? "internal"
         : t == TriggerMode::external_line ? "external_line" : "software";
}

/// Region of interest on the sensor, in sensor pixels. width/height 0 = full sensor.
struct Roi {
  int x = 0;
  int y = 0;
  int width = 0;
  int height = 0;
};

/// LED strobe output synchronised with exposure (the paper: 40 us pulses).
struct StrobeSettings {
  bool enabled = false;
  int output_line = 1;
  double delay_us = 0.0;
  double duration_us = 40.0;
  bool active_high = true;
};

struct CameraSettings {
  Roi roi{};
  PixelFormat pixel_format = PixelFormat::mono16;
  double exposure_us = 40.0;
  double frame_rate_hz = 2000.0;     ///< internal trigger rate; replay: pacing rate if paced
  TriggerMode trigger = TriggerMode::internal;
  int trigger_line = 0;              ///< input line for external_line
  StrobeSettings strobe{};
};

/// What the camera is, fixed once it is open.
struct CameraInfo {
  std::string uri;                   ///< the string it was opened with
  std::string model;                 ///< e.g. "TIFF replay", "Aravis Fake GV01"
  int sensor_width = 0;
  int sensor_height = 0;
  PixelFormat native_format = PixelFormat::mono16;
  /// true for sources that produce frames on their own clock (a real or paced camera): the
  /// pipeline drops a frame when no slot is free. false for replay at full speed: the pipeline
  /// applies back-pressure and never drops.
  bool live = false;
  /// true for a source that lends every frame it delivers to a slot that accepts_lent (its own
  /// buffers: zero-copy) and never writes a slot's `pixels`: the slots' owner then need not give
  /// them storage. A source that sets it must keep to it.
  bool lends_every_frame = false;
  double pixel_size_um = 0.0;        ///< object-side pixel size if the source knows it, else 0
  std::int64_t frame_count = -1;     ///< replay: frames in the recording; -1 when unbounded
};

class Camera {
 public:
  virtual ~Camera() = default;
  Camera(const Camera&) = delete;
  Camera& operator=(const Camera&) = delete;

  virtual const CameraInfo& info() const noexcept = 0;

  /// Applies settings. Throws CameraError naming the camera and the value when a setting is
  /// out of range or unsupported; a replay source accepts only settings that match its file.
  /// Not callable while streaming. Not thread-safe with grab().
  virtual void configure(const CameraSettings& settings) = 0;
  virtual const CameraSettings& settings() const noexcept = 0;

  /// Start/stop acquisition. Throws CameraError on failure to start.
  virtual void start() = 0;
  virtual void stop() noexcept = 0;

  /// Fills `slot` with the next frame: writes pixels (or, where the slot accepts it and the
  /// camera can, lends its own buffer: see FrameSlot) and slot.info, and returns slot.info.status.
  /// Blocks up to `timeout` (a paced source sleeps until the frame is due). Never throws and
  /// never allocates. A frame larger than the slot's capacity is reported as corrupt.
  /// Call from one thread only (the acquisition thread).
  virtual FrameStatus grab(FrameSlot& slot, std::chrono::microseconds timeout) noexcept = 0;

  /// Gives back the buffer that grab() lent into `slot` (slot.isLent(); see FrameSlot) and
  /// clears the slot's lent fields; the camera may then refill that buffer. Call exactly once per
  /// lent frame, after the last read of its pixels. Thread-safe with grab() (the thread that
  /// analysed the frame may call it), never blocks, never throws, never allocates. A slot that
  /// is not lent is left as it is. The default (a camera that never lends) only clears the fields.
  virtual void returnFrame(FrameSlot& slot) noexcept {
    slot.lent_pixels = nullptr;
    slot.lent_stride_px = 0;
    slot.lend_token = 0;
  }

  /// Software trigger (TriggerMode::software). Thread-safe. Default: unsupported, no-op.
  virtual void softwareTrigger() noexcept {}

 protected:
  Camera() = default;
};

/// Opens a camera from one string: "tiff:PATH", "avi:PATH", "synthetic:", "genicam:NAME" with
/// optional "?key=value&key=value" parameters (documented per backend in docs/user-guide.md).
/// Throws CameraError naming the URI on an unknown scheme, a missing file or a bad parameter.
std::unique_ptr<Camera> openCamera(std::string_view uri);

}  // namespace parachute::camera
