// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The measurement pipeline of parachuted: camera frames in, one CellResult per cell out.
//
//   acquisition thread "pc-acquire":  Camera::grab() into a free ring slot -> full queue
//   analysis thread "pc-analysis":    background -> segmentation -> tracking -> per-cell
//                                     aggregation -> ResultPublisher (publishCell /
//                                     publishTrajectory / publishStatus)
// With PipelineConfig::analysis_threads = 2 (automatic, 0, picks it for a replay source) the
// analysis is shared by two threads, as analysis_split says:
//  - frames (default): two frame workers "pc-frames-0", "pc-frames-1" each read every frame in
//    order (a queue each from the acquisition thread). Block b of analysisBlockFrames()
//    consecutive frames (32 by default) belongs to worker b % 2, which segments it whole
//    (background, Segmenter::segment) into one of four block buffers; on the other worker's
//    blocks a worker only updates its copy of the median background, reading none of their
//    pixels (the two copies share one history and each cycle's median: SharedMedianCycles), so
//    both copies are at every frame the background a single thread would have. A slot goes back to the ring when both workers are done with it. Completed
//    blocks are tracked, measured and published in frame order by whichever worker finds the
//    tracker free (a token; the publisher is called by one thread at a time). Replay latency
//    grows by up to two blocks.
//  - stages:
//   pixel thread "pc-pixels":         background update, threshold pass, labelling, the
//                                     detected pixels' differences (Segmenter::prepare);
//                                     gives the slot back -> hand-off queue
//   analysis thread "pc-analysis":    edge placement, clean-up, moments (Segmenter::finish;
//                                     no pixels read) -> tracking -> aggregation -> publisher
//    The hand-off queue holds up to 32 prepared frames (no more than the ring's slots, and
//    within 128 MB); when it is full the pixel thread waits and the ring fills behind it.
// Either way the results are those of running the stages one after the other on one thread,
// bit for bit.
//
// Drop policy (written down, counted): a live camera (CameraInfo::live) never waits; when no
// slot is free the frame is grabbed into a scratch slot and counted as dropped. A replay source
// waits for a free slot (back-pressure) and never drops. Invariant of every status snapshot:
// frames_in == frames_processed + frames_dropped + frames_corrupt + frames_in_flight.
//
// Zero-copy: the ring's slots accept lent frames (camera::FrameSlot). A camera that lends its
// own buffer is given it back (Camera::returnFrame, from the thread that read its pixels last:
// the analysis thread, the pixel thread, or the frame worker done with it last) as soon as its
// pixels have been read, or at
// once on the acquisition thread when the frame is dropped; every
// lent frame is returned exactly once, also when the run stops or fails.
//
// Ownership: the Pipeline borrows the camera, the surface and the publisher; they must outlive
// it. The camera must be configured before run(); run() calls camera.start() and camera.stop().

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "parachute/camera/Camera.hpp"
#include "parachute/pipeline/ChannelGeometry.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"
#include "parachute/results/Results.hpp"
#include "parachute/surface/CalibrationSurface.hpp"

namespace parachute::pipeline {

class Pipeline {
 public:
  /// Validates the configuration (validate() and validateForFrame() against the camera's ROI or
  /// sensor size) and preallocates everything: ring slots, background history, run and track
  /// buffers. Throws std::invalid_argument naming the key and value on bad configuration.
  Pipeline(const PipelineConfig& config, camera::Camera& camera,
           const surface::CalibrationSurface& surface, results::ResultPublisher& publisher);
  ~Pipeline();
  Pipeline(const Pipeline&) = delete;
  Pipeline& operator=(const Pipeline&) = delete;

  /// Runs the acquisition and analysis threads (and the pixel thread) until the camera reports end of stream or
  /// requestStop() is called, then drains: frames already in the ring are analysed, open tracks
  /// are closed, every cell measured is published, and a final status is published.
  /// Blocks the caller. Call once. Rethrows (after the drain) a set-up error raised on a
  /// pipeline thread, e.g. CameraError from camera.start().
  void run();

  /// Asks run() to stop. Thread-safe and async-signal-safe (one lock-free atomic store):
  /// may be called from a signal handler.
  void requestStop() noexcept;

  /// Counter snapshot (the same struct publishStatus gets). Thread-safe, any time.
  results::DaemonStatus status() const noexcept;

  /// The channel geometry; `valid` is false until the background is ready (a few sample
  /// intervals after the first frame). Thread-safe.
  ChannelGeometry geometry() const;

  /// Called once, on the analysis thread, when the geometry has been detected (before the first
  /// segmented frame is tracked, so before any result is published). Set before run(). Not on
  /// the hot path; may allocate.
  void onGeometry(std::function<void(const ChannelGeometry&)> callback);

  /// Fills the RunMetadata fields the pipeline knows: pixel_size_um, channel_size_um,
  /// viscosity_mPa_s, steady_x_um, and, once the geometry is valid, entrance_x_px, axis_y_px.
  void fillRunMetadata(results::RunMetadata& metadata) const;

  /// Set-up warnings (geometry disagreeing with the configuration, ...) for the app to print.
  /// Thread-safe; grows once when the geometry is detected.
  std::vector<std::string> warnings() const;

  const PipelineConfig& config() const noexcept { return config_; }

 private:
  struct Impl;
  PipelineConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace parachute::pipeline
