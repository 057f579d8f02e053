#pragma once
// The earliest contact of one particle with the particles on its neighbour list: the inner
// loop of every prediction. Each candidate is flown to this particle's time (exact parabolas;
// gravity cancels in the relative motion, so the contact time is the root of the quadratic in
// time_to_pair_contact, with its round-off floor `min_approach` on |b| = |r.v| for touching
// pairs) and the earliest root below `best` wins; on equal times the earlier entry of the list
// wins. Particles are read from an array of records of `stride` doubles whose first five are
// x, y, vx, vy and the record's own time t.
// Two forms, chosen at compile time: a scalar loop that rejects most candidates before the
// square root, and on AVX2 machines four candidates at a time with no branch per candidate.
// They agree to round-off, not bit for bit (the vector form fuses multiply-adds; a near tie
// can go to another candidate), so a run's bits depend on the build's instruction set. (An
// AVX-512 form with gathers, eight at a time, measured no faster on either machine this
// project has run on: a list holds about six.) The vector form takes no branch per block:
// whether a block holds a new earliest contact is a coin toss to the branch predictor, and a
// branch there cost 4 % on the paper's scene.
#include <algorithm>
#include <cmath>
#include <cstdint>

#if defined(__AVX2__) && defined(__FMA__)
#include <immintrin.h>
#endif

namespace fallens {

struct FlightState {  // the searching particle at its own time t
  double x, y, vx, vy, t;
};

// Returns the list position of the winner, or -1 if none beats `best` (then `best` is kept).
inline int32_t earliest_pair_contact_scalar(const FlightState& b, const double* records, int stride,
                                            const int32_t* ids, int32_t count, double gravity,
                                            double sigma, double min_approach, double& best) {
  const double sigma2 = sigma * sigma;
  int32_t winner = -1;
  for (int32_t k = 0; k < count; ++k) {
    const double* o = records + static_cast<int64_t>(ids[k]) * stride;
    const double dt = b.t - o[4];
    const double rx = b.x - (o[0] + o[2] * dt);
    const double ry = b.y - (o[1] + (o[3] - 0.5 * gravity * dt) * dt);
    const double vx = b.vx - o[2];
    const double vy = b.vy - (o[3] - gravity * dt);
    const double bb = rx * vx + ry * vy;
    const double cc = rx * rx + ry * ry - sigma2;
    // One (mostly taken) branch rejects both separating pairs (b >= 0) and roots that, being
    // at least c / (2 |b|), cannot beat the earliest so far. Bitwise & keeps it one branch.
    if (!((bb < 0.0) & (cc < -2.0 * bb * best))) continue;
    double t;
    if (cc <= 0.0) {
      if (bb >= -min_approach) continue;  // touching, approaching at round-off speed only
      t = 0.0;  // touching by round-off and approaching
    } else {
      const double disc = bb * bb - (vx * vx + vy * vy) * cc;
      if (disc <= 0.0) continue;  // grazing or missing
      t = cc / (-bb + std::sqrt(disc));
    }
    if (t < best) {
      best = t;
      winner = k;
    }
  }
  return winner;
}

#if defined(__AVX2__) && defined(__FMA__)
// GCC 12's own AVX headers start some intrinsics from an undefined vector, which its
// -Wmaybe-uninitialized then reports at every use (GCC bug 105593); nothing here is undefined.
// Clang has no such warning (and warns of an unknown one), so the silencing is GCC's alone.
#if !defined(__clang__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
// One search in progress: the searching particle broadcast across four lanes, and each lane's
// earliest time and list position so far (strictly earlier wins, so within a lane the earlier
// entry wins a tie); one reduction at the end, with no branch per block.
class PairContactLanes {
 public:
  PairContactLanes(const FlightState& b, double gravity, double sigma, double min_approach, double best)
      : bx_(_mm256_set1_pd(b.x)), by_(_mm256_set1_pd(b.y)), bvx_(_mm256_set1_pd(b.vx)),
        bvy_(_mm256_set1_pd(b.vy)), bt_(_mm256_set1_pd(b.t)), g_(_mm256_set1_pd(gravity)),
        half_g_(_mm256_set1_pd(0.5 * gravity)), sigma2_(_mm256_set1_pd(sigma * sigma)),
        floor_b_(_mm256_set1_pd(-min_approach)), lane_best_(_mm256_set1_pd(best)),
        lane_winner_(_mm256_set1_epi64x(-1)) {}

