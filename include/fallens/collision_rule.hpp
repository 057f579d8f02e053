#pragma once
// The rough-sphere collision rule of the paper, Eqs. (1) and (2), with the Coulomb-limited
// tangential restitution (Walton and Braun; Luding PRE 52): a pure function of the contact
// geometry, the velocities and one set of contact coefficients.
#include <algorithm>
#include <cmath>

#include "fallens/contact.hpp"

namespace fallens {

// Moment of inertia factor of a solid sphere, I = q m a^2 (the paper's spheres).
inline constexpr double kInertiaFactor = 0.4;

struct Impulse {
  double px = 0.0, py = 0.0;  // Delta P on particle 1 (particle 2 receives -Delta P)
  double normal = 0.0;        // Delta P . n >= 0: the normal momentum transferred
  double beta = -1.0;         // the tangential restitution actually used
  double tangential = 0.0;    // Delta P . t, t = z x n: exactly 0 for a smooth contact
};

// One side of a contact: velocity, spin, radius and mass. A wall is {0, 0, 0, 0, infinite}.
struct ContactBody {
  double vx, vy, w, radius, mass;
};

// Eq. (2) for bodies 1 and 2 touching along the unit normal n = (r_1 - r_2)/|r_1 - r_2|
// (for a wall: from the contact point to the centre of particle 1).
// With v_c = v_1 - v_2 - (a_1 w_1 + a_2 w_2) (z x n), z x n = (-n_y, n_x):
//   Delta P = -m_12 (1 + eps) v_c^(n) - q/(1+q) m_12 (1 + beta) v_c^(t),
//   beta = min(beta_0, -1 + mu (1 + eps) (1 + 1/q) |v_c^(n)| / |v_c^(t)|),
// which keeps |Delta P^(t)| <= mu |Delta P^(n)|. Where v_c^(t) = 0, beta = beta_0.
inline Impulse collision_impulse(double nx, double ny, const ContactBody& b1, const ContactBody& b2,
                                 const ContactCoefficients& c) {
  constexpr double q = kInertiaFactor;
  const double m12 = std::isinf(b2.mass) ? b1.mass : b1.mass * b2.mass / (b1.mass + b2.mass);
  const double spin = b1.radius * b1.w + b2.radius * b2.w;
  // t = z x n; the contact velocity split into v_n n + v_t t.
  const double tx = -ny, ty = nx;
  const double vcx = b1.vx - b2.vx - spin * tx;
  const double vcy = b1.vy - b2.vy - spin * ty;
  const double vn = vcx * nx + vcy * ny;
  const double vt = vcx * tx + vcy * ty;
  double beta = c.beta0;
  if (vt != 0.0)
    beta = std::min(c.beta0, -1.0 + c.mu * (1.0 + c.eps) * (1.0 + 1.0 / q) * std::fabs(vn) / std::fabs(vt));
  const double pn = -m12 * (1.0 + c.eps) * vn;
  const double pt = -(q / (1.0 + q)) * m12 * (1.0 + beta) * vt;
  return {pn * nx + pt * tx, pn * ny + pt * ty, pn, beta, pt};
}

// Normal restitution only (mu = 0 or beta_0 = -1): Eq. (2) without its tangential term, for
// scenes where nothing is rough so spins never change.
inline Impulse smooth_collision_impulse(double nx, double ny, const ContactBody& b1,
                                        const ContactBody& b2, double eps) {
  const double m12 = std::isinf(b2.mass) ? b1.mass : b1.mass * b2.mass / (b1.mass + b2.mass);
  const double vn = (b1.vx - b2.vx) * nx + (b1.vy - b2.vy) * ny;
  const double pn = -m12 * (1.0 + eps) * vn;
  return {pn * nx, pn * ny, pn, -1.0, 0.0};
}

// Eq. (1b)/(1d): the spin change of a body of radius a and moment of inertia I receiving the
// impulse (the same expression holds for both partners, see the paper). n x Delta P is the
// tangential part alone, n x (p_n n + p_t t) = p_t, taken as such: from the components
// (n_x p_y - n_y p_x) a smooth contact (p_t = 0) would leave round-off spins of 1e-16.
inline double spin_change(const Impulse& dp, double radius, double inertia) {
  return -(radius / inertia) * dp.tangential;
}

}  // namespace fallens
