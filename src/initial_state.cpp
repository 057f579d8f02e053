#include "fallens/initial_state.hpp"


#include <Random123/philox.h>

#include <algorithm>

#include <cmath>
#include <stdexcept>

namespace fallens {

double philox_uniform(uint64_t seed, RandomStream stream, uint64_t counter, unsigned lane) {
  using Rng = r123::Philox4x64;
  const Rng::key_type key = {{seed, static_cast<uint64_t>(stream)}};
  const Rng::ctr_type ctr = {{counter, 0, 0, 0}};
  const Rng::ctr_type r = Rng()(ctr, key);
  return static_cast<double>(r[lane & 3u] >> 11) * 0x1.0p-53;  // 53 random bits in [0, 1)
}

// Rows start a gap delta = (s - d)/2 from the left wall (the same gap the lowest row keeps from
// the piston); odd rows are shifted by s/2. A tiny slack keeps a row that fits exactly
// (s = d, L = n d) from losing its last particle to round-off.
static double wall_gap(double width, double diameter, double spacing) {
  return std::min(0.5 * (spacing - 1.0) * diameter, 0.5 * (width - diameter));
}

LatticeRows lattice_rows(double width, double diameter, double spacing) {
  const double s = spacing * diameter;
  const double room = width - diameter - 2.0 * wall_gap(width, diameter, spacing);
  const double slack = 1e-9 * diameter;
  const auto fit = [&](double offset) -> int64_t {
    if (room + slack < offset) return 0;
    return static_cast<int64_t>(std::floor((room - offset + slack) / s)) + 1;
  };
  return {fit(0.0), fit(0.5 * s)};
}

int64_t lattice_layers(double width, double diameter, double spacing, int64_t count) {
  const auto rows = lattice_rows(width, diameter, spacing);
  if (rows.even <= 0) return 0;
  int64_t layers = 0, placed = 0;
  while (placed < count) {
    const int64_t in_row = (layers % 2 == 0 || rows.odd == 0) ? rows.even : rows.odd;
    placed += in_row;
    ++layers;
  }
  return layers;
}

int64_t lattice_count(double width, double diameter, double spacing, int64_t layers) {
  const auto rows = lattice_rows(width, diameter, spacing);
  int64_t n = 0;
  for (int64_t k = 0; k < layers; ++k) n += (k % 2 == 0 || rows.odd == 0) ? rows.even : rows.odd;
  return n;
}

ParticleArrays build_initial_state(const Scene& scene) {
  const double d = scene.particles.diameter, a = 0.5 * d;
  const double s = scene.protocol.lattice_spacing * d;
  const auto rows = lattice_rows(scene.width, d, scene.protocol.lattice_spacing);
  if (rows.even <= 0) throw std::invalid_argument("the box is narrower than one particle");
  const int64_t n = scene.particles.count;
  ParticleArrays p;
  p.x.reserve(n);
  p.y.reserve(n);
  // Without room for shifted rows the particles stack in straight columns at spacing s.
  const bool columns = rows.odd == 0;
  const double row_height = columns ? s : s * std::sqrt(3.0) / 2.0;
  const double gap = wall_gap(scene.width, d, scene.protocol.lattice_spacing);
  // The lattice is centred: a width that is not a whole number of spacings leaves room beside
  // the last particle of the longest row, split between the two walls so that neither side is
  // packed tighter. Widths that fit whole spacings (the paper's 20.2 d) leave none, and a
  // round-off remainder moves nothing.
  const double last_even = a + gap + static_cast<double>(rows.even - 1) * s;
  const double last_odd = columns ? last_even : a + gap + 0.5 * s + static_cast<double>(rows.odd - 1) * s;
  const double room_beyond = (scene.width - a - std::max(last_even, last_odd)) - gap;
  const double centring = room_beyond > 1e-9 * d ? 0.5 * room_beyond : 0.0;
  const double x0 = a + gap + centring, y0 = a + 0.5 * (s - d);
  for (int64_t row = 0; static_cast<int64_t>(p.x.size()) < n; ++row) {
    const bool odd = !columns && row % 2 == 1;
    const int64_t in_row = odd ? rows.odd : rows.even;
    for (int64_t k = 0; k < in_row && static_cast<int64_t>(p.x.size()) < n; ++k) {
      p.x.push_back(std::min(x0 + (odd ? 0.5 * s : 0.0) + static_cast<double>(k) * s, scene.width - a));
      p.y.push_back(y0 + static_cast<double>(row) * row_height);
    }
  }
  p.vx.resize(n);
  p.vy.resize(n);
  p.w.assign(n, 0.0);
  const double v0 = scene.protocol.v0;
  for (int64_t i = 0; i < n; ++i) {
    const auto c = static_cast<uint64_t>(i);
    p.vx[i] = v0 * (2.0 * philox_uniform(scene.protocol.seed, RandomStream::kInitialVelocities, c, 0) - 1.0);
    p.vy[i] = v0 * (2.0 * philox_uniform(scene.protocol.seed, RandomStream::kInitialVelocities, c, 1) - 1.0);
  }
  return p;
}

}  // namespace fallens