  // Candidates k .. k + 3 of the list (k < count).
  void block(const double* records, int stride, const int32_t* ids, int32_t count, int32_t k) {
    const __m256d zero = _mm256_setzero_pd(), never = _mm256_set1_pd(INFINITY);
    // Lanes past the end read this block's first candidate again and are masked out.
    const __m256i position = _mm256_add_epi64(_mm256_setr_epi64x(0, 1, 2, 3), _mm256_set1_epi64x(k));
    const __m256d live = _mm256_castsi256_pd(_mm256_cmpgt_epi64(_mm256_set1_epi64x(count), position));
    // Each record's x, y, vx, vy are one 32-byte load; four of them transposed give the four
    // coordinates across the lanes (AVX2 gathers are slower than this on current CPUs).
    const double* r[4];
    for (int32_t m = 0; m < 4; ++m) r[m] = records + static_cast<int64_t>(ids[k + m < count ? k + m : k]) * stride;
    const __m256d q0 = _mm256_loadu_pd(r[0]), q1 = _mm256_loadu_pd(r[1]);
    const __m256d q2 = _mm256_loadu_pd(r[2]), q3 = _mm256_loadu_pd(r[3]);
    const __m256d lo01 = _mm256_unpacklo_pd(q0, q1), hi01 = _mm256_unpackhi_pd(q0, q1);  // x0 x1 vx0 vx1 | y0 y1 vy0 vy1
    const __m256d lo23 = _mm256_unpacklo_pd(q2, q3), hi23 = _mm256_unpackhi_pd(q2, q3);
    const __m256d ox = _mm256_permute2f128_pd(lo01, lo23, 0x20), ovx = _mm256_permute2f128_pd(lo01, lo23, 0x31);
    const __m256d oy = _mm256_permute2f128_pd(hi01, hi23, 0x20), ovy = _mm256_permute2f128_pd(hi01, hi23, 0x31);
    const __m256d ot = _mm256_setr_pd(r[0][4], r[1][4], r[2][4], r[3][4]);
    const __m256d dt = _mm256_sub_pd(bt_, ot);
    const __m256d rx = _mm256_sub_pd(bx_, _mm256_fmadd_pd(ovx, dt, ox));
    const __m256d ry = _mm256_sub_pd(by_, _mm256_fmadd_pd(_mm256_fnmadd_pd(half_g_, dt, ovy), dt, oy));
    const __m256d vx = _mm256_sub_pd(bvx_, ovx);
    const __m256d vy = _mm256_sub_pd(bvy_, _mm256_fnmadd_pd(g_, dt, ovy));
    const __m256d bb = _mm256_fmadd_pd(rx, vx, _mm256_mul_pd(ry, vy));
    const __m256d cc = _mm256_fmsub_pd(rx, rx, _mm256_fnmadd_pd(ry, ry, sigma2_));
    const __m256d v2 = _mm256_fmadd_pd(vx, vx, _mm256_mul_pd(vy, vy));
    const __m256d disc = _mm256_fmsub_pd(bb, bb, _mm256_mul_pd(v2, cc));
    const __m256d approaching = _mm256_and_pd(live, _mm256_cmp_pd(bb, zero, _CMP_LT_OQ));
    const __m256d touching = _mm256_and_pd(approaching, _mm256_cmp_pd(cc, zero, _CMP_LE_OQ));
    const __m256d colliding = _mm256_and_pd(touching, _mm256_cmp_pd(bb, floor_b_, _CMP_LT_OQ));
    const __m256d hitting = _mm256_andnot_pd(touching, _mm256_and_pd(approaching, _mm256_cmp_pd(disc, zero, _CMP_GT_OQ)));
    const __m256d root = _mm256_div_pd(cc, _mm256_sub_pd(_mm256_sqrt_pd(_mm256_max_pd(disc, zero)), bb));
    const __m256d t = _mm256_blendv_pd(_mm256_blendv_pd(never, zero, colliding), root, hitting);
    const __m256d better = _mm256_cmp_pd(t, lane_best_, _CMP_LT_OQ);
    lane_best_ = _mm256_blendv_pd(lane_best_, t, better);
    lane_winner_ = _mm256_castpd_si256(
        _mm256_blendv_pd(_mm256_castsi256_pd(lane_winner_), _mm256_castsi256_pd(position), better));
  }

