#include "fallens/pair_search.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <random>
#include <vector>

#include "fallens/predictors.hpp"

using namespace fallens;

namespace {

constexpr int kStride = 8;  // the engine's particle record: x, y, vx, vy, t, then three more

struct Scene {
  std::vector<double> records;
  std::vector<int32_t> ids;
  FlightState self{};
};

// A particle at the origin and `count` neighbours around it at distances 1..1.6 (sigma = 1),
// each with its own time stamp, random velocities, and gravity acting on everyone.
// With `touching_first`, the first candidate overlaps by round-off at time 1 (r = 1 - 1e-12).
Scene random_scene(std::mt19937_64& rng, int count, double gravity, bool touching_first = false) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Scene s;
  s.self = FlightState{0.0, 0.0, 2.0 * u(rng) - 1.0, 2.0 * u(rng) - 1.0, 1.0};
  s.records.assign(static_cast<size_t>(count + 3) * kStride, -7.0);  // padding must not be read
  for (int k = 0; k < count; ++k) {
    const double phi = 2.0 * M_PI * u(rng), r = touching_first && k == 0 ? 1.0 - 1e-12 : 1.0 + 0.6 * u(rng);
    const double t_own = 1.0 - 0.2 * u(rng);  // last event up to 0.2 earlier
    const double vx = 2.0 * u(rng) - 1.0, vy = 2.0 * u(rng) - 1.0;
    // Place it at distance r at time 1, then fly it back to its own time.
    const double dt = 1.0 - t_own;
    double* o = &s.records[static_cast<size_t>(k + 2) * kStride];
    o[0] = r * std::cos(phi) - vx * dt;
    o[1] = r * std::sin(phi) - (vy + 0.5 * gravity * dt) * dt;
    o[2] = vx;
    o[3] = vy + gravity * dt;
    o[4] = t_own;
    s.ids.push_back(k + 2);
  }
  return s;
}

// The reference: time_to_pair_contact on each candidate at the common time, first minimum wins.
int32_t brute_force(const Scene& s, double gravity, double& best) {
  int32_t winner = -1;
  for (int32_t k = 0; k < static_cast<int32_t>(s.ids.size()); ++k) {
    const double* o = &s.records[static_cast<size_t>(s.ids[k]) * kStride];
    const double dt = s.self.t - o[4];
    const double ox = o[0] + o[2] * dt, oy = o[1] + (o[3] - 0.5 * gravity * dt) * dt;
    const double t = time_to_pair_contact(s.self.x - ox, s.self.y - oy, s.self.vx - o[2],
                                          s.self.vy - (o[3] - gravity * dt), 1.0);
    if (t < best) {
      best = t;
      winner = k;
    }
  }
  return winner;
}

// Every form this build has.
std::vector<decltype(&earliest_pair_contact_scalar)> forms() {
  std::vector<decltype(&earliest_pair_contact_scalar)> f{&earliest_pair_contact_scalar};
#if defined(__AVX2__) && defined(__FMA__)
  f.push_back(&earliest_pair_contact_avx2);
#endif
  return f;
}

}  // namespace

TEST(PairSearch, ScalarAgreesWithThePairPredictor) {
  std::mt19937_64 rng(11);
  int found = 0, missed = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int count = 1 + trial % 15;
    const Scene s = random_scene(rng, count, 9.81);
    const double best_in = trial % 3 == 0 ? 0.05 : kNever;
    double best_ref = best_in, best = best_in;
    const int32_t ref = brute_force(s, 9.81, best_ref);
    const int32_t got =
        earliest_pair_contact_scalar(s.self, s.records.data(), kStride, s.ids.data(), count, 9.81, 1.0, 0.0, best);
    ASSERT_EQ(got, ref) << "trial " << trial;
    if (ref >= 0) {
      ++found;
      EXPECT_NEAR(best, best_ref, 1e-12 * best_ref + 1e-15) << "trial " << trial;
    } else {
      // Nothing before the earliest event so far: the bound is left as it came in, bit for bit.
      EXPECT_EQ(std::memcmp(&best, &best_in, sizeof(double)), 0) << "trial " << trial << ": " << best;
      ++missed;
    }
  }
  EXPECT_GT(found, 5000);  // most trials have a contact to find
  EXPECT_GT(missed, 1000);  // and many have none, with either bound
}

