#include "fallens/event_queue.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

using namespace fallens;

namespace {

// Brute-force reference: the earliest (time, id) by a linear scan.
struct Reference {
  std::vector<double> t;
  explicit Reference(int32_t n) : t(n, kNever) {}
  [[nodiscard]] int32_t top() const {
    int32_t best = 0;
    for (int32_t i = 1; i < static_cast<int32_t>(t.size()); ++i)
      if (t[i] < t[best]) best = i;  // strict: ties keep the lower id
    return best;
  }
};

// Event-driven usage: pop the earliest, give it a later time, and now and then move others
// (to later times, to never, to now), with times quantised so that exact ties are common.
// `large`: the two chains and late filing the queue uses for large systems.
// `crowded`, if given, receives how many buckets were drained as a heap.
void exercise(int32_t n, uint64_t seed, int64_t steps, double quantum, double far_fraction,
              bool large = false, int64_t* crowded = nullptr) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::exponential_distribution<double> ex(1.0);
  EventQueue<> q(n, large);
  Reference ref(n);
  const auto quantise = [&](double t) { return quantum > 0.0 ? std::ceil(t / quantum) * quantum : t; };
  const auto set = [&](int32_t id, double t) {
    q.update(id, t);
    ref.t[id] = t;
  };
  for (int32_t i = 0; i < n; ++i) set(i, u(rng) < 0.05 ? kNever : quantise(-5.0 + 3.0 * u(rng)));
  double now = -10.0;
  for (int64_t s = 0; s < steps; ++s) {
    const double t_top = q.top_time();
    const int32_t r = ref.top();
    ASSERT_EQ(t_top, ref.t[r]) << "step " << s;
    if (!(t_top < kNever)) {
      for (int32_t i = 0; i < n; ++i) set(i, quantise(now + 2.0 * u(rng)));
      continue;
    }
    ASSERT_EQ(q.top(), r) << "step " << s << " t " << t_top;
    ASSERT_GE(t_top, now) << "events must come in time order";
    now = t_top;
    // The popped particle and maybe a partner are re-predicted; occasionally someone else.
    const double scale = static_cast<double>(n) * (u(rng) < 0.001 ? 50.0 : 1.0) * 1e-3;
    double dt = ex(rng) * scale;
    if (u(rng) < far_fraction) dt *= 1e4;
    if (u(rng) < 0.02) dt = 0.0;  // an event at the same instant
    set(r, u(rng) < 0.01 ? kNever : quantise(now + dt));
    if (u(rng) < 0.5) {
      const auto j = static_cast<int32_t>(rng() % static_cast<uint64_t>(n));
      const double v = u(rng);
      if (v < 0.05) set(j, kNever);
      else if (v < 0.1) set(j, now);
      else set(j, quantise(now + ex(rng) * scale));
    }
  }
  if (crowded) *crowded = q.crowded_buckets();
}

}  // namespace

TEST(EventQueue, EmptyQueueReportsNever) {
  EventQueue<> q(4);
  EXPECT_EQ(q.top_time(), kNever);
  q.update(2, 1.5);
  EXPECT_EQ(q.top_time(), 1.5);
  EXPECT_EQ(q.top(), 2);
  q.update(2, kNever);
  EXPECT_EQ(q.top_time(), kNever);
}

TEST(EventQueue, TiesGoToTheLowerId) {
  EventQueue<> q(8);
  for (int32_t i = 7; i >= 0; --i) q.update(i, 3.0);
  for (int32_t i = 0; i < 8; ++i) {
    ASSERT_EQ(q.top(), i);
    ASSERT_EQ(q.top_time(), 3.0);
    q.update(i, 4.0 + i);
  }
  EXPECT_EQ(q.top(), 0);
  EXPECT_EQ(q.top_time(), 4.0);
}

TEST(EventQueue, SingleParticleBouncesForever) {
  EventQueue<> q(1);
  double t = 0.0;
  for (int k = 0; k < 10000; ++k) {
    q.update(0, t);
    ASSERT_EQ(q.top(), 0);
    ASSERT_EQ(q.top_time(), t);
    t += (k % 7 == 0) ? 1e6 : 0.37 * (1 + k % 3);
  }
}

TEST(EventQueue, MatchesBruteForceSmall) { exercise(7, 1, 20000, 0.0, 0.0); }
TEST(EventQueue, MatchesBruteForceWithTies) { exercise(300, 2, 100000, 0.01, 0.0); }
TEST(EventQueue, MatchesBruteForceWithFarEvents) { exercise(1000, 3, 100000, 0.0, 0.05); }
// Times on a coarse grid put hundreds of ids at one instant, which no bucket width separates:
// such buckets are drained as a heap (a sorted array would cost O(n) a filing), in the same
// (time, id) order.
TEST(EventQueue, MatchesBruteForceWithCrowdedInstants) {
  int64_t crowded = 0;
  exercise(2000, 8, 60000, 0.5, 0.0, false, &crowded);
  EXPECT_GT(crowded, 10);
  exercise(2000, 9, 60000, 0.5, 0.0, true, &crowded);  // and with the large-system layout
  EXPECT_GT(crowded, 10);
}
TEST(EventQueue, MatchesBruteForceLarge) { exercise(5000, 4, 100000, 1e-4, 0.001); }
TEST(EventQueue, MatchesBruteForceWithTheLargeSystemLayout) {
  exercise(7, 1, 20000, 0.0, 0.0, true);
  exercise(300, 2, 100000, 0.01, 0.0, true);
  exercise(1000, 3, 100000, 0.0, 0.05, true);
  exercise(5000, 4, 100000, 1e-4, 0.001, true);
}

