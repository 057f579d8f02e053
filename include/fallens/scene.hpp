#pragma once
// A validated scene: plain values describing one experiment (paper II B 3, DESIGN 1).
// Parsing and validation live at the edge (scene_yaml); the engine only reads this struct.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "fallens/contact.hpp"
#include "fallens/measurement_spec.hpp"
#include "fallens/wall_friction_map.hpp"

namespace fallens {

struct ParticleSpec {
  double diameter = 1.5e-3;  // m (the paper's aluminium beads)
  double density = 2700.0;   // kg/m^3; sets the mass unit only
  int64_t count = 1562;      // N, filled row by row on the lattice
  friend bool operator==(const ParticleSpec&, const ParticleSpec&) = default;
};

struct ProtocolSpec {
  double lattice_spacing = 1.01;  // s in units of d (paper: 1.01)
  double v0 = 0.06;               // m/s, velocity components uniform in [-v0, v0]
  double t_relax = 0.05;          // s, relaxation from -t_r to 0 on the piston
  double t_end = 0.1;             // s, end of the fall
  bool remove_piston = true;      // false keeps the piston after t = 0 (a pile at rest)
  // m/s; > 0 rescales every velocity at t = 0 to this rms speed sqrt(<v^2>), the paper's
  // v(t = 0) ~ 0.05 m/s (Fig. 3b). The elastic relaxation cannot reach it by itself: the
  // s = 1.01 d lattice settles under gravity and the released potential energy heats the pile
  // to 0.07-0.09 m/s whatever v0. 0 leaves the relaxed velocities as they are.
  double v_rms_at_removal = 0.0;
  uint64_t seed = 1;
  friend bool operator==(const ProtocolSpec&, const ProtocolSpec&) = default;
};

// Protection against inelastic collapse and the watchdog limits.
struct StabilitySpec {
  double t_c = 1e-6;                  // s, TC model duration (Luding & McNamara 1998); 0 = off
  double overlap_tolerance = 1e-6;    // largest overlap allowed, in units of d
  double max_rate_per_particle = 1e6; // events per particle per time_unit() before a runaway
  int64_t max_events = 0;             // 0 = no limit
  friend bool operator==(const StabilitySpec&, const StabilitySpec&) = default;
};

struct Scene {
  std::string name = "scene";
  ParticleSpec particles;
  double width = 20.2 * 1.5e-3;  // L in m
  double gravity = 9.81;         // m/s^2
  ContactCoefficients pair{0.99, 0.5, 0.2};
  WallFrictionMap left_wall{ContactCoefficients{0.98, 1.0, 0.2}};
  WallFrictionMap right_wall{ContactCoefficients{0.98, 1.0, 0.2}};
  ContactCoefficients piston = kElasticSmooth;  // used after t = 0 only if the piston stays
  ProtocolSpec protocol;
  StabilitySpec stability;
  MeasurementSpec measure;  // read by the run layer, never by the engine

  [[nodiscard]] double radius() const { return 0.5 * particles.diameter; }
  [[nodiscard]] double mass() const;
  [[nodiscard]] double inertia() const;
  // The natural time unit: the shortest of sqrt(d/g), d / v0 and d / v_rms_at_removal (those
  // that are set), 1 s if none is.
  [[nodiscard]] double time_unit() const;
  friend bool operator==(const Scene&, const Scene&) = default;
};

// Height of one lattice row in m: s sqrt(3)/2, or s when the box is too narrow for odd rows.
[[nodiscard]] double lattice_row_height(const Scene& scene);
// h0 = layers * row height (m), a partly filled top row counted by its fill: the initial pile
// height of S0 and of `_h0` lengths.
[[nodiscard]] double initial_pile_height(const Scene& scene);
// S0 = h0 / L, the aspect ratio of the continuum model (paper Eq. 7).
[[nodiscard]] double initial_aspect_ratio(const Scene& scene);

// The part of the walls a friction map may cover (container frame, m): from as deep as a free
// particle leaving the lattice downwards at v0 falls by t_end, -(g t_end^2/2 + v0 t_end) (0 if
// the piston stays), to h0 + 10 d.
struct WallSpan {
  double lo, hi;
};
[[nodiscard]] WallSpan wall_span(const Scene& scene);

// The wall segments the pressure measurement sums over (WallPressure): fixed to the container,
// edges at multiples of the segment height (segment_layers lattice rows) from the piston top,
// from a diameter below the span's lowest point to a diameter above the initial lattice top.
// The same for every run of a scene, so that ensembles can average them segment by segment.
// Here, not with the observer, so that validation can size the measurement before a run.
struct WallSegments {
  double bottom = 0.0;  // m, lower edge of segment 0
  double height = 0.0;  // m
  size_t count = 0;     // saturates at kMaxWallSegments (validation refuses far fewer)
};
inline constexpr size_t kMaxWallSegments = size_t{1} << 53;
[[nodiscard]] WallSegments wall_segments(const Scene& scene, double segment_layers);

}  // namespace fallens