  // The minimum over the four lanes, then the earliest list position holding it: the winner,
  // or -1 if none beats `best` (then `best` is kept).
  int32_t finish(double& best) const {
    const __m256d swapped = _mm256_permute4x64_pd(lane_best_, 0b01001110);
    const __m256d m2 = _mm256_min_pd(lane_best_, swapped);
    const __m256d m1 = _mm256_min_pd(m2, _mm256_permute_pd(m2, 0b0101));
    const double t_min = _mm256_cvtsd_f64(m1);
    if (!(t_min < best)) return -1;
    best = t_min;
    int at_min = _mm256_movemask_pd(_mm256_cmp_pd(lane_best_, m1, _CMP_EQ_OQ));
    int64_t w[4];
    _mm256_storeu_si256(reinterpret_cast<__m256i*>(w), lane_winner_);
    int64_t winner = INT64_MAX;
    while (at_min) {  // the lanes holding t_min < best all hold a position
      const int m = __builtin_ctz(static_cast<unsigned>(at_min));
      at_min &= at_min - 1;
      winner = std::min(winner, w[m]);
    }
    return static_cast<int32_t>(winner);
  }

 private:
  __m256d bx_, by_, bvx_, bvy_, bt_, g_, half_g_, sigma2_, floor_b_;
  __m256d lane_best_;
  __m256i lane_winner_;
};

inline int32_t earliest_pair_contact_avx2(const FlightState& b, const double* records, int stride,
                                          const int32_t* ids, int32_t count, double gravity,
                                          double sigma, double min_approach, double& best) {
  PairContactLanes lanes(b, gravity, sigma, min_approach, best);
  for (int32_t k = 0; k < count; k += 4) lanes.block(records, stride, ids, count, k);
  return lanes.finish(best);
}
#if !defined(__clang__)
#pragma GCC diagnostic pop
#endif
#endif

inline int32_t earliest_pair_contact(const FlightState& b, const double* records, int stride,
                                     const int32_t* ids, int32_t count, double gravity, double sigma,
                                     double min_approach, double& best) {
#if defined(__AVX2__) && defined(__FMA__)
  return earliest_pair_contact_avx2(b, records, stride, ids, count, gravity, sigma, min_approach, best);
#else
  return earliest_pair_contact_scalar(b, records, stride, ids, count, gravity, sigma, min_approach, best);
#endif
}

// Two searches at once, the partners of a collision each against its own list. Their blocks
// alternate, so that the core works on one search's square roots and divisions while the
// other's wait: a search is a chain of them, and one search after the other left the second
// waiting behind the first (side by side, the paper's scene runs 3.6 % faster, 100 paired
// rounds). Each result is the one earliest_pair_contact gives, bit for bit.
struct PairSearch {
  FlightState flight;
  const int32_t* ids;
  int32_t count;
  double best;     // in: the earliest event so far; out: the earliest, the pair's if one wins
  int32_t winner;  // out: the winning list position, or -1
};
inline void earliest_pair_contacts(PairSearch& a, PairSearch& b, const double* records, int stride,
                                   double gravity, double sigma, double min_approach) {
#if defined(__AVX2__) && defined(__FMA__)
  PairContactLanes la(a.flight, gravity, sigma, min_approach, a.best);
  PairContactLanes lb(b.flight, gravity, sigma, min_approach, b.best);
  for (int32_t k = 0; k < std::max(a.count, b.count); k += 4) {
    if (k < a.count) la.block(records, stride, a.ids, a.count, k);
    if (k < b.count) lb.block(records, stride, b.ids, b.count, k);
  }
  a.winner = la.finish(a.best);
  b.winner = lb.finish(b.best);
#else  // one after the other: the same results by construction
  a.winner = earliest_pair_contact(a.flight, records, stride, a.ids, a.count, gravity, sigma, min_approach, a.best);
  b.winner = earliest_pair_contact(b.flight, records, stride, b.ids, b.count, gravity, sigma, min_approach, b.best);
#endif
}

}  // namespace fallens
