// A height map over the base plane: heights along the plane normal on a regular grid of the
// terrain x–y plane (docs/model.md §1 frame T), bilinear between nodes with its analytic
// gradient.
// Pure data plus queries; no allocation after construction.
#pragma once

#include <string>
#include <vector>

namespace roverlab::terrain {

/// Height and gradient of the surface at one terrain-frame point.
struct HeightSample {
  /// Height above the base plane along its normal [m].
  double height_m = 0.0;
  /// Partial derivatives dh/dx and dh/dy along the terrain x and y axes [-].
  double dh_dx = 0.0;
  double dh_dy = 0.0;
};

/// Heights at the grid nodes (ix, iy), ix in [0, nx), iy in [0, ny), which lie at terrain-frame
/// (x0_m + ix cell_m, y0_m + iy cell_m); node (ix, iy) is heights_m[ix + nx * iy].
struct HeightMap {
  /// Terrain-frame x and y of node (0, 0) [m], finite.
  double x0_m = 0.0;
  double y0_m = 0.0;
  /// Node spacing along x and y [m], > 0.
  double cell_m = 0.0;
  /// Node counts along x and y [-], each >= 2.
  int nx = 0;
  int ny = 0;
  /// Node heights [m] above the base plane along its normal, finite, size nx * ny, row-major
  /// in x (index ix + nx * iy).
  std::vector<double> heights_m;

  /// Every violated requirement, one message each (empty: valid).
  [[nodiscard]] std::vector<std::string> validate() const;

  /// Terrain-frame x and y of the last node (nx - 1, ny - 1) [m].
  [[nodiscard]] double x_max_m() const { return x0_m + (nx - 1) * cell_m; }
  [[nodiscard]] double y_max_m() const { return y0_m + (ny - 1) * cell_m; }
  /// Height of node (ix, iy) [m]; the indices must be in range.
  [[nodiscard]] double node_height_m(int ix, int iy) const {
    return heights_m[static_cast<std::size_t>(ix) + static_cast<std::size_t>(nx) * iy];
  }

  /// Bilinear height and its analytic gradient at terrain-frame (x_m, y_m) [m]. Outside the
  /// grid the coordinate is clamped to the grid (the height of the nearest edge node line) and
  /// the gradient across the clamped direction is 0. On an interior node line the gradient is
  /// that of the cell on its +x (+y) side. Precondition: validate() is empty.
  [[nodiscard]] HeightSample sample(double x_m, double y_m) const;
  /// sample(x_m, y_m).height_m [m].
  [[nodiscard]] double height_m(double x_m, double y_m) const { return sample(x_m, y_m).height_m; }
};

}  // namespace roverlab::terrain
