// The simulator's world: simple geometric primitives (oriented boxes, vertical cylinders, vertical
// ellipsoids) on a height-field ground, with procedural textures, generated deterministically
// around a trajectory. Both sensors ray-cast against this one world.
//
// Frame W (see trajectory.hpp): x, y horizontal, z up, metres. Spatial index: a uniform grid of
// 4 m square cells over the xy bounding box; each cell lists the primitives and road segments
// that overlap it and holds the ground heights at its four corners (two triangles per cell):
//
//     (ix, iy+1) h01 +-------+ h11          rays walk the cells in order (2D DDA); a cell is skipped
//                    |     / |              when the ray passes above everything in it, and the walk
//                    |  B /  |              stops at the first cell whose exit lies beyond the
//                    |   / A |              nearest hit found so far
//        (ix, iy) h00 +-------+ h10
//
// Roads are polylines of 2 m segments (the driven path, smoothed, and side streets), each with a
// lateral profile (lanes, markings, curbs, sidewalks) chosen by the scene type: urban, suburban,
// rural (open) or highway (open; chosen where the vehicle drives faster than 16 m/s).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace fusion::sim {

struct Trajectory;

enum class SceneType : std::uint8_t { urban, suburban, rural, highway };
const char* scene_name(SceneType scene);

// What a surface is made of; decides its texture (camera) and reflectance (laser).
enum class Surface : std::uint8_t {
  facade, house, roof, trunk, foliage, pole, lamp, car_body, car_cabin, curb, guard_rail, hedge, sign, forest,
  // ground only
  asphalt, marking, sidewalk, gravel, grass, dirt
};

struct Style {
  Surface surface = Surface::facade;
  std::uint8_t variant = 0;       // texture family within the surface (brick, plaster, ...)
  std::uint32_t seed = 0;         // texture seed
  float color[3] = {0.5f, 0.5f, 0.5f};  // linear albedo
  float reflectance = 0.3f;       // laser (905 nm) reflectance, 0..1
  float param[4] = {0, 0, 0, 0};  // facade: floor height, window spacing, window width fraction, window height
};

enum class Shape : std::uint8_t { box, cylinder, ellipsoid };

struct Primitive {
  Shape shape = Shape::box;
  std::uint32_t style = 0;
  double cx = 0, cy = 0;  // centre in W (x, y)
  double z0 = 0, z1 = 0;  // bottom and top (an ellipsoid spans them vertically)
  double hx = 0, hy = 0;  // box half extents along its own x and y axes; radius in hx otherwise
  double cos_yaw = 1, sin_yaw = 0;  // box: its x axis is (cos_yaw, sin_yaw) in W
  double zref = 0;        // street level for textures (facades count floors from here)
};

struct Ray {
  Eigen::Vector3d o, d;  // origin and unit direction, W
};

inline constexpr std::int32_t kGroundHit = -2;

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  std::int32_t prim = -1;  // primitive index, kGroundHit, or -1 for none
  int face = 0;            // box: 0 -x, 1 +x, 2 -y, 3 +y, 4 bottom, 5 top; cylinder: 0 side, 5 top
  Eigen::Vector3d n = Eigen::Vector3d::UnitZ();  // unit geometric normal
  bool hit() const { return prim != -1; }
};

struct RoadSegment {
  double x0 = 0, y0 = 0;   // start, W
  double dx = 1, dy = 0;   // unit direction
  double length = 0;       // m
  double s0 = 0;           // arc length of the start along its road
  SceneType scene = SceneType::urban;
  std::uint8_t profile = 0;  // index into road_profiles()
  std::uint32_t road = 0;    // 0: the driven road; 1, 2, ...: side streets
};

// Lateral layout of a road, offsets in metres from its reference line (positive to the left).
// The vehicle drives along the reference line of road 0 (in its lane, right-hand traffic).
struct RoadMarking {
  double offset, half_width, dash, gap;  // dash == 0: solid
};
struct RoadProfile {
  double asphalt[2][2];      // up to two carriageways [lo, hi]; the second is empty when lo >= hi
  double driving_lo, driving_hi;  // lanes: parked cars and every object stay out
  double verge_lo, verge_hi;      // outer edge of sidewalks / gravel shoulders
  double keep_lo, keep_hi;        // buildings, trees and other large objects stay out
  Surface verge;                  // sidewalk or gravel
  bool curbs;
  double parking[2];              // centres of the parking lanes (right, left), NaN for none
  RoadMarking markings[8];
  int marking_count;
  double guard_rails[2];          // lateral offsets of guard rails, NaN for none
};
const RoadProfile& road_profile(std::uint8_t index);
std::uint8_t profile_for(SceneType scene);
inline constexpr std::uint8_t kSideStreetProfile = 4;

