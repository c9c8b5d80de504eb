# Tests of engine/terrain: the plane, the bilinear height map, the rut grid's commit rule, the
# Terrain queries and frames, the JSON reader and writer; and, in its own executable (it replaces operator new), the rut grid's steady-state
# stepping allocating nothing.
roverlab_add_test(terrain_test
  SOURCES plane_test.cpp height_map_test.cpp rut_grid_test.cpp terrain_test.cpp
          terrain_json_test.cpp
  LIBS roverlab_terrain)
roverlab_add_test(terrain_allocation_test
  SOURCES rut_grid_allocation_test.cpp
  LIBS roverlab_terrain)