TEST(EventQueue, CarriesEachIdsPayload) {
  struct What { int32_t partner; uint32_t stamp; };
  EventQueue<What> q(3);
  q.update(0, 2.0, What{7, 1});
  q.update(1, 1.0, What{-3, 2});
  q.update(2, 3.0, What{0, 9});
  ASSERT_EQ(q.top(), 1);
  EXPECT_EQ(q.event(1).time, 1.0);
  EXPECT_EQ(q.event(1).what.partner, -3);
  q.update(1, 5.0, What{2, 4});  // a new prediction replaces time and payload together
  ASSERT_EQ(q.top(), 0);
  EXPECT_EQ(q.event(0).what.partner, 7);
  EXPECT_EQ(q.event(1).what.partner, 2);
  EXPECT_EQ(q.event(1).what.stamp, 4u);
  EXPECT_EQ(q.event(2).what.stamp, 9u);
}

// The owner's part of a record changes in place: the time, the order and the filing stay.
// A payload whose record is 32 bytes is aligned to 32, so no record straddles a cache line.
TEST(EventQueue, PayloadChangesInPlace) {
  struct What { int32_t partner; uint32_t stamp; double x, y; };
  static_assert(alignof(EventQueue<What>::Event) == 32 && sizeof(EventQueue<What>::Event) == 32);
  EventQueue<What> q(3);
  q.update(0, 2.0, What{7, 1, 0.5, 0.25});
  q.update(1, 1.0, What{-3, 2, 0.0, 0.0});
  q.update(2, 3.0, What{0, 9, 0.0, 0.0});
  ASSERT_EQ(q.top(), 1);
  q.payload(0).x = 4.5;
  q.payload(1).stamp = 11;
  EXPECT_EQ(q.top(), 1);
  EXPECT_EQ(q.top_time(), 1.0);
  EXPECT_EQ(q.event(1).what.stamp, 11u);
  EXPECT_EQ(q.event(0).time, 2.0);
  EXPECT_EQ(q.event(0).what.x, 4.5);
  EXPECT_EQ(q.event(0).what.y, 0.25);
  q.update(1, kNever, q.event(1).what);  // take 1 out: 0 comes next, its payload as changed
  EXPECT_EQ(q.top(), 0);
  EXPECT_EQ(q.event(0).what.x, 4.5);
  EXPECT_EQ(q.event(0).what.partner, 7);
}

// The prefetch hint for the event after the top: the earliest current entry but the skipped
// id's. Ids 0 and 1 stand for the two particles of one contact, both predicting it at t = 1.
TEST(EventQueue, RunnerUpSkipsTheMirrorAndDroppedEntries) {
  EventQueue<> q(6);
  const double times[] = {1.0, 1.0, 1.3, 1.2, 1.5, 1.4};
  for (int32_t i = 0; i < 6; ++i) q.update(i, times[i]);
  ASSERT_EQ(q.top(), 0);             // ties go to the lower id
  EXPECT_EQ(q.runner_up(-1), 1);     // the mirror entry
  EXPECT_EQ(q.runner_up(1), 3);      // passing over it: 1.2
  q.update(3, 9.0);                  // 3's entry at 1.2 is left behind, dropped
  EXPECT_EQ(q.runner_up(1), 2);      // 1.3
  q.update(5, 1.05);                 // a new entry for 5 (1.05), its old one (1.4) dropped
  EXPECT_EQ(q.runner_up(1), 5);
  EXPECT_EQ(q.runner_up(5), 1);      // only the given id is passed over
  EventQueue<> lone(1);
  lone.update(0, 2.0);
  ASSERT_EQ(lone.top(), 0);
  EXPECT_EQ(lone.runner_up(-1), -1);  // nothing after the top
}

// Lazy deletion leaves an entry behind at every update; with many updates between pops (near
// and far, into the lists and the overflow) the entries stay bounded by 2 per id and the order
// stays exact.
TEST(EventQueue, EntriesLeftBehindStayBounded) {
  const int32_t n = 200;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  EventQueue<> q(n);
  Reference ref(n);
  for (int32_t i = 0; i < n; ++i) {
    q.update(i, u(rng));
    ref.t[i] = q.event(i).time;
  }
  int64_t most = 0;
  double now = 0.0;
  for (int step = 0; step < 2000; ++step) {
    for (int k = 0; k < 100; ++k) {
      const auto id = static_cast<int32_t>(rng() % n);
      const double t = now + (u(rng) < 0.3 ? 1e4 * u(rng) : u(rng));
      q.update(id, t);
      ref.t[id] = t;
      most = std::max(most, q.entries_filed());
    }
    const int32_t r = ref.top();
    ASSERT_EQ(q.top(), r) << "step " << step;
    ASSERT_EQ(q.top_time(), ref.t[r]);
    now = ref.t[r];
    q.update(r, now + u(rng));
    ref.t[r] = q.event(r).time;
  }
  EXPECT_LE(most, 2 * n + 64);
  EXPECT_GT(most, n);  // the test does leave entries behind
  EXPECT_GT(q.rebuilds(), 1);
}
