// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A synthetic scene: every object (cells and clutter) that passes the view during a run, with
// its trajectory, its shape and its truth. Generated once from a SceneConfig and a calibration
// surface, deterministically from config.seed; immutable afterwards (share it across threads).
//
// Cells: mu_s lognormal, eps normal, U_cell uniform over the run (a slowly wandering drive, so
// consecutive cells do not overtake), lateral offset normal. Cells and flowing clutter share one
// arrival sequence at the entrance: Poisson with a dead time (they cannot overlap there), at a
// mean rate of exactly cells_per_s plus the clutter rates.
// Ca_cell = eta U_cell / mu_s and surface.forward(Ca_cell, eps) give the steady Ta. Entrance
// transient: upstream of the entrance a cell moves at entry_velocity; past it its speed and its
// Ta relax exponentially (length relaxation_length_um) to the steady values.
// Position convention: an object's position is its outline's centroid (exactly: outlines are
// built centroid-relative), evaluated at the frame's timestamp.

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "parachute/surface/CalibrationSurface.hpp"
#include "parachute/synthetic/SceneConfig.hpp"
#include "parachute/synthetic/Silhouette.hpp"

namespace parachute::synthetic {

enum class ObjectKind : std::uint8_t {
  cell,         ///< a single red blood cell: what the pipeline should measure
  debris,       ///< small irregular particle flowing past
  wall_debris,  ///< debris stuck to a wall for the whole run
  platelet,     ///< small disc flowing past
  doublet,      ///< two touching cells moving as one object
  tumbler,      ///< a cell rotating instead of settling into a parachute
  close_pair,   ///< one of two cells that arrive too close to be separated
};
std::string_view toString(ObjectKind kind) noexcept;
/// Throws SceneError on an unknown name.
ObjectKind objectKindFromString(std::string_view name);

/// Ground truth of one object. Steady values are those past the entrance transient.
struct ObjectTruth {
  std::int64_t id = 0;
  ObjectKind kind = ObjectKind::cell;
  double shear_modulus_uN_m = 0.0;     ///< NaN for debris, platelets
  double confinement = 0.0;            ///< eps = 2 sqrt(A / pi) / H of the (leading) body
  double taylor_deformation = 0.0;     ///< steady Ta of the (leading) body's outline
  double cell_velocity_mm_s = 0.0;     ///< steady U_cell (0 for wall debris)
  double fluid_velocity_mm_s = 0.0;    ///< U = U_cell / velocity ratio (NaN for clutter)
  double cell_capillary_number = 0.0;  ///< eta U_cell / mu_s (NaN for clutter)
  double lateral_offset_um = 0.0;      ///< centroid y relative to the channel axis (+y)
  double arrival_time_s = 0.0;         ///< centroid at the entrance
  double area_um2 = 0.0;               ///< projected area of the whole object
  std::int64_t first_frame = -1;       ///< first/last frame in which part of it is in view
  std::int64_t last_frame = -1;        ///< (-1: never in view)
  std::int64_t partner_id = -1;        ///< close_pair: the other cell
  /// true when another object came within a cell length while both were in the channel's
  /// steady region: such a cell may not be separable; the benchmark does not count it as valid.
  bool crowded = false;

