#pragma once
// The small pile most engine and measurement tests run: N particles on the paper's s = 1.01 d
// lattice in a box width_d wide (10.1 d holds rows of 10 and 9, so 300 particles make about
// 32 rows, S0 ~ 2.8), relaxed on the piston from -t_relax to 0, then falling to t_end; the
// paper's coefficients otherwise (the Scene defaults).
#include <cstdint>

#include "fallens/scene.hpp"

inline fallens::Scene small_pile_scene(int64_t count, double t_relax, double t_end, double width_d = 10.1) {
  fallens::Scene s;
  s.particles.count = count;
  s.width = width_d * s.particles.diameter;
  s.protocol.t_relax = t_relax;
  s.protocol.t_end = t_end;
  return s;
}
