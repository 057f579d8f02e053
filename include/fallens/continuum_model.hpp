// Continuum (Janssen-vault) model of a falling 2D pile: Luding, Duran, Clement, Rajchenbach,
// Phys. Rev. E (1996), section III. Equation numbers are the paper's. Pure functions, SI units.
//
// Heights h are measured from the lowest row of the pile, h in [0, h0]; L is the width between
// the walls; S0 = h0/L is the aspect ratio; K_mu_w is the product K mu_w.
//
// A factor 2 in the paper. Eqs. 3, 5, 6 use the vault range zeta = L/(2 K mu_w), so the bottom
// slice has Gamma(0) = exp(-h0/zeta) = exp(-2 S0 K mu_w); Eq. 7 as printed writes that same
// quantity as exp(-S0 K mu_w). The two cannot both hold. Every function here is faithful to its
// own equation: the zeta-based ones (Eqs. 3, 6, 8) follow Janssen, gamma0() and the fits follow
// the printed Eq. 7, which is how the paper's K mu_w = 0.12 was obtained. So a K_mu_w fitted
// with fit_fall() must be halved before it goes into vault_range() if the two are to describe
// the same pile (vault_range(L, k/2) gives h0/zeta = S0 k).
#pragma once

#include <optional>
#include <span>

namespace fallens {

// zeta = L/(2 K mu_w), the decay length of vertical stress (section III). +inf for K_mu_w = 0.
double vault_range(double L, double K_mu_w);

// Eq. 3: downward force on the slice at height h,
// P(h) = rho0 g L/(2 K mu_w) {1 - exp[2 K mu_w (h - h0)/L]}; rho0_g = linear density times g.
// Linear, rho0 g (h0 - h), near the top and saturating at rho0 g L/(2 K mu_w) deep down;
// K_mu_w = 0 gives the hydrostatic limit exactly.
double janssen_pressure(double h, double h0, double L, double K_mu_w, double rho0_g);

// Eq. 6: Gamma(h) = exp((h - h0)/zeta), the reduced acceleration gamma/g of the slice at h.
double reduced_acceleration(double h, double h0, double zeta);

// Eq. 7 as printed: Gamma0 = exp(-S0 K mu_w), the acceleration of a compact pile over g.
double gamma0(double S0, double K_mu_w);

// Eq. 8: reduced accelerations of the sub-piles above and below a crack at height h_d.
struct TwoBlockAccelerations {
  double above;  // Gamma_A = exp(-(h0 - h_d)/zeta)
  double below;  // Gamma_B = exp(-h_d/zeta)
};
TwoBlockAccelerations two_block_accelerations(double h_d, double h0, double zeta);

// A crack grows when the lower block falls faster, Gamma_B > Gamma_A, i.e. h_d < h0/2 (III B).
bool crack_is_stable(double h_d, double h0);

// Eq. 9: prod_i Gamma_i / Gamma0 - 1, zero when the product law holds.
double product_law_residual(std::span<const double> block_gammas, double gamma0);

// Least-squares fit of the top of the pile, h_top(t) = h_top0 + v0 t - Gamma g t^2/2.
struct FallFit {
  double gamma;         // Gamma (acceleration / g)
  double gamma_stderr;  // standard errors from the residual variance, RSS/(points - parameters)
  double h_top0;
  double v0;            // the caller's value when it is known
  double rms_residual;  // sqrt(RSS/points)
  int points;           // points used: t in [0, t_max], finite t and h_top
  double K_mu_w;        // -ln(Gamma)/S0 by Eq. 7; NaN if Gamma <= 0
  double K_mu_w_stderr; // gamma_stderr/(Gamma S0), first-order propagation
};

// t_max: time of the first crack (the model holds only while the pile is compact), or +inf.
// v0: the initial velocity when it is known (measured), which is then not fitted; without it
// the fit has three unknowns. With fewer than 4 usable points every fitted value is NaN.
// Throws std::invalid_argument if t and h_top differ in length.
FallFit fit_fall(std::span<const double> t, std::span<const double> h_top, double g, double S0,
                 double t_max, std::optional<double> v0 = std::nullopt);

// K mu_w from Gamma0 measured at several aspect ratios: weighted least squares of
// ln Gamma0 = -S0 K_mu_w, a line through the origin (Eq. 7).
struct ExpFit {
  double K_mu_w;
  double K_mu_w_stderr;
  int points;  // points used (Gamma0 > 0 and finite)
};
// Weights 1/sigma_i^2 with sigma_i = gamma0_stderr_i/Gamma0_i (the error of ln Gamma0); the
// stderr is then 1/sqrt(sum w S0^2), times sqrt(chi^2 / (n - 1)) where the points scatter about
// the line by more than their errors (chi^2 / (n - 1) > 1). With gamma0_stderr empty or all zero the weights
// are equal and the stderr comes from the residual scatter (needs 2 points). Throws
// std::invalid_argument on length mismatch, or when only some stderr entries are positive.
ExpFit fit_K_mu_w_across_aspect_ratios(std::span<const double> S0,
                                       std::span<const double> gamma0,
                                       std::span<const double> gamma0_stderr);

}  // namespace fallens
