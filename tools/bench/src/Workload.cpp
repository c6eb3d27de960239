// SPDX-License-Identifier: GPL-3.0-or-later
#include "parachute/bench/Workload.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "parachute/synthetic/FrameRenderer.hpp"
#include "parachute/synthetic/Scene.hpp"

namespace parachute::bench {
namespace {

constexpr int kStandardWidthPx = 2048;
constexpr double kStandardEntrancePx = 48.0;

template <class T>
[[noreturn]] void fail(const char* option, T value, const std::string& what) {
  std::ostringstream s;
  s << "--" << option << " = " << value << ": " << what;
  throw std::invalid_argument(s.str());
}

}  // namespace

void Workload::validate() const {
  if (width_px < 64 || width_px > 16384) fail("width", width_px, "must be in [64, 16384] px");
  if (height_px < 16 || height_px > 1024) fail("height", height_px, "must be in [16, 1024] px");
  if (!(pixel_size_um > 0) || pixel_size_um > 5) fail("pixel-size-um", pixel_size_um, "must be in (0, 5]");
  if (height_px * pixel_size_um < channel_size_um + 2 * pixel_size_um)
    fail("height", height_px, "the view must hold the 7 um channel and its walls");
  if (!(cells_in_view > 0))
    fail("cells-in-view", cells_in_view,
         "must be > 0: with no cells the benchmark would time an empty channel, not the per-cell work");
  if (cells_in_view > 200) fail("cells-in-view", cells_in_view, "must be <= 200 (they would overlap)");
  if (!(u_min_mm_s > 0)) fail("u-min-mm-s", u_min_mm_s, "must be > 0");
  if (!(u_max_mm_s >= u_min_mm_s) || u_max_mm_s > 100) fail("u-max-mm-s", u_max_mm_s, "must be in [u-min, 100]");
  if (!(scene_fps >= 100) || scene_fps > 1e6) fail("scene-fps", scene_fps, "must be in [100, 1e6] Hz");
  if (block_frames < 400)
    fail("block-frames", block_frames, "must be >= 400 (the background needs a few hundred frames)");
  if (blockMb() > max_block_mb) {
    std::ostringstream s;
    s << "the block needs " << blockMb() << " MB, more than --max-block-mb " << max_block_mb;
    fail("block-frames", block_frames, s.str());
  }
  // At the fastest speed a cell must stay in the steady region for several frames.
  const double frames_in_view = channelViewUm() * 1e-3 / u_max_mm_s * scene_fps;
  if (frames_in_view < 20)
    fail("scene-fps", scene_fps,
         "too low: the fastest cells would be in view for only " + std::to_string(frames_in_view) + " frames");
}

double Workload::entranceXPx() const noexcept {
  return kStandardEntrancePx - std::max(0, kStandardWidthPx - width_px);
}

double Workload::channelViewUm() const noexcept {
  return (width_px - std::max(0.0, entranceXPx())) * pixel_size_um;
}

double Workload::cellsPerS() const noexcept {
  const double mean_inv_u = u_max_mm_s > u_min_mm_s
                                ? std::log(u_max_mm_s / u_min_mm_s) / (u_max_mm_s - u_min_mm_s)
                                : 1.0 / u_min_mm_s;  // per mm/s
  const double mean_transit_s = channelViewUm() * 1e-3 * mean_inv_u;
  return cells_in_view / mean_transit_s;
}

double Workload::blockMb() const noexcept {
  return static_cast<double>(block_frames) * width_px * height_px * 2.0 / 1e6;
}

std::string Workload::describe() const {
  std::ostringstream s;
  s << width_px << "x" << height_px << " px, 16-bit, " << pixel_size_um << " um/px, " << cells_in_view
    << " cells in view at " << u_min_mm_s << "-" << u_max_mm_s << " mm/s, scene " << scene_fps << " frames/s";
  return s.str();
}

WorkloadScene workloadScene(const Workload& w) {
  w.validate();
  synthetic::SceneConfig sc;
  sc.roi_width_px = w.width_px;
  sc.roi_height_px = w.height_px;
  sc.pixel_size_um = w.pixel_size_um;
  sc.channel_size_um = w.channel_size_um;
  sc.entrance_x_px = w.entranceXPx();
  sc.frame_rate_hz = w.scene_fps;
  sc.cells_per_s = w.cellsPerS();
  sc.cell_velocity_min_mm_s = w.u_min_mm_s;
  sc.cell_velocity_max_mm_s = w.u_max_mm_s;
  sc.seed = w.seed;
  // Objects must pass the entrance one by one: at 1 mm/s about 86 objects/s fit. Dense workloads
  // enter faster (this only shortens the entrance transient, upstream of the steady region).
  sc.entry_velocity_mm_s = std::min(w.u_min_mm_s, std::max(1.0, 1.25 * (sc.cells_per_s + 3.0) / 86.0));
  // The view has filled once the slowest cell has crossed it (from the entrance or the view's left edge).
  const double fill_s = (w.channelViewUm() + std::max(0.0, -w.entranceXPx()) * w.pixel_size_um) * 1e-3 / w.u_min_mm_s;
  const auto first = static_cast<std::int64_t>(std::ceil(fill_s * w.scene_fps));
  sc.duration_s = static_cast<double>(first + w.block_frames) / w.scene_fps + 0.01;
  synthetic::validate(sc);
  return {sc, first};
}

RenderedWorkload renderWorkload(const Workload& w, const surface::CalibrationSurface& surface) {
  const WorkloadScene setup = workloadScene(w);
  const synthetic::SceneConfig& sc = setup.config;
  const std::int64_t first = setup.first_frame;
  const auto scene = synthetic::Scene::generate(sc, surface);

  const auto t0 = std::chrono::steady_clock::now();
  auto block = std::make_shared<FrameBlock>();
  block->width = w.width_px;
  block->height = w.height_px;
  block->count = w.block_frames;
  block->frame_rate_hz = w.scene_fps;
  block->pixels.resize(static_cast<std::size_t>(w.block_frames) * block->frameBytes() / sizeof(std::uint16_t));
  synthetic::FrameRenderer renderer(scene);
  double objects = 0;
  for (std::int64_t k = 0; k < w.block_frames; ++k) {
    renderer.render(first + k, block->pixels.data() + static_cast<std::size_t>(k) * block->frameBytes() / 2, w.width_px);
    objects += renderer.objectsInLastFrame();
  }
  RenderedWorkload r;
  r.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.block = std::move(block);
  r.entrance_x_px = sc.entrance_x_px;
  r.cells_per_s = sc.cells_per_s;
  r.objects_per_frame = objects / static_cast<double>(w.block_frames);
  r.first_scene_frame = first;
  return r;
}

}  // namespace parachute::bench
