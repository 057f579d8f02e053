#include "fallens/scene.hpp"

#include <cmath>

#include "fallens/collision_rule.hpp"
#include "fallens/initial_state.hpp"

namespace fallens {

double Scene::mass() const {
  const double d = particles.diameter;
  return particles.density * M_PI * d * d * d / 6.0;
}
double Scene::inertia() const { return kInertiaFactor * mass() * radius() * radius(); }
double Scene::time_unit() const {
  if (gravity > 0.0) return std::sqrt(particles.diameter / gravity);
  return protocol.v0 > 0.0 ? particles.diameter / protocol.v0 : 1.0;
}

double lattice_row_height(const Scene& scene) {
  const double d = scene.particles.diameter, s = scene.protocol.lattice_spacing * d;
  // The same rule build_initial_state follows: without room for shifted rows, columns.
  const bool columns = lattice_rows(scene.width, d, scene.protocol.lattice_spacing).odd == 0;
  return columns ? s : s * std::sqrt(3.0) / 2.0;
}

double initial_pile_height(const Scene& scene) {
  const int64_t layers = lattice_layers(scene.width, scene.particles.diameter,
                                        scene.protocol.lattice_spacing, scene.particles.count);
  return static_cast<double>(layers) * lattice_row_height(scene);
}

double initial_aspect_ratio(const Scene& scene) { return initial_pile_height(scene) / scene.width; }

}  // namespace fallens
