#include "fallens/spectra.hpp"

#include <fftw3.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <limits>
#include <mutex>
#include <new>
#include <numbers>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <string>

namespace fallens {
namespace {

// FFTW's planner keeps global state: making or destroying plans from two threads at once is
// undefined, executing distinct plans concurrently is fine.
std::mutex& fftw_planner_mutex() {
  static std::mutex m;
  return m;
}

template <class T>
using FftwBuffer = std::unique_ptr<T, void (*)(void*)>;

template <class T>
FftwBuffer<T> fftw_buffer(std::size_t count) {
  // fftw_malloc gives the SIMD alignment the plan was made for.
  FftwBuffer<T> p(static_cast<T*>(fftw_malloc(sizeof(T) * count)), fftw_free);
  if (!p) throw std::bad_alloc();
  return p;
}

// Throws std::invalid_argument("<who>: ...") naming the first spectrum and bin that do not share
// spectrum 0's frequency axis (length, power values per bin, bins equal to 1e-12 relative).
void check_common_axis(std::span<const Spectrum> spectra, const char* who) {
  if (spectra.empty()) return;
  const std::vector<double>& axis = spectra[0].frequency;
  for (std::size_t i = 0; i < spectra.size(); ++i) {
    const Spectrum& s = spectra[i];
    std::ostringstream why;
    why.precision(17);
    if (s.frequency.size() != axis.size())
      why << "spectrum " << i << " has " << s.frequency.size() << " frequency bins, spectrum 0 has "
          << axis.size();
    else if (s.power.size() != s.frequency.size())
      why << "spectrum " << i << " has " << s.power.size() << " power values for "
          << s.frequency.size() << " frequency bins";
    else
      for (std::size_t k = 0; k < axis.size(); ++k)
        if (std::abs(s.frequency[k] - axis[k]) >
            1e-12 * std::max(std::abs(axis[k]), std::abs(s.frequency[k]))) {
          why << "spectrum " << i << " frequency bin " << k << " is " << s.frequency[k]
              << " Hz, spectrum 0 has " << axis[k] << " Hz";
          break;
        }
    if (!why.str().empty()) throw std::invalid_argument(std::string(who) + ": " + why.str());
  }
}

}  // namespace

struct WelchEstimator::Plan {
  std::size_t n, step;
  double dt;
  std::vector<double> window;
  double window_power;  // sum of w^2, the window's loss of power
  FftwBuffer<double> in;
  FftwBuffer<fftw_complex> out;
  fftw_plan plan;

  Plan(std::size_t n_, std::size_t step_, double dt_)
      : n(n_), step(step_), dt(dt_), window(n_), in(fftw_buffer<double>(n_)),
        out(fftw_buffer<fftw_complex>(n_ / 2 + 1)) {
    // Periodic Hann window: its DFT has only bins 0 and +-1, so a sinusoid on a bin keeps its
    // power exactly (Parseval holds to round-off, not just on average).
    for (std::size_t j = 0; j < n; ++j)
      window[j] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * double(j) / double(n)));
    window_power = std::inner_product(window.begin(), window.end(), window.begin(), 0.0);
    // FFTW_ESTIMATE: no timing runs, the buffers are not touched and the plan is reproducible.
    const std::lock_guard lock(fftw_planner_mutex());
    plan = fftw_plan_dft_r2c_1d(static_cast<int>(n), in.get(), out.get(), FFTW_ESTIMATE);
    if (!plan) throw std::runtime_error("WelchEstimator: FFTW could not make a plan");
  }
  ~Plan() {
    const std::lock_guard lock(fftw_planner_mutex());
    fftw_destroy_plan(plan);
  }
  Plan(const Plan&) = delete;
  Plan& operator=(const Plan&) = delete;
};

WelchEstimator::WelchEstimator(std::size_t segment_length, double dt, double overlap) {
  if (segment_length < 2 || segment_length > static_cast<std::size_t>(INT_MAX))
    throw std::invalid_argument("WelchEstimator: segment length " +
                                std::to_string(segment_length) + " is not in [2, INT_MAX]");
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("WelchEstimator: sample interval dt must be positive");
  if (!(overlap >= 0.0 && overlap < 1.0))
    throw std::invalid_argument("WelchEstimator: overlap must be in [0, 1)");
  const auto step = static_cast<std::size_t>(std::lround(double(segment_length) * (1.0 - overlap)));
  plan_ = std::make_unique<Plan>(segment_length, std::max<std::size_t>(1, step), dt);
}

WelchEstimator::~WelchEstimator() = default;
WelchEstimator::WelchEstimator(WelchEstimator&&) noexcept = default;
WelchEstimator& WelchEstimator::operator=(WelchEstimator&&) noexcept = default;

std::size_t WelchEstimator::segment_length() const { return plan_->n; }
std::size_t WelchEstimator::step() const { return plan_->step; }
double WelchEstimator::dt() const { return plan_->dt; }