TEST(PairSearch, FirstOfEqualTimesWins) {
  std::mt19937_64 rng(5);
  Scene s = random_scene(rng, 4, 0.0);
  s.self.vx = 1.0;
  s.self.vy = 0.0;
  // Candidates 1 and 3 are the same particle: equal times, and the earlier entry must win.
  double* o = &s.records[static_cast<size_t>(s.ids[1]) * kStride];
  o[0] = 2.0; o[1] = 0.0; o[2] = 0.0; o[3] = 0.0; o[4] = 1.0;
  s.ids[3] = s.ids[1];
  for (auto* search : forms()) {
    double best = kNever;
    const int32_t k = search(s.self, s.records.data(), kStride, s.ids.data(), 4, 0.0, 1.0, 0.0, best);
    ASSERT_EQ(k, 1);
    // Head-on from distance 2 at unit speed, sigma = 1: b = -2, c = 3, disc = 4 - 3 = 1, so
    // t = c / (-b + sqrt(disc)) = 3 / 3 = 1; the random candidates 0 and 2 come later or never.
    EXPECT_DOUBLE_EQ(best, 1.0);
  }
}

// The same across blocks of four: the vector form keeps an earliest time per lane and picks
// among the lanes at the end, so the earlier list entry must win whether the twin sits in the
// same lane of a later block (1 and 5) or in a lower lane of it (3 and 4).
TEST(PairSearch, FirstOfEqualTimesWinsAcrossBlocks) {
  for (const auto& [first, twin] : {std::pair{1, 5}, std::pair{3, 4}, std::pair{2, 7}}) {
    std::mt19937_64 rng(11);
    Scene s = random_scene(rng, 8, 0.0);
    s.self.vx = 1.0;
    s.self.vy = 0.0;
    for (int32_t k = 0; k < 8; ++k) {  // everyone else far off and at rest: never
      double* o = &s.records[static_cast<size_t>(s.ids[k]) * kStride];
      o[0] = 100.0 + 10.0 * k; o[1] = 50.0; o[2] = 0.0; o[3] = 0.0; o[4] = 0.0;
    }
    double* o = &s.records[static_cast<size_t>(s.ids[first]) * kStride];
    o[0] = 2.0; o[1] = 0.0; o[2] = 0.0; o[3] = 0.0; o[4] = 1.0;
    s.ids[twin] = s.ids[first];
    for (auto* search : forms()) {
      double best = kNever;
      EXPECT_EQ(search(s.self, s.records.data(), kStride, s.ids.data(), 8, 0.0, 1.0, 0.0, best), first)
          << "entries " << first << " and " << twin;
      EXPECT_DOUBLE_EQ(best, 1.0);  // head-on from 2 at unit speed, sigma = 1 (as above)
    }
  }
}

TEST(PairSearch, TouchingAndApproachingIsNowSeparatingIsNever) {
  std::vector<double> rec(3 * kStride, 0.0);
  double* o = &rec[kStride];
  o[0] = 1.0 - 1e-12;  // overlapping by round-off
  std::vector<int32_t> ids{1};
  for (auto* search : forms()) {
    double best = kNever;
    EXPECT_EQ(search(FlightState{0, 0, 1.0, 0, 0}, rec.data(), kStride, ids.data(), 1, 9.81, 1.0, 0.0, best), 0);
    EXPECT_EQ(best, 0.0);
    best = kNever;
    EXPECT_EQ(search(FlightState{0, 0, -1.0, 0, 0}, rec.data(), kStride, ids.data(), 1, 9.81, 1.0, 0.0, best), -1);
    EXPECT_EQ(best, kNever);
  }
}

// A touching pair approaching at round-off speed (what eps = 0 leaves) does not collide: its
// impulse would be below the velocities' last bit, and recur at the same instant forever.
TEST(PairSearch, TouchingAndApproachingBelowTheRoundOffFloorIsNever) {
  std::vector<double> rec(3 * kStride, 0.0);
  double* o = &rec[kStride];
  o[0] = 1.0 - 1e-12;  // overlapping by round-off
  std::vector<int32_t> ids{1};
  for (auto* search : forms()) {
    double best = kNever;  // b = r.v = -(1 - 1e-12) * 1e-13, above the floor -1e-12
    EXPECT_EQ(search(FlightState{0, 0, 1e-13, 0.3, 0}, rec.data(), kStride, ids.data(), 1, 9.81, 1.0, 1e-12, best), -1);
    EXPECT_EQ(best, kNever);
    best = kNever;  // b = -(1 - 1e-12) * 1e-11, below it
    EXPECT_EQ(search(FlightState{0, 0, 1e-11, 0.3, 0}, rec.data(), kStride, ids.data(), 1, 9.81, 1.0, 1e-12, best), 0);
    EXPECT_EQ(best, 0.0);
  }
  // The scalar predictor draws the same line.
  EXPECT_EQ(time_to_pair_contact(-(1.0 - 1e-12), 0.0, 1e-13, 0.3, 1.0, 1e-12), kNever);
  EXPECT_EQ(time_to_pair_contact(-(1.0 - 1e-12), 0.0, 1e-11, 0.3, 1.0, 1e-12), 0.0);
  // Apart, a slow approach is a contact to come, floor or not: c / (-b + sqrt(b^2 - v^2 c)).
  EXPECT_GT(time_to_pair_contact(-1.5, 0.0, 1e-13, 0.0, 1.0, 1e-12), 0.0);
  EXPECT_LT(time_to_pair_contact(-1.5, 0.0, 1e-13, 0.0, 1.0, 1e-12), kNever);
}

