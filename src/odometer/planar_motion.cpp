// Ground-truth planar motion and the docs/spec.md §7 integration (see planar_motion.hpp).
#include "fusion/odometer/planar_motion.hpp"

#include <cmath>

#include "fusion/model/ordinal.hpp"

namespace fusion {

PlanarMotion planar_motion(const Pose& rel) {
  return PlanarMotion{std::hypot(rel.t(0), rel.t(2)), std::atan2(rel.r(0, 2), rel.r(2, 2))};
}

std::vector<PlanarMotion> ground_truth_motions(std::span<const Pose> poses) {
  std::vector<PlanarMotion> motions;
  if (poses.size() < 2) return motions;
  motions.reserve(poses.size() - 1);
  for (std::size_t i = 1; i < poses.size(); ++i) motions.push_back(planar_motion(relative(poses[i - 1], poses[i])));
  return motions;
}

MotionClasses motion_classes(const PlanarMotion& motion, const OrdinalBins& translation, const OrdinalBins& rotation) {
  return MotionClasses{ordinal_class(translation, motion.delta_d), ordinal_class(rotation, motion.delta_theta)};
}

Pose PlanarIntegrator::step(const PlanarMotion& motion) {
  const double chord = theta_ + 0.5 * motion.delta_theta;  // direction of travel: along the chord
  x_ += motion.delta_d * std::sin(chord);
  z_ += motion.delta_d * std::cos(chord);
  theta_ += motion.delta_theta;
  return pose();
}

std::vector<Pose> integrate_motions(std::span<const PlanarMotion> motions) {
  std::vector<Pose> poses;
  poses.reserve(motions.size() + 1);
  PlanarIntegrator integrator;
  poses.push_back(integrator.pose());
  for (const PlanarMotion& m : motions) poses.push_back(integrator.step(m));
  return poses;
}

}  // namespace fusion
