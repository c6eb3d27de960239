// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Where the channel is in the frame: its walls, axis and entrance, found once from the
// background image (the walls are its strongest horizontal edges) or set in configuration.

#include <cmath>
#include <string>
#include <vector>

#include "parachute/pipeline/Image.hpp"
#include "parachute/pipeline/PipelineConfig.hpp"

namespace parachute::pipeline {

struct ChannelGeometry {
  bool valid = false;            ///< false until detected (or set)
  double wall_top_y_px = 0;      ///< wall edge at smaller y (frame px, sub-pixel)
  double wall_bottom_y_px = 0;   ///< wall edge at larger y
  double axis_y_px = 0;          ///< channel axis, normally (top + bottom) / 2
  double entrance_x_px = 0;      ///< x where the constriction begins
  bool entrance_visible = false; ///< false: the whole ROI is inside the channel
  bool walls_detected = false;   ///< false: walls from configuration or the whole frame
  double pixel_size_um = 0;
  double channel_size_um = 0;

  double wallDistancePx() const noexcept { return wall_bottom_y_px - wall_top_y_px; }
  /// Frame x (px) -> um along the flow from the entrance, and y -> um from the axis.
  double xFromEntranceUm(double x_px) const noexcept {
    return (x_px - entrance_x_px) * pixel_size_um;
  }
  double yFromAxisUm(double y_px) const noexcept { return (y_px - axis_y_px) * pixel_size_um; }
};

/// Detects the geometry from a background image; configuration overrides replace detected
/// values. Appends human-readable warnings (wall distance off by more than the tolerance,
/// walls not found, entrance not visible and not configured, x_ss beyond the ROI).
/// Never throws on image content; allocates (set-up only).
ChannelGeometry detectChannelGeometry(const ImageView16& background, const GeometryConfig& config,
                                      double steady_x_um, std::vector<std::string>& warnings);

/// Rows [y0, y1) the segmenter and the background keep to: the walls widened by margin_px.
struct RowBand {
  int y0 = 0, y1 = 0;
};
inline RowBand segmentationBand(const ChannelGeometry& g, int margin_px) noexcept {
  return {static_cast<int>(std::floor(g.wall_top_y_px)) - margin_px,
          static_cast<int>(std::ceil(g.wall_bottom_y_px)) + margin_px};
}

}  // namespace parachute::pipeline
