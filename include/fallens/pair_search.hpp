#pragma once
// The earliest contact of one particle with the particles on its neighbour list: the inner
// loop of every prediction. Each candidate is flown to this particle's time (exact parabolas;
// gravity cancels in the relative motion, so the contact time is the root of the quadratic in
// time_to_pair_contact) and the earliest root below `best` wins; on equal times the earlier
// entry of the list wins. Particles are read from an array of records of `stride` doubles
// whose first five are x, y, vx, vy and the record's own time t.
// Two forms with the same result: a scalar loop that rejects most candidates before the square
// root, and on AVX-512 machines eight candidates at a time with no branch per candidate.
#include <cmath>
#include <cstdint>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

namespace fallens {

struct FlightState {  // the searching particle at its own time t
  double x, y, vx, vy, t;
};

// Returns the list position of the winner, or -1 if none beats `best` (then `best` is kept).
inline int32_t earliest_pair_contact_scalar(const FlightState& b, const double* records, int stride,
                                            const int32_t* ids, int32_t count, double gravity,
                                            double sigma, double& best) {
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

#if defined(__AVX512F__)
// GCC 12's own AVX-512 headers start some intrinsics from _mm512_undefined_pd(), which its
// -Wmaybe-uninitialized then reports at every use (GCC bug 105593); nothing here is undefined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
inline int32_t earliest_pair_contact_avx512(const FlightState& b, const double* records, int stride,
                                            const int32_t* ids, int32_t count, double gravity,
                                            double sigma, double& best) {
  const __m512d bx = _mm512_set1_pd(b.x), by = _mm512_set1_pd(b.y);
  const __m512d bvx = _mm512_set1_pd(b.vx), bvy = _mm512_set1_pd(b.vy), bt = _mm512_set1_pd(b.t);
  const __m512d g = _mm512_set1_pd(gravity), half_g = _mm512_set1_pd(0.5 * gravity);
  const __m512d sigma2 = _mm512_set1_pd(sigma * sigma), zero = _mm512_setzero_pd();
  const __m512d never = _mm512_set1_pd(INFINITY);
  const __m256i scale = _mm256_set1_epi32(stride);
  int32_t winner = -1;
  for (int32_t k = 0; k < count; k += 8) {
    const int32_t left = count - k;
    const __mmask8 live = left >= 8 ? __mmask8(0xFF) : __mmask8((1u << left) - 1u);
    const __m256i at = _mm256_mullo_epi32(_mm256_maskz_loadu_epi32(live, ids + k), scale);
    const __m512d ox = _mm512_mask_i32gather_pd(zero, live, at, records + 0, 8);
    const __m512d oy = _mm512_mask_i32gather_pd(zero, live, at, records + 1, 8);
    const __m512d ovx = _mm512_mask_i32gather_pd(zero, live, at, records + 2, 8);
    const __m512d ovy = _mm512_mask_i32gather_pd(zero, live, at, records + 3, 8);
    const __m512d ot = _mm512_mask_i32gather_pd(zero, live, at, records + 4, 8);
    const __m512d dt = _mm512_sub_pd(bt, ot);
    const __m512d rx = _mm512_sub_pd(bx, _mm512_fmadd_pd(ovx, dt, ox));
    const __m512d ry = _mm512_sub_pd(by, _mm512_fmadd_pd(_mm512_fnmadd_pd(half_g, dt, ovy), dt, oy));
    const __m512d vx = _mm512_sub_pd(bvx, ovx);
    const __m512d vy = _mm512_sub_pd(bvy, _mm512_fnmadd_pd(g, dt, ovy));
    const __m512d bb = _mm512_fmadd_pd(rx, vx, _mm512_mul_pd(ry, vy));
    const __m512d cc = _mm512_fmsub_pd(rx, rx, _mm512_fnmadd_pd(ry, ry, sigma2));
    const __m512d v2 = _mm512_fmadd_pd(vx, vx, _mm512_mul_pd(vy, vy));
    const __m512d disc = _mm512_fmsub_pd(bb, bb, _mm512_mul_pd(v2, cc));
    const __mmask8 approaching = _mm512_mask_cmp_pd_mask(live, bb, zero, _CMP_LT_OQ);
    const __mmask8 touching = _mm512_mask_cmp_pd_mask(approaching, cc, zero, _CMP_LE_OQ);
    const __mmask8 hitting = _mm512_mask_cmp_pd_mask(approaching & ~touching, disc, zero, _CMP_GT_OQ);
    // Roots only where they exist; elsewhere the lanes hold 0 (touching) or never.
    const __m512d root = _mm512_maskz_div_pd(
        hitting, cc, _mm512_sub_pd(_mm512_sqrt_pd(_mm512_max_pd(disc, zero)), bb));
    const __m512d t = _mm512_mask_blend_pd(hitting | touching, never, root);
    const double t_min = _mm512_reduce_min_pd(t);
    if (t_min < best) {
      best = t_min;
      const __mmask8 at_min = _mm512_cmp_pd_mask(t, _mm512_set1_pd(t_min), _CMP_EQ_OQ);
      winner = k + static_cast<int32_t>(__builtin_ctz(static_cast<unsigned>(at_min)));
    }
  }
  return winner;
}
#pragma GCC diagnostic pop
#endif

inline int32_t earliest_pair_contact(const FlightState& b, const double* records, int stride,
                                     const int32_t* ids, int32_t count, double gravity, double sigma,
                                     double& best) {
#if defined(__AVX512F__)
  return earliest_pair_contact_avx512(b, records, stride, ids, count, gravity, sigma, best);
#else
  return earliest_pair_contact_scalar(b, records, stride, ids, count, gravity, sigma, best);
#endif
}

}  // namespace fallens