  /// A single cell the pipeline should find and measure.
  bool isValidSingleCell() const noexcept { return kind == ObjectKind::cell && !crowded; }
};

/// How an object moves: upstream of the entrance at v_entry, then relaxing to v_steady.
struct Trajectory {
  double arrival_time_s = 0.0;   ///< at the entrance (x = 0)
  double v_entry_um_s = 0.0;
  double v_steady_um_s = 0.0;    ///< 0 with v_entry 0: stationary at x_fixed_um
  double relax_um = 40.0;
  double x_fixed_um = 0.0;       ///< stationary objects only
  double x_shift_um = 0.0;       ///< rigid offset along x (the trailing cell of a close pair)
  /// Position along the channel (um from the entrance) and speed at time t.
  double positionUm(double t_s) const noexcept;
  double velocityUmS(double t_s) const noexcept;
  /// First time at which the position reaches x_um (bisection; monotone trajectories).
  double timeAtUm(double x_um) const noexcept;
};

enum class ShapeFamily : std::uint8_t { parachute, outline, blob };

/// One body of an object (a doublet has two).
struct Body {
  ShapeFamily family = ShapeFamily::parachute;
  int outline_index = -1;          ///< into Scene::outlines for ShapeFamily::outline
  double area_um2 = 0.0;
  double taylor_steady = 0.0;
  double taylor_entry = 0.0;       ///< Ta at the entrance (>= the Ta at which it fits the channel)
  double taylor_rest = 0.0;        ///< Ta far upstream (in the funnel)
  double squareness = 1.0;
  double dx_um = 0.0;              ///< offset of this body's centroid from the object's position
  double dy_um = 0.0;
  double angle_rad = 0.0;          ///< orientation at arrival
  double spin_rad_s = 0.0;         ///< tumbling / rotating clutter
  double blob_radius_um = 0.0;     ///< ShapeFamily::blob
  double blob_amplitude[3] = {0, 0, 0};
  double blob_phase[3] = {0, 0, 0};
  double extent_um = 0.0;          ///< radius of a disc that contains the body at any time
};

struct SceneObject {
  ObjectTruth truth;
  Trajectory trajectory;
  std::array<Body, 2> bodies{};
  int body_count = 1;
  double extent_um = 0.0;          ///< radius (about the position) containing every body
  double visible_from_s = 0.0;     ///< interval in which part of it can be in view
  double visible_until_s = 0.0;
};

/// Where an object is and what it looks like at time t.
struct ObjectState {
  double x_um = 0.0;               ///< along the channel from the entrance
  double centroid_x_px = 0.0;      ///< in view pixels (of the object's position)
  double centroid_y_px = 0.0;
  double velocity_mm_s = 0.0;
  double taylor_deformation = 0.0; ///< of the (leading) body at t
  double angle_rad = 0.0;          ///< of the (leading) body at t
};

/// The population of `config` moved inside what `surface` can shape, for a scene that must run
/// on whatever surface it is given (the daemon's demo on the shipped surface). Finds the largest
/// rectangle in (ln Ca_cell, eps) whose points surface.forward() answers with a cell that fits
/// the channel (a 48 x 48 grid over
/// the nodes' Ca_cell range and the table's eps range, then checked on a finer grid), and sets
/// confinement_mean/sd to span its eps range (+-3 SD) and the velocity range and
/// shear_modulus_gsd to span its Ca_cell range: the spread of mu_s takes at most half of the
/// log range, never more than the configured gsd; shear_modulus_gmean_uN_m is kept, so the
/// cells' known mu_s stays where the user put it. Everything else is unchanged. Throws
/// SceneError naming the surface when it covers no rectangle of at least 3 x 3 grid points.
SceneConfig fitPopulationToSurface(SceneConfig config, const surface::CalibrationSurface& surface);

/// One line: the population's eps, U_cell and mu_s ranges, e.g. for a log.
std::string describePopulation(const SceneConfig& config);

class Scene {
 public:
  /// Generates the scene. Throws SceneError for an invalid config, a surface that cannot give
  /// the config's cells a shape (Ca_cell or eps outside its domain), or cells that cannot fit
  /// the channel or the view; the message names the parameter.
  static std::shared_ptr<const Scene> generate(const SceneConfig& config,
                                               const surface::CalibrationSurface& surface);

  const SceneConfig& config() const noexcept { return config_; }
  const std::vector<SceneObject>& objects() const noexcept { return objects_; }
  const std::vector<std::vector<Point>>& outlines() const noexcept { return outlines_; }
  double durationS() const noexcept { return duration_s_; }
  /// Frames at a frame rate (default: the config's).
  std::int64_t frameCount(double frame_rate_hz = 0.0) const noexcept;
  const std::string& surfaceChecksum() const noexcept { return surface_checksum_; }
  const std::string& surfaceName() const noexcept { return surface_name_; }

  ObjectState stateAt(const SceneObject& object, double t_s) const noexcept;
  /// Writes the outline of one body at time t in view pixels into `out` (kOutlineVertices).
  void bodyOutlinePx(const SceneObject& object, int body, double t_s,
                     std::span<Point> out) const noexcept;
  /// Objects whose visibility interval contains t: [begin, end) indices into a list sorted by
  /// visible_from_s (objects() is sorted that way); callers still test visible_until_s.
  std::size_t firstCandidate(double t_s) const noexcept;
  /// Largest visible_until_s - visible_from_s over all objects.
  double maxVisibleSpanS() const noexcept { return max_span_s_; }

  /// Truth of every object, first/last frame at `frame_rate_hz` (0: the config's).
  std::vector<ObjectTruth> truth(double frame_rate_hz = 0.0) const;

 private:
  Scene() = default;
  SceneConfig config_{};
  std::vector<SceneObject> objects_;
  std::vector<std::vector<Point>> outlines_;
  double duration_s_ = 0.0;
  double max_span_s_ = 0.0;
  std::string surface_checksum_;
  std::string surface_name_;
};

}  // namespace parachute::synthetic
