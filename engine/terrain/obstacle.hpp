// Rigid obstacles as data: boxes in the terrain frame T (docs/model.md §1). The collision
// itself is done by the rover world (ODE geoms, docs/model.md §5: rigid obstacles use ODE
// collision); this module only describes where the obstacles are.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "engine/terrain/constants.hpp"

namespace roverlab::terrain {

/// A rigid box. Its axes are the terrain axes turned by yaw_rad about the plane normal; its
/// world pose is Terrain::to_world(centre) with orientation R_terrain_to_world * Rz(yaw_rad).
struct RigidBox {
  /// Centre [m], terrain frame: x, y in the plane, z along the plane normal above the plane.
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  /// Full sizes along the box's own x, y and z axes [m], each > 0.
  double length_m = 0.0;
  double width_m = 0.0;
  double height_m = 0.0;
  /// Rotation about the plane normal from the terrain x axis [rad], finite.
  double yaw_rad = 0.0;

  /// Top and bottom along the plane normal [m].
  [[nodiscard]] double top_m() const { return z_m + 0.5 * height_m; }
  [[nodiscard]] double bottom_m() const { return z_m - 0.5 * height_m; }

  /// Every violated requirement, one message each (empty: valid).
  [[nodiscard]] std::vector<std::string> validate() const {
    std::vector<std::string> messages;
    if (!std::isfinite(x_m) || !std::isfinite(y_m) || !std::isfinite(z_m)) {
      messages.push_back("rigid box centre: expected finite x_m, y_m, z_m [m]");
    }
    for (const double size_m : {length_m, width_m, height_m}) {
      if (!(size_m > 0.0) || !std::isfinite(size_m)) {
        messages.push_back("rigid box size: expected finite length_m, width_m, height_m > 0 [m], "
                           "found " + std::to_string(size_m));
        break;
      }
    }
    if (!std::isfinite(yaw_rad)) messages.push_back("rigid box yaw_rad: expected a finite angle");
    return messages;
  }
};

/// A step up of height_m [m] (> 0) whose face is the plane terrain x = x_m [m]: the box spans
/// x in [x_m, x_m + depth_m], y in [-width_m / 2, width_m / 2], and along the normal from
/// kStepBuriedDepth_m below the plane to height_m above it, so the face is a full vertical
/// wall above the soil whatever the sinkage.
[[nodiscard]] inline RigidBox step_obstacle(double x_m, double height_m,
                                            double width_m = kDefaultStepWidth_m,
                                            double depth_m = kDefaultStepDepth_m) {
  RigidBox box;
  box.x_m = x_m + 0.5 * depth_m;
  box.y_m = 0.0;
  box.z_m = 0.5 * (height_m - kStepBuriedDepth_m);
  box.length_m = depth_m;
  box.width_m = width_m;
  box.height_m = height_m + kStepBuriedDepth_m;
  box.yaw_rad = 0.0;
  return box;
}

}  // namespace roverlab::terrain
