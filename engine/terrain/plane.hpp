// The base of every terrain: an infinite plane through the world origin, level or inclined by
// slope_rad with its steepest ascent along the world-horizontal direction heading_rad.
// Terrain frame T (docs/model.md §1): origin at the world origin, x = steepest ascent (ascent()),
// y = normal x ascent, z = the plane normal (up). Header-only, no dependencies, so that
// engine/rover can use it without linking roverlab_terrain.
#pragma once

#include <cmath>

namespace roverlab::terrain {

struct Plane {
  /// Inclination [rad] in [0, pi/2).
  double slope_rad = 0.0;
  /// Direction of steepest ascent in the world horizontal plane, from world +x towards +y [rad].
  double heading_rad = 0.0;

  /// Unit normal (up) in world axes: -sin(slope) a + cos(slope) e_z, a = the ascent direction.
  void normal(double out[3]) const {
    const double s = std::sin(slope_rad);
    out[0] = -s * std::cos(heading_rad);
    out[1] = -s * std::sin(heading_rad);
    out[2] = std::cos(slope_rad);
  }
  /// Unit steepest-ascent direction in the plane (terrain x axis), world axes.
  void ascent(double out[3]) const {
    const double c = std::cos(slope_rad);
    out[0] = c * std::cos(heading_rad);
    out[1] = c * std::sin(heading_rad);
    out[2] = std::sin(slope_rad);
  }
  /// Signed distance of a world point above the plane along the normal [m].
  [[nodiscard]] double height_above(const double point_m[3]) const {
    double n[3];
    normal(n);
    return n[0] * point_m[0] + n[1] * point_m[1] + n[2] * point_m[2];
  }
};

}  // namespace roverlab::terrain
