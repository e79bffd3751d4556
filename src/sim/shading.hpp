// Surface appearance shared by the camera and the laser (private to src/sim): procedural textures
// (albedo, in linear RGB), laser reflectance at 905 nm, how glassy a point is (windows, paint),
// whether it is foliage (the laser scatters inside crowns), and the sky.
#pragma once

#include <Eigen/Core>

#include "fusion/sim/world.hpp"

namespace fusion::sim {

struct SurfacePoint {
  Eigen::Vector3d albedo = Eigen::Vector3d::Constant(0.5);  // linear RGB
  double reflectance = 0.3;  // laser
  double glass = 0.0;        // 0..1, weight of the mirror (sky) reflection; glass also loses laser returns
  bool foliage = false;
};

// Appearance at the hit point of `ray`; `footprint` is the pixel footprint in metres at the hit
// (lateral and along the view direction on the surface), 0 for the laser (no filtering).
SurfacePoint shade_surface(const World& world, const Ray& ray, const Hit& hit, double footprint_lateral,
                           double footprint_long);

// Sky radiance (linear RGB) seen along unit direction d; `pixel_angle` (rad) band-limits clouds.
Eigen::Vector3d sky_radiance(const Environment& env, const Eigen::Vector3d& d, double pixel_angle);

// Colour of the aerial perspective (haze) towards direction d.
Eigen::Vector3d haze_color(const Environment& env, const Eigen::Vector3d& d);

}  // namespace fusion::sim