Spectrum WelchEstimator::estimate(std::span<const double> series) const {
  Plan& p = *plan_;
  Spectrum s;
  if (series.size() < p.n) return s;
  const std::size_t bins = p.n / 2 + 1;
  s.segments = static_cast<int>((series.size() - p.n) / p.step + 1);
  s.power.assign(bins, 0.0);

  for (int seg = 0; seg < s.segments; ++seg) {
    const std::span<const double> x = series.subspan(std::size_t(seg) * p.step, p.n);
    // The segment's own mean: a slow drift or offset would otherwise leak through the window
    // into the lowest bins.
    const double mean = std::accumulate(x.begin(), x.end(), 0.0) / double(p.n);
    for (std::size_t j = 0; j < p.n; ++j) p.in.get()[j] = (x[j] - mean) * p.window[j];
    fftw_execute(p.plan);
    for (std::size_t k = 0; k < bins; ++k) {
      const fftw_complex& c = p.out.get()[k];
      s.power[k] += c[0] * c[0] + c[1] * c[1];
    }
  }

  // Density scaling dt/sum(w^2), averaged over segments; bins other than 0 and (for even n) n/2
  // stand for +f and -f together in the one-sided form.
  const double scale = p.dt / (p.window_power * s.segments);
  s.frequency.resize(bins);
  for (std::size_t k = 0; k < bins; ++k) {
    const bool unpaired = k == 0 || 2 * k == p.n;
    s.power[k] *= unpaired ? scale : 2.0 * scale;
    s.frequency[k] = double(k) / (double(p.n) * p.dt);
  }
  return s;
}

SlopeFit fit_power_law_slope(const Spectrum& spectrum, double f_min, double f_max) {
  std::vector<double> x, y;
  const std::size_t bins = std::min(spectrum.frequency.size(), spectrum.power.size());
  for (std::size_t k = 0; k < bins; ++k) {
    const double f = spectrum.frequency[k], P = spectrum.power[k];
    if (f >= f_min && f <= f_max && f > 0.0 && P > 0.0 && std::isfinite(P)) {
      x.push_back(std::log(f));
      y.push_back(std::log(P));
    }
  }
  const int n = static_cast<int>(x.size());
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  SlopeFit fit{nan, nan, n, false};
  if (n < 4) return fit;

  // Centred sums: ln f spans a narrow range far from 0, where raw sums would cancel.
  const double xm = std::accumulate(x.begin(), x.end(), 0.0) / n;
  const double ym = std::accumulate(y.begin(), y.end(), 0.0) / n;
  double sxx = 0.0, sxy = 0.0;
  for (int i = 0; i < n; ++i) {
    sxx += (x[i] - xm) * (x[i] - xm);
    sxy += (x[i] - xm) * (y[i] - ym);
  }
  const double slope = sxy / sxx;
  double rss = 0.0;
  for (int i = 0; i < n; ++i) {
    const double r = y[i] - ym - slope * (x[i] - xm);
    rss += r * r;
  }
  fit.alpha = -slope;
  fit.alpha_stderr = std::sqrt(rss / (n - 2) / sxx);
  fit.valid = true;
  return fit;
}

MeanSpectrum mean_spectrum(std::span<const Spectrum> spectra) {
  MeanSpectrum m;
  if (spectra.empty()) return m;
  check_common_axis(spectra, "mean_spectrum");
  const std::vector<double>& axis = spectra[0].frequency;

  const std::size_t bins = axis.size();
  m.count = static_cast<int>(spectra.size());
  m.frequency = axis;
  m.mean.assign(bins, 0.0);
  for (const Spectrum& s : spectra)
    for (std::size_t k = 0; k < bins; ++k) m.mean[k] += s.power[k] / m.count;
  // One spectrum has no spread to estimate the error from: NaN, as standard_error() gives for
  // one value; 0 would claim the mean is exact.
  if (m.count < 2) {
    m.stderr_.assign(bins, std::numeric_limits<double>::quiet_NaN());
    return m;
  }
  m.stderr_.assign(bins, 0.0);
  for (const Spectrum& s : spectra)
    for (std::size_t k = 0; k < bins; ++k)
      m.stderr_[k] += (s.power[k] - m.mean[k]) * (s.power[k] - m.mean[k]);
  for (double& e : m.stderr_) e = std::sqrt(e / (m.count - 1) / m.count);
  return m;
}

double jackknife_slope_stderr(std::span<const Spectrum> spectra, double f_min, double f_max) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = spectra.size();
  if (n < 2) return nan;
  check_common_axis(spectra, "jackknife_slope_stderr");
  const std::size_t bins = spectra[0].frequency.size();
  std::vector<double> total(bins, 0.0);
  for (const Spectrum& s : spectra)
    for (std::size_t k = 0; k < bins; ++k) total[k] += s.power[k];

  // The mean of the others, (total - spectrum j)/(n - 1), not summed afresh: O(n bins) rather
  // than O(n^2 bins). Power is not negative, so the subtraction's error, a few ulps of the total,
  // is small beside what is left unless one spectrum holds nearly all of a bin's power.
  Spectrum without{spectra[0].frequency, std::vector<double>(bins), static_cast<int>(n - 1)};
  std::vector<double> alpha(n);
  for (std::size_t j = 0; j < n; ++j) {
    for (std::size_t k = 0; k < bins; ++k)
      without.power[k] = (total[k] - spectra[j].power[k]) / double(n - 1);
    const SlopeFit fit = fit_power_law_slope(without, f_min, f_max);
    if (!fit.valid) return nan;
    alpha[j] = fit.alpha;
  }
  const double mean = std::accumulate(alpha.begin(), alpha.end(), 0.0) / double(n);
  double ss = 0.0;
  for (const double a : alpha) ss += (a - mean) * (a - mean);
  return std::sqrt(double(n - 1) / double(n) * ss);
}

}  // namespace fallens
