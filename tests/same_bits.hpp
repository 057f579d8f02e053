#pragma once
// Bit-for-bit comparisons for the reproducibility tests: a run depends on its seed and scene
// alone, and observers or stops change nothing, to the last bit (not within a tolerance).
#include <gtest/gtest.h>

#include <cstring>
#include <vector>

#include "fallens/engine.hpp"

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0;
}

inline bool same_bits(double a, double b) { return std::memcmp(&a, &b, sizeof(double)) == 0; }

// Positions, velocities and spins of two states (a Snapshot or ParticleArrays).
template <class State>
void expect_same_state(const State& a, const State& b) {
  EXPECT_TRUE(same_bits(a.x, b.x));
  EXPECT_TRUE(same_bits(a.y, b.y));
  EXPECT_TRUE(same_bits(a.vx, b.vx));
  EXPECT_TRUE(same_bits(a.vy, b.vy));
  EXPECT_TRUE(same_bits(a.w, b.w));
}

inline void expect_same_counters(const fallens::EngineCounters& a, const fallens::EngineCounters& b) {
  EXPECT_EQ(a.pair_collisions, b.pair_collisions);
  EXPECT_EQ(a.wall_collisions, b.wall_collisions);
  EXPECT_EQ(a.piston_collisions, b.piston_collisions);
  EXPECT_EQ(a.shell_crossings, b.shell_crossings);
  EXPECT_EQ(a.stale_events, b.stale_events);
  EXPECT_EQ(a.tc_collisions, b.tc_collisions);
  EXPECT_TRUE(same_bits(a.energy_dissipated, b.energy_dissipated));
  EXPECT_TRUE(same_bits(a.max_overlap, b.max_overlap));
}