// Lighting and sky, fixed per world.
struct Environment {
  Eigen::Vector3d sun = Eigen::Vector3d(0.5, 0.3, 0.8).normalized();  // unit, towards the sun
  double sun_intensity = 2.4;
  double cloud_cover = 0.3;   // 0 clear .. 1 overcast
  double haze_distance = 700; // m, extinction length of the aerial perspective
  std::uint32_t cloud_seed = 1;
};

// What the ground is at a point: surface plus the road coordinates used by its texture.
struct GroundSample {
  Surface surface = Surface::grass;
  SceneType scene = SceneType::rural;
  double s = 0, l = 0;       // arc length and lateral offset on the nearest road (when near one)
  double marking = 0;        // coverage of a lane marking, 0..1 (already filtered by footprint)
};

struct WorldStats {
  std::size_t primitives = 0, styles = 0, road_segments = 0, cells_x = 0, cells_y = 0;
  std::size_t buildings = 0, trees = 0, poles = 0, cars = 0, curbs = 0, rails = 0;
  double road_length[4] = {0, 0, 0, 0};  // m of driven road per scene type
};

class World {
 public:
  static constexpr double kCell = 4.0;  // grid cell, m

  // The world around a trajectory, deterministic in `seed`.
  static World around(const Trajectory& trajectory, std::uint64_t seed);
  // A flat world (ground at `ground_z`) over the square |x|, |y| <= half_extent, without roads
  // or objects; add primitives, then call build_index(). For tests and geometry checks.
  static World flat(double half_extent, double ground_z);

  std::uint32_t add_style(const Style& style);
  void add_box(double cx, double cy, double yaw, double half_x, double half_y, double z0, double z1, std::uint32_t style);
  void add_cylinder(double cx, double cy, double radius, double z0, double z1, std::uint32_t style);
  void add_ellipsoid(double cx, double cy, double cz, double radius, double half_height, std::uint32_t style);
  void build_index();

  // Nearest hit along the ray within (0, t_max]; with_ground = false ignores the ground.
  bool trace(const Ray& ray, double t_max, Hit& hit, bool with_ground = true) const;
  // True when any primitive (not the ground) lies on the ray within (0, t_max]: shadow rays.
  bool occluded(const Ray& ray, double t_max) const;
  // The same answer as trace() without the grid: every primitive and every ground triangle under
  // the ray's bounding box. Slow; for tests of the index.
  bool trace_reference(const Ray& ray, double t_max, Hit& hit, bool with_ground = true) const;

  double ground_height(double x, double y) const;
  GroundSample ground_at(double x, double y, double footprint_lateral, double footprint_long) const;

  // Whether a ground point lies inside the zone of any road; margin widens the zone (m).
  enum class Zone { asphalt, driving, keep };
  bool in_road_zone(double x, double y, Zone zone, double margin) const;

  const std::vector<Primitive>& primitives() const { return prims_; }
  const std::vector<Style>& styles() const { return styles_; }
  const std::vector<RoadSegment>& road_segments() const { return roads_; }
  const Environment& environment() const { return env_; }
  Environment& environment() { return env_; }
  const WorldStats& stats() const { return stats_; }
  SceneType scene_at(double x, double y) const;  // scene type of the nearest road, or of the region

 private:
  friend struct WorldBuilder;
  void init_grid(double min_x, double min_y, double max_x, double max_y);
  void index_roads();
  bool trace_impl(const Ray& ray, double t_max, Hit& hit, bool with_ground, bool any_hit) const;
  double height_at_vertex(long ix, long iy) const;

  std::vector<Primitive> prims_;
  std::vector<Style> styles_;
  std::vector<RoadSegment> roads_;
  Environment env_;
  WorldStats stats_;
  std::uint32_t region_seed_ = 1;

  // Grid: nx_ * ny_ cells of kCell metres from (origin_x_, origin_y_).
  double origin_x_ = 0, origin_y_ = 0;
  long nx_ = 0, ny_ = 0;
  std::vector<float> heights_;                 // [(ny_+1)][(nx_+1)] ground height at cell corners
  std::vector<float> cell_ground_max_;         // [ny_][nx_]
  std::vector<float> cell_prim_top_;           // [ny_][nx_] highest primitive top, -inf when empty
  std::vector<std::uint32_t> cell_prim_start_, cell_prims_;  // CSR lists
  std::vector<std::uint32_t> cell_road_start_, cell_roads_;
  // Blocks of kBlock x kBlock cells with the highest point in them: rays above a block skip it.
  static constexpr long kBlock = 8;
  long nbx_ = 0, nby_ = 0;
  std::vector<float> block_top_;               // [nby_][nbx_]
  double z_top_ = 0;                           // highest point of anything in the world
};

}  // namespace fusion::sim
