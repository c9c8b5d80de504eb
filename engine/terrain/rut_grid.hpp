// The rut/compaction grid (docs/model.md §5): per-cell soil memory over a rectangle of the terrain
// x–y plane, written by the wheels that pass and read by the wheels that follow, so that the
// middle and rear wheels of a rover meet the ruts of the front wheels.
//
// Commit rule: while a cell lies under a wheel's footprint the wheel only keeps the PEAK
// sinkage it saw there (pending); the cell's memory changes when the footprint leaves it (or
// the wheel lifts off), to terramechanics::memory_after_pass(before, peak, multipass) (Wong,
// Theory of Ground Vehicles, repetitive loading; engine/terramechanics/README.md §multipass).
// A wheel's own pass thus never changes the surface under itself; the wheels behind it see it.
//
// Allocation: the cell array is allocated at the first commit (a pristine grid copies cheaply
// into each rover world); each wheel keeps its pending cells in two vectors reused between
// steps, so steady-state stepping allocates nothing.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "engine/terrain/constants.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/wheel_soil.hpp"

namespace roverlab::terrain {

/// Where the rut grid lies and how fine it is. The rectangle [x_min, x_max] x [y_min, y_max]
/// of the terrain x–y plane is cut into square cells from (x_min, y_min); the last cell of a
/// row or column may be cut short by the rectangle.
struct RutGridSpec {
  /// Cell size [m], > 0 (typically 0.01–0.03: a footprint covers tens of cells).
  double cell_m = kDefaultRutCell_m;
  /// Terrain-frame extent [m], finite, x_min < x_max, y_min < y_max.
  double x_min_m = 0.0;
  double x_max_m = 0.0;
  double y_min_m = 0.0;
  double y_max_m = 0.0;

  /// Every violated requirement, one message each (empty: valid); includes the cell-count
  /// limit kMaxRutGridCells.
  [[nodiscard]] std::vector<std::string> validate() const;
  /// Cells along x and y [-] (ceil of extent / cell up to round-off, at least 1), as doubles:
  /// meaningful (no overflow) also for specs that fail the cell-count limit.
  [[nodiscard]] double cells_along_x() const;
  [[nodiscard]] double cells_along_y() const;
  /// cells_along_x() * cells_along_y() [-].
  [[nodiscard]] double cell_count() const { return cells_along_x() * cells_along_y(); }
  /// Cells along x and y [-] as grid dimensions; the spec must be valid.
  [[nodiscard]] int nx() const { return static_cast<int>(cells_along_x()); }
  [[nodiscard]] int ny() const { return static_cast<int>(cells_along_y()); }
};

class RutGrid {
 public:
  /// Throws std::invalid_argument with the validate() messages if `spec` is invalid.
  RutGrid(const RutGridSpec& spec, const terramechanics::MultipassEffect& multipass);

  [[nodiscard]] const RutGridSpec& spec() const { return spec_; }
  [[nodiscard]] const terramechanics::MultipassEffect& multipass() const { return multipass_; }
  [[nodiscard]] int nx() const { return nx_; }
  [[nodiscard]] int ny() const { return ny_; }

  /// Whether terrain-frame (x_m, y_m) [m] lies in the grid rectangle (edges included).
  [[nodiscard]] bool contains(double x_m, double y_m) const;
  /// Committed memory of the cell containing (x_m, y_m) [m]; virgin soil outside the grid.
  [[nodiscard]] terramechanics::SoilMemory memory_at(double x_m, double y_m) const;
  /// Committed memory of cell (ix, iy), ix in [0, nx), iy in [0, ny).
  [[nodiscard]] terramechanics::SoilMemory cell_memory(int ix, int iy) const;

  /// One simulation step of wheel `wheel_id` (in [0, kMaxWheelId]) in contact: its footprint is
  /// the rectangle `width_m` (> 0) across by `length_m` (> 0) along the heading, centred at
  /// terrain-frame (x_m, y_m) [m]; heading_rad is measured in the terrain x–y plane from +x.
  /// A cell is covered when its centre lies in the footprint; a footprint that covers no
  /// centre covers the cell containing (x_m, y_m). Each covered cell keeps the peak of
  /// `sinkage_m` (>= 0: depth below the cell's current surface) over the steps it stays
  /// covered; a cell this wheel covered on its previous step but not now is committed.
  /// Throws std::invalid_argument on non-finite or out-of-range arguments.
  void record_contact(int wheel_id, double x_m, double y_m, double heading_rad, double width_m,
                      double length_m, double sinkage_m);
  /// The wheel left the soil: commits all its pending cells. An unknown id is a no-op.
  void lift_off(int wheel_id);
  /// lift_off for every wheel (call at the end of a run so that the last footprints count).
  void lift_off_all();
  /// Cells pending under wheel `wheel_id` (0 for an unknown id) [-].
  [[nodiscard]] std::size_t pending_cell_count(int wheel_id) const;

 private:
  struct PendingCell {
    std::int32_t cell;      // ix + nx * iy
    double peak_sinkage_m;  // peak sinkage while covered [m]
  };
  struct WheelTrack {
    std::vector<PendingCell> pending;  // sorted by cell
    std::vector<PendingCell> covered;  // this step's footprint, reused between steps
  };

  [[nodiscard]] std::int32_t cell_index(double x_m, double y_m) const;
  void commit(const PendingCell& pending);

  RutGridSpec spec_;
  terramechanics::MultipassEffect multipass_;
  int nx_ = 0;
  int ny_ = 0;
  std::vector<terramechanics::SoilMemory> cells_;  // nx * ny, empty until the first commit
  std::vector<WheelTrack> wheels_;                 // indexed by wheel id
};

}  // namespace roverlab::terrain
