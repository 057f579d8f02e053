#include "fallens/scene.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "fallens/collision_rule.hpp"
#include "fallens/initial_state.hpp"

namespace fallens {

double Scene::mass() const {
  const double d = particles.diameter;
  return particles.density * M_PI * d * d * d / 6.0;
}
double Scene::inertia() const { return kInertiaFactor * mass() * radius() * radius(); }
double Scene::time_unit() const {
  // The fastest of the scene's scales. The watchdog's event-rate limit is per time unit, so a
  // unit set by gravity alone stopped a fast gas under weak or no gravity as a runaway. A
  // faster unit only loosens the limit by a constant factor, while a real runaway's rate
  // grows without bound.
  const double d = particles.diameter;
  constexpr double kNone = std::numeric_limits<double>::infinity();
  double unit = gravity > 0.0 ? std::sqrt(d / gravity) : kNone;
  for (double speed : {protocol.v0, protocol.v_rms_at_removal})
    if (speed > 0.0) unit = std::min(unit, d / speed);
  return unit < kNone ? unit : 1.0;
}

double lattice_row_height(const Scene& scene) {
  const double d = scene.particles.diameter, s = scene.protocol.lattice_spacing * d;
  // The same rule build_initial_state follows: without room for shifted rows, columns.
  const bool columns = lattice_rows(scene.width, d, scene.protocol.lattice_spacing).odd == 0;
  return columns ? s : s * std::sqrt(3.0) / 2.0;
}

double initial_pile_height(const Scene& scene) {
  const double d = scene.particles.diameter, sp = scene.protocol.lattice_spacing;
  const int64_t layers = lattice_layers(scene.width, d, sp, scene.particles.count);
  if (layers == 0) return 0.0;
  // A partly filled top row counts by its fill: the paper's N = 1562 is "80 layers" (II B 3),
  // 80 rows and 2 particles of the 81st, h0 = 80.1 rows (S0 = 3.47), not 81 (3.51).
  const int64_t below = lattice_count(scene.width, d, sp, layers - 1);
  const int64_t top_row = lattice_count(scene.width, d, sp, layers) - below;
  const double fill = static_cast<double>(scene.particles.count - below) / static_cast<double>(top_row);
  return (static_cast<double>(layers - 1) + fill) * lattice_row_height(scene);
}

double initial_aspect_ratio(const Scene& scene) { return initial_pile_height(scene) / scene.width; }

WallSpan wall_span(const Scene& scene) {
  const double t = std::max(scene.protocol.t_end, 0.0);
  // About as deep as a particle leaving the lattice downwards at v0 falls freely; a piston that
  // stays keeps every particle above its top. Not a strict bound: relaxed speeds exceed v0 and
  // collisions push rain down faster (2 d deeper by t = 0.08 s in the paper's scene). Wall
  // contacts below it are rare, since rain keeps off the walls: those below the lowest pressure
  // segment (lo - d, rounded down to a segment) count in the total series only (measured: 1e-16
  // of the total there), and those below lo get a friction map's base coefficients.
  const double lo = scene.protocol.remove_piston
                        ? -(0.5 * scene.gravity * t * t + scene.protocol.v0 * t)
                        : 0.0;
  return {lo, initial_pile_height(scene) + 10.0 * scene.particles.diameter};
}

WallSegments wall_segments(const Scene& scene, double segment_layers) {
  const double d = scene.particles.diameter, a = 0.5 * d;
  const double s = scene.protocol.lattice_spacing * d;
  const double row_height = lattice_row_height(scene);
  const auto layers = lattice_layers(scene.width, d, scene.protocol.lattice_spacing, scene.particles.count);
  const double lattice_top = a + 0.5 * (s - d) + static_cast<double>(std::max<int64_t>(layers - 1, 0)) * row_height + a;
  const double lowest = wall_span(scene).lo - d;
  WallSegments w;
  w.height = segment_layers * row_height;
  if (!(w.height > 0.0)) return w;
  const double k_lo = std::floor(lowest / w.height), k_hi = std::ceil((lattice_top + d) / w.height);
  w.bottom = k_lo * w.height;
  // A fall of astronomical depth (or an infinite one) must not overflow the cast.
  const double count = k_hi - k_lo;
  w.count = count < static_cast<double>(kMaxWallSegments) ? static_cast<size_t>(count) : kMaxWallSegments;
  return w;
}

}  // namespace fallens
