#include "fallens/continuum_model.hpp"

#include <Eigen/Dense>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

namespace fallens {
namespace {
constexpr double nan = std::numeric_limits<double>::quiet_NaN();
}  // namespace

double vault_range(double L, double K_mu_w) {
  return K_mu_w == 0.0 ? std::numeric_limits<double>::infinity() : L / (2.0 * K_mu_w);
}

double janssen_pressure(double h, double h0, double L, double K_mu_w, double rho0_g) {
  // Eq. 3 as -zeta expm1((h - h0)/zeta): expm1 keeps the linear regime near the top exact
  // where 1 - exp(x) would cancel; without friction the formula's 0/0 limit is hydrostatic.
  if (K_mu_w == 0.0) return rho0_g * (h0 - h);
  const double zeta = vault_range(L, K_mu_w);
  return -rho0_g * zeta * std::expm1((h - h0) / zeta);
}

double reduced_acceleration(double h, double h0, double zeta) {
  return std::exp((h - h0) / zeta);  // Eq. 6
}

double gamma0(double S0, double K_mu_w) {
  return std::exp(-S0 * K_mu_w);  // Eq. 7 as printed (see the header on the factor 2)
}

TwoBlockAccelerations two_block_accelerations(double h_d, double h0, double zeta) {
  // Eq. 8: each block falls as a compact pile of its own height (Eq. 6 at its bottom).
  return {std::exp(-(h0 - h_d) / zeta), std::exp(-h_d / zeta)};
}

bool crack_is_stable(double h_d, double h0) {
  return h_d < 0.5 * h0;  // Gamma_B > Gamma_A in Eq. 8
}

double product_law_residual(std::span<const double> block_gammas, double gamma0) {
  double product = 1.0;
  for (const double g : block_gammas) product *= g;
  return product / gamma0 - 1.0;  // Eq. 9
}

FallFit fit_fall(std::span<const double> t, std::span<const double> h_top, double g, double S0,
                 double t_max, std::optional<double> v0) {
  if (t.size() != h_top.size())
    throw std::invalid_argument("fit_fall: t has " + std::to_string(t.size()) +
                                " samples but h_top has " + std::to_string(h_top.size()));
  const bool fit_v0 = !v0.has_value();
  const int p = fit_v0 ? 3 : 2;

  // Only the compact phase, [0, t_max], obeys the model: later points describe blocks.
  std::vector<std::size_t> used;
  for (std::size_t i = 0; i < t.size(); ++i)
    if (std::isfinite(t[i]) && std::isfinite(h_top[i]) && t[i] >= 0.0 && t[i] <= t_max)
      used.push_back(i);
  const int n = static_cast<int>(used.size());

  FallFit fit{nan, nan, nan, fit_v0 ? nan : *v0, nan, n, nan, nan};
  if (n < 4) return fit;

  // Unknowns x = (h_top0, Gamma[, v0]); QR rather than normal equations, whose condition number
  // is the square of A's (columns 1, t^2 and t are nearly collinear over a short fall).
  Eigen::MatrixXd A(n, p);
  Eigen::VectorXd b(n);
  for (int r = 0; r < n; ++r) {
    const double ti = t[used[r]];
    A(r, 0) = 1.0;
    A(r, 1) = -0.5 * g * ti * ti;
    if (fit_v0) A(r, 2) = ti;
    b(r) = h_top[used[r]] - (fit_v0 ? 0.0 : *v0 * ti);  // a known v0 t is moved to the data
  }
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(A);
  if (qr.rank() < p) return fit;  // samples at too few distinct times (or g = 0)
  const Eigen::VectorXd x = qr.solve(b);
  const double rss = (A * x - b).squaredNorm();

  // Cov(x) = s^2 (A^T A)^-1 = s^2 P R^-1 R^-T P^T for A P = Q R.
  const Eigen::MatrixXd R_inv = qr.matrixR().topLeftCorner(p, p).triangularView<Eigen::Upper>()
                                    .solve(Eigen::MatrixXd::Identity(p, p));
  const Eigen::MatrixXd cov = (rss / (n - p)) * (qr.colsPermutation() * (R_inv * R_inv.transpose()) *
                                                 qr.colsPermutation().transpose());

  fit.h_top0 = x(0);
  fit.gamma = x(1);
  fit.gamma_stderr = std::sqrt(cov(1, 1));
  if (fit_v0) fit.v0 = x(2);
  fit.rms_residual = std::sqrt(rss / n);
  if (fit.gamma > 0.0) {  // Eq. 7: Gamma = exp(-S0 K mu_w)
    fit.K_mu_w = -std::log(fit.gamma) / S0;
    fit.K_mu_w_stderr = fit.gamma_stderr / (fit.gamma * S0);
  }
  return fit;
}

ExpFit fit_K_mu_w_across_aspect_ratios(std::span<const double> S0,
                                       std::span<const double> gamma0,
                                       std::span<const double> gamma0_stderr) {
  if (S0.size() != gamma0.size() || (!gamma0_stderr.empty() && gamma0_stderr.size() != S0.size()))
    throw std::invalid_argument("fit_K_mu_w_across_aspect_ratios: S0, gamma0 and gamma0_stderr "
                                "have " + std::to_string(S0.size()) + ", " +
                                std::to_string(gamma0.size()) + " and " +
                                std::to_string(gamma0_stderr.size()) + " entries");
  int positive = 0;
  for (const double s : gamma0_stderr) positive += s > 0.0 && std::isfinite(s);
  const bool weighted = positive > 0;
  if (weighted && positive != static_cast<int>(gamma0_stderr.size()))
    throw std::invalid_argument("fit_K_mu_w_across_aspect_ratios: gamma0_stderr must be all "
                                "positive or all zero; " + std::to_string(positive) + " of " +
                                std::to_string(gamma0_stderr.size()) + " are positive");

  // Minimise sum w (y + S0 k)^2 with y = ln Gamma0: k = -sum w S0 y / sum w S0^2.
  struct Point { double s, y, w; };
  std::vector<Point> pts;
  double sww = 0.0, swy = 0.0;
  for (std::size_t i = 0; i < S0.size(); ++i) {
    if (!(gamma0[i] > 0.0) || !std::isfinite(gamma0[i]) || !std::isfinite(S0[i])) continue;
    const double rel = weighted ? gamma0_stderr[i] / gamma0[i] : 1.0;  // sigma of ln Gamma0
    const Point q{S0[i], std::log(gamma0[i]), 1.0 / (rel * rel)};
    sww += q.w * q.s * q.s;
    swy += q.w * q.s * q.y;
    pts.push_back(q);
  }
  const int n = static_cast<int>(pts.size());
  ExpFit fit{nan, nan, n};
  if (n < (weighted ? 1 : 2) || !(sww > 0.0)) return fit;
  fit.K_mu_w = -swy / sww;
  // sum w r^2: the residual sum of squares when the weights are equal (w = 1).
  double chi2 = 0.0;
  for (const Point& q : pts) chi2 += q.w * (q.y + q.s * fit.K_mu_w) * (q.y + q.s * fit.K_mu_w);
  // Equal weights: the error comes from the scatter alone. Weighted: the weights come from a
  // few seeds each, and the points scatter about the line by more than their errors when the
  // model misses (chi^2 per degree of freedom > 1): the error grows with that scatter, never
  // shrinks below the weights' own.
  const double scale = !weighted ? chi2 / (n - 1) : n > 1 ? std::max(1.0, chi2 / (n - 1)) : 1.0;
  fit.K_mu_w_stderr = std::sqrt(scale / sww);
  return fit;
}

}  // namespace fallens
