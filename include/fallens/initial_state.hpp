#pragma once
// The initial condition of the paper (II B 3): a triangular lattice with spacing s in a box of
// width L, filled row by row with N particles, and velocities uniform in [-v0, v0] drawn from a
// counter-based generator keyed by (seed, stream), so a run depends on its seed alone.
#include <cstdint>
#include <vector>

#include "fallens/scene.hpp"

namespace fallens {

struct ParticleArrays {
  std::vector<double> x, y, vx, vy, w;
  [[nodiscard]] size_t size() const { return x.size(); }
};

// Named random streams: one per use, so adding a use never shifts another's numbers.
enum class RandomStream : uint64_t { kInitialVelocities = 1, kWallHeterogeneity = 2 };

// Uniform deviate in [0, 1) for (seed, stream, counter): Philox4x64-10, one value per call.
double philox_uniform(uint64_t seed, RandomStream stream, uint64_t counter, unsigned lane = 0);

// Particles per row for even and odd rows (odd rows shifted by s/2 to the right of even ones).
struct LatticeRows { int64_t even, odd; };
LatticeRows lattice_rows(double width, double diameter, double spacing);
// Layers needed to hold `count` particles.
int64_t lattice_layers(double width, double diameter, double spacing, int64_t count);
// Count that fills exactly `layers` rows.
int64_t lattice_count(double width, double diameter, double spacing, int64_t layers);

// Positions on the lattice (the lowest row touches the piston y = 0 within (s - d)/2, the
// lattice centred between the walls), zero spin, random velocities. Throws
// std::invalid_argument if a row holds no particle.
ParticleArrays build_initial_state(const Scene& scene);

}  // namespace fallens
