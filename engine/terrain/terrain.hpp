// The terrain a rover world queries (a narrow interface, like Chrono's ChTerrain): a base
// plane (slope), an optional height map over it, an optional rut/compaction grid and rigid
// obstacles (docs/model.md §5). Frames: world W (z up against gravity) and terrain frame T
// (docs/model.md §1): origin at the world origin, x = the plane's steepest ascent, y = normal x
// ascent, z = the plane normal. Surface heights are along the plane normal (T z).
//
// Each rover world owns its own copy of a Terrain (the rut grid is mutable state); copies share
// nothing, so worlds on different threads never touch the same terrain.
#pragma once

#include <optional>
#include <vector>

#include <Eigen/Core>

#include "engine/terrain/height_map.hpp"
#include "engine/terrain/obstacle.hpp"
#include "engine/terrain/plane.hpp"
#include "engine/terrain/rut_grid.hpp"
#include "engine/terramechanics/effects.hpp"
#include "engine/terramechanics/wheel_soil.hpp"

namespace roverlab::terrain {

/// Everything on top of the base plane; every member optional.
struct TerrainFeatures {
  /// Heights above the base plane (absent: the plane itself).
  std::optional<HeightMap> height_map;
  /// Rut/compaction grid (absent: every wheel meets virgin soil, nothing is recorded).
  std::optional<RutGridSpec> rut_grid;
  /// Rigid obstacles for the rover world's collision (the soil surface ignores them).
  std::vector<RigidBox> obstacles;

  /// Every violated requirement of the parts, one message each (empty: valid).
  [[nodiscard]] std::vector<std::string> validate() const;
};

/// The soil surface at one terrain-frame point (x, y).
struct SurfacePoint {
  /// Surface height above the base plane along its normal [m]: height-map height minus the
  /// committed rut depth of the cell.
  double height_m = 0.0;
  /// Unit surface normal (up), world axes: the height-map normal (-dh/dx, -dh/dy, 1) tilted
  /// with the plane; the plane normal without a height map. Ruts do not tilt it.
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
  /// Committed soil memory of the rut cell (virgin without a rut grid or outside it).
  terramechanics::SoilMemory memory{};
};

class Terrain {
 public:
  /// A level plane without features.
  Terrain() : Terrain(Plane{}) {}
  /// From a plane (implicit: a Plane converts to a Terrain), optional features and the
  /// multipass parameters the rut grid commits with (MultipassEffect; its `enabled` flag is
  /// not read here: the grid records ruts whenever it exists, the wheel–soil law uses the
  /// memory only with multipass on). Throws std::invalid_argument if the slope is outside
  /// [0, pi/2), the heading is not finite or features.validate() is not empty.
  Terrain(const Plane& plane, TerrainFeatures features = {},  // NOLINT(google-explicit-constructor)
          const terramechanics::MultipassEffect& multipass = {});

  [[nodiscard]] const Plane& plane() const { return plane_; }
  [[nodiscard]] const TerrainFeatures& features() const { return features_; }
  [[nodiscard]] const terramechanics::MultipassEffect& multipass() const { return multipass_; }

  /// Rotation from terrain to world axes: columns are T's x, y, z axes in world axes.
  [[nodiscard]] const Eigen::Matrix3d& rotation_to_world() const { return terrain_to_world_; }
  /// A world point [m] in the terrain frame (T shares W's origin, so directions transform alike).
  [[nodiscard]] Eigen::Vector3d to_terrain(const Eigen::Vector3d& world) const {
    return terrain_to_world_.transpose() * world;
  }
  /// A terrain-frame point [m] in world coordinates.
  [[nodiscard]] Eigen::Vector3d to_world(const Eigen::Vector3d& terrain_point) const {
    return terrain_to_world_ * terrain_point;
  }
  /// Unit plane normal (T z) and steepest ascent (T x), world axes.
  [[nodiscard]] Eigen::Vector3d plane_normal() const { return terrain_to_world_.col(2); }
  [[nodiscard]] Eigen::Vector3d ascent() const { return terrain_to_world_.col(0); }

  /// The soil surface at terrain-frame (x_m, y_m) [m].
  [[nodiscard]] SurfacePoint surface(double x_m, double y_m) const;
  /// Height of a world point [m] above the soil surface below it, along the plane normal
  /// (terrain z minus surface(x, y).height_m); negative below the surface.
  [[nodiscard]] double height_above_surface(const Eigen::Vector3d& world_point_m) const;

  /// Forward to RutGrid::record_contact / lift_off / lift_off_all (terrain-frame x, y [m] and
  /// heading in the terrain x–y plane [rad]); no-ops without a rut grid.
  void record_contact(int wheel_id, double x_m, double y_m, double heading_rad, double width_m,
                      double length_m, double sinkage_m);
  void lift_off(int wheel_id);
  void lift_off_all();
  [[nodiscard]] bool has_rut_grid() const { return rut_grid_.has_value(); }
  /// The rut grid, or nullptr without one.
  [[nodiscard]] const RutGrid* rut_grid() const { return rut_grid_ ? &*rut_grid_ : nullptr; }
  [[nodiscard]] const std::vector<RigidBox>& obstacles() const { return features_.obstacles; }

 private:
  Plane plane_;
  TerrainFeatures features_;
  terramechanics::MultipassEffect multipass_;
  Eigen::Matrix3d terrain_to_world_;
  std::optional<RutGrid> rut_grid_;
};

}  // namespace roverlab::terrain
