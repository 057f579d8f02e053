// Power spectra of sampled time series (e.g. the wall-pressure series, DESIGN.md section 3):
// Welch's averaged, Hann-windowed periodogram computed with FFTW, power-law slopes, and
// ensemble means.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <vector>

namespace fallens {

// One-sided power spectral density in units of x^2 per Hz, f_k = k/(n dt), k = 0..n/2.
struct Spectrum {
  std::vector<double> frequency;
  std::vector<double> power;
  int segments = 0;  // number of segments averaged; 0 (and both vectors empty) if too short
};

// Welch estimator for a fixed segment length n and sample interval dt.
//
// Segments of n samples start every step = max(1, round(n (1 - overlap))) samples (samples after
// the last whole segment are not used). Each segment has its own mean removed, is multiplied by a
// periodic Hann window w and transformed; the periodograms are averaged and scaled by
// dt/sum(w^2), with interior bins doubled for the one-sided form. Then
//   sum_k power_k / (n dt) = sum_j (w_j x_j)^2 / sum_j w_j^2  (x mean-removed; averaged over
//   segments),
// whose expectation for a stationary signal is the variance of the mean-removed segment
// (Parseval; exact for a sinusoid on a bin).
//
// Threading: the FFTW plan is made once, in the constructor, and reused for every series.
// FFTW's planner (plan creation and destruction) is not thread-safe; constructors and
// destructors of WelchEstimator serialise it among themselves with a lock, but any other code
// calling the FFTW planner must not run at the same time. estimate() uses the object's own
// buffers, so one object must not be used by two threads at once; distinct objects may.
class WelchEstimator {
 public:
  // Throws std::invalid_argument unless segment_length >= 2, dt > 0 and 0 <= overlap < 1.
  WelchEstimator(std::size_t segment_length, double dt, double overlap = 0.5);
  ~WelchEstimator();
  WelchEstimator(WelchEstimator&&) noexcept;
  WelchEstimator& operator=(WelchEstimator&&) noexcept;
  WelchEstimator(const WelchEstimator&) = delete;
  WelchEstimator& operator=(const WelchEstimator&) = delete;

  // A moved-from estimator may only be destroyed or assigned to.
  Spectrum estimate(std::span<const double> series) const;

  std::size_t segment_length() const;
  std::size_t step() const;  // samples between segment starts
  double dt() const;

 private:
  struct Plan;  // FFTW plan, buffers and window; keeps fftw3.h out of this header
  std::unique_ptr<Plan> plan_;
};

// Least-squares line ln P = c - alpha ln f over the bins with f in [f_min, f_max], f > 0 and
// P > 0 (P ~ f^-alpha). alpha_stderr comes from the residual scatter. valid = false (alpha NaN)
// with fewer than 4 such bins.
struct SlopeFit {
  double alpha;
  double alpha_stderr;
  int points;
  bool valid;
};
SlopeFit fit_power_law_slope(const Spectrum& spectrum, double f_min, double f_max);

// Leave-one-out jackknife standard error of the slope alpha of the mean of several spectra, as
// fit_power_law_slope over [f_min, f_max] gives it. SlopeFit::alpha_stderr of the mean spectrum
// sees only that spectrum's scatter about the power law: it leaves out how much alpha moves from
// one set of runs (seeds) to another, and it treats the bins as independent while adjacent Welch
// bins are correlated (overlapping Hann segments), which makes it low by itself. Refitting with
// each spectrum left out measures the slope's spread over the spectra directly, both effects in:
// with n spectra, alpha_(j) the slope of the mean of all but spectrum j and alpha_(.) the mean
// of the alpha_(j),
//   SE_jack = sqrt((n - 1)/n * sum_j (alpha_(j) - alpha_(.))^2).
// The mean without j is (sum of all - spectrum j)/(n - 1): O(n bins) in all. NaN for fewer than
// 2 spectra or when any leave-one-out fit is invalid (fewer than 4 usable bins). The spectra
// must share one frequency axis, as for mean_spectrum (std::invalid_argument otherwise).
double jackknife_slope_stderr(std::span<const Spectrum> spectra, double f_min, double f_max);

// Per-bin mean of several spectra and its standard error, sample sd / sqrt(count) (NaN for a
// single spectrum, which has no spread to estimate it from).
struct MeanSpectrum {
  std::vector<double> frequency;
  std::vector<double> mean;
  std::vector<double> stderr_;
  int count = 0;
};
// All spectra must share one frequency axis (same length, bins equal to 1e-12 relative);
// otherwise std::invalid_argument names the first mismatching spectrum and bin. Spectra with no
// segments have an empty axis, so leave them out first. No spectra gives count 0, empty vectors.
MeanSpectrum mean_spectrum(std::span<const Spectrum> spectra);

}  // namespace fallens