// A vector form against the scalar one on the same random scenes (lists of 1 to 15: one or two
// blocks, partly filled).
void expect_same_as_scalar(decltype(&earliest_pair_contact_scalar) vector_form) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 20000; ++trial) {
    const int count = 1 + trial % 15;
    const double g = trial % 2 ? 9.81 : 0.0;
    const Scene s = random_scene(rng, count, g, trial % 3 == 0);
    double best_s = trial % 4 == 0 ? 0.05 : kNever, best_v = best_s;
    // Every third trial a touching first candidate and a floor that turns the slower half of
    // such approaches away (|b| < 0.5 of speeds up to ~2).
    const double floor = trial % 3 == 0 ? 0.5 : 0.0;
    const int32_t a =
        earliest_pair_contact_scalar(s.self, s.records.data(), kStride, s.ids.data(), count, g, 1.0, floor, best_s);
    const int32_t b = vector_form(s.self, s.records.data(), kStride, s.ids.data(), count, g, 1.0, floor, best_v);
    ASSERT_EQ(a, b) << "trial " << trial;
    if (a >= 0) {
      EXPECT_NEAR(best_v, best_s, 1e-12 * best_s + 1e-15) << "trial " << trial;
    } else {
      EXPECT_EQ(best_v, trial % 4 == 0 ? 0.05 : kNever) << "trial " << trial;  // left unchanged
      EXPECT_EQ(best_s, trial % 4 == 0 ? 0.05 : kNever) << "trial " << trial;
    }
  }
}

TEST(PairSearch, Avx2FormAgreesWithScalar) {
#if !(defined(__AVX2__) && defined(__FMA__))
  GTEST_SKIP() << "built without AVX2 and FMA";
#else
  expect_same_as_scalar(&earliest_pair_contact_avx2);
#endif
}

// Two searches side by side (the partners of a collision) give what each gives alone, bit for
// bit, whatever the two lists' lengths: one list may run out blocks before the other.
TEST(PairSearch, TwoSearchesSideBySideMatchEachAlone) {
  std::mt19937_64 rng(31);
  int found = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    const int count_a = 1 + trial % 15, count_b = 1 + (trial / 15) % 15;
    const double g = trial % 2 ? 9.81 : 0.0;
    const double floor = trial % 3 == 0 ? 0.5 : 0.0;
    const Scene sa = random_scene(rng, count_a, g, trial % 3 == 0);
    Scene sb = random_scene(rng, count_b, g);
    // Both lists index one array of records, as the engine's do: b's records go after a's.
    std::vector<double> records = sa.records;
    const auto offset = static_cast<int32_t>(sa.records.size() / kStride);
    records.insert(records.end(), sb.records.begin(), sb.records.end());
    for (int32_t& id : sb.ids) id += offset;
    const double best_a = trial % 4 == 0 ? 0.05 : kNever, best_b = trial % 5 == 0 ? 0.03 : kNever;
    PairSearch a{sa.self, sa.ids.data(), count_a, best_a, -7}, b{sb.self, sb.ids.data(), count_b, best_b, -7};
    earliest_pair_contacts(a, b, records.data(), kStride, g, 1.0, floor);
    double alone_a = best_a, alone_b = best_b;
    const int32_t wa = earliest_pair_contact(sa.self, records.data(), kStride, sa.ids.data(), count_a, g, 1.0, floor, alone_a);
    const int32_t wb = earliest_pair_contact(sb.self, records.data(), kStride, sb.ids.data(), count_b, g, 1.0, floor, alone_b);
    ASSERT_EQ(a.winner, wa) << "trial " << trial;
    ASSERT_EQ(b.winner, wb) << "trial " << trial;
    EXPECT_EQ(std::memcmp(&a.best, &alone_a, sizeof(double)), 0) << "trial " << trial;
    EXPECT_EQ(std::memcmp(&b.best, &alone_b, sizeof(double)), 0) << "trial " << trial;
    found += (wa >= 0) + (wb >= 0);
  }
  EXPECT_GT(found, 10000);  // most searches find a contact, so the winners are compared
}
