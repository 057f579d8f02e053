#pragma once
// Event-time predictors: small pure functions returning the time from now until an event,
// or kNever. Flights are exact parabolas (DESIGN 1), so every event time is a root of a
// polynomial of degree <= 2, taken in its cancellation-free form.
#include <cmath>
#include <limits>

namespace fallens {

inline constexpr double kNever = std::numeric_limits<double>::infinity();

// Pair contact |r + v t| = sigma, with r = r_1 - r_2 and v = v_1 - v_2 at the same instant.
// Gravity cancels in the relative motion, so this is a quadratic v^2 t^2 + 2 b t + c = 0 with
// b = r.v and c = r^2 - sigma^2. The earlier root is taken as c / (-b + sqrt(b^2 - v^2 c)),
// which never subtracts nearly equal numbers. A pair that is touching or overlapping by
// round-off (c <= 0) collides now if it approaches faster than round-off, b < -min_approach;
// one approaching slower (a perfectly plastic collision, eps = 0, leaves b = 0 to round-off)
// does not: its impulse would lie below the velocities' last bit and recur at the same
// instant forever, while its overlap grows by min_approach / sigma per unit time only.
inline double time_to_pair_contact(double rx, double ry, double vx, double vy, double sigma,
                                   double min_approach = 0.0) {
  const double b = rx * vx + ry * vy;
  if (b >= 0.0) return kNever;
  const double c = rx * rx + ry * ry - sigma * sigma;
  if (c <= 0.0) return b < -min_approach ? 0.0 : kNever;
  const double v2 = vx * vx + vy * vy;
  const double disc = b * b - v2 * c;
  if (disc <= 0.0) return kNever;  // grazing or missing
  return c / (-b + std::sqrt(disc));
}

// Linear approach of a coordinate to a fixed plane: `gap` >= 0 is the distance still to go
// and `closing_speed` the rate at which it shrinks. Touching (gap <= 0) and closing: now.
inline double time_to_plane(double gap, double closing_speed) {
  if (!(closing_speed > 0.0)) return kNever;  // also a NaN speed: no event, never a bogus "now"
  return gap <= 0.0 ? 0.0 : gap / closing_speed;
}

// Time until a falling coordinate y(t) = y + vy t - g t^2/2 comes down to `floor` (g > 0):
// the positive root of g t^2/2 - vy t - h = 0, h = y - floor. For vy > 0 the sum vy + sqrt(.)
// is safe; for vy <= 0 the algebraically equal 2h / (sqrt(.) - vy) is. A coordinate at or
// below the floor by round-off (h <= 0) is treated as touching it: it meets the floor now if
// moving down, or after its parabola brings it back (2 vy / g) if moving up.
inline double time_to_floor(double y, double vy, double g, double floor) {
  const double h = std::max(y - floor, 0.0);
  if (g <= 0.0) return time_to_plane(h, -vy);
  const double root = std::sqrt(vy * vy + 2.0 * g * h);
  if (vy > 0.0) return (vy + root) / g;
  if (h == 0.0) return 0.0;
  return 2.0 * h / (root - vy);
}

// Time until y(t) = y + vy t - g t^2/2 rises to `ceiling` > y, or kNever if the apex stays
// below it: the smaller root 2 delta / (vy + sqrt(vy^2 - 2 g delta)), delta = ceiling - y.
inline double time_to_ceiling(double y, double vy, double g, double ceiling) {
  if (vy <= 0.0) return kNever;
  const double delta = std::max(ceiling - y, 0.0);
  const double disc = vy * vy - 2.0 * g * delta;
  if (disc < 0.0) return kNever;
  return 2.0 * delta / (vy + std::sqrt(disc));
}

}  // namespace fallens
