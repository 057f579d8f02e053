#pragma once
// Everything one run produced: plain data, filled by the run layer from the engine's counters
// and the observers the scene asked for, then written to HDF5 or gathered by the ensemble.
// Optional parts are empty when the scene did not ask for them.
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace fallens {

// Row-major matrix of doubles.
struct Table {
  size_t rows = 0, cols = 0;
  std::vector<double> data;
  [[nodiscard]] double at(size_t r, size_t c) const { return data[r * cols + c]; }
  [[nodiscard]] bool empty() const { return data.empty(); }
};

struct PackingResult {  // Fig. 4
  std::vector<double> times;    // s
  std::vector<double> heights;  // m, bin centres (container frame, piston top = 0)
  Table fraction;               // [times x heights], relative to close packing pi/(2 sqrt 3)
};

struct PressureResult {  // Fig. 5; N/m (2D: force per unit wall length)
  std::vector<double> segment_bottoms;  // m, lower edges of the wall segments
  double segment_height = 0.0;          // m
  std::vector<double> profile_times;    // s, window ends
  double window = 0.0;                  // s
  Table left_profile, right_profile;    // [profile_times x segments]
  double series_dt = 0.0;               // s
  Table left_series, right_series;      // [segments x samples]: pressure in each sample interval
  std::vector<double> total_series;     // both walls, all heights: normal force per sample / dt
};

struct TopResult {
  std::vector<double> t, h_top, h_bottom;  // s, m: highest particle top and lowest block bottom
  std::vector<double> h_cm;                // m, centre of mass of all particles (the fall fit)
  std::vector<double> v_cm;                // m/s, its velocity (mean vy)
};

struct Crack {
  double t_open = 0.0;            // s, first seen
  double height = 0.0;            // m, gap centre above the pile bottom at opening
  double relative_height = 0.0;   // height / h0, h0 = initial_pile_height (as for S0)
  // Of the particles in blocks at opening, the fraction in the blocks below it: h_d / h0 of the
  // compact pile the continuum model splits (paper III B, sub-piles of heights h_d and h0 - h_d).
  // The geometric height overstates it once the lower part has dilated.
  double mass_below = 0.0;
  double t_close = -1.0;          // s, when it closed; < 0 if still open at the end
  bool stable = false;            // it grew (paper: expected only below h0/2)
  bool predicted_stable = false;  // the continuum criterion h_d < h0/2 (paper III B, Eq. 8), on mass_below
  // It stayed open at least 0.4 sqrt(d/g) (5 ms for the paper's 1.5 mm beads): long enough for
  // the stress to reset, unlike the gaps that rattle open and shut within an analysis or two.
  bool lasting = false;
  std::vector<double> t, width;   // its width over time
};

struct BlockAccelerations {  // Gamma_i of the blocks at the end of the analysis interval
  std::vector<double> t;        // s, one row per analysis time with >= 1 block
  Table gamma;                  // [t x max blocks], NaN where fewer blocks; bottom block first
  std::vector<double> product;  // prod Gamma_i at each t (paper Eq. 9)
  std::vector<double> product_residual;  // prod Gamma_i / Gamma_0 - 1, Gamma_0 from the fall fit
};

struct EnergyResult {
  std::vector<double> t, kinetic, rotational, potential, dissipated;  // J
  double max_residual = 0.0;  // max |E(t) + E_diss(t) - E(t0)| / E(t0) over samples
};

struct Snapshots {
  std::vector<double> times;
  std::vector<Table> positions;  // each [N x 5]: x, y, vx, vy, w
};

// Continuum fit up to the first crack (paper Eq. 7): Gamma from h_cm(t) = h_cm(0) + v t - Gamma g t^2/2
// with v = v_cm(0) measured (the centre of mass: the top of an ED pile is set by flyers and
// dilation, see run.cpp), K mu_w = -ln(Gamma)/S0 with S0 = h0/L and h0 = layers * row height,
// the lattice's height, a partly filled top row counted by its fill (paper II B 3: N = 1562,
// "80 layers so that S0 ~ 3.5").
// Eq. 7 takes Gamma constant, but wall friction builds up during the fall, so the fitted Gamma
// depends on the window: gamma_half is the same fit over its first half, [0, t_fit_end / 2],
// and gamma_half - gamma the model's misfit, which no fit error shows (the paper scene: 0.91
// against 0.81, fit s.e. 0.002). rms_residual is the fit's rms misfit of h_cm (m). Both NaN
// without a fit, and when read from a file written before they existed (0.4 and earlier).
// Every figure is NaN in a run that did not measure the top (no measure.top): 0 would read as
// a measured Gamma, enter ensemble means and satisfy a target_standard_error on gamma.
struct FallSummary {
  static constexpr double kNotMeasured = std::numeric_limits<double>::quiet_NaN();
  double gamma = kNotMeasured, gamma_stderr = kNotMeasured;
  double K_mu_w = kNotMeasured, K_mu_w_stderr = kNotMeasured;
  double S0 = kNotMeasured, h0 = kNotMeasured;  // aspect ratio and initial height (m) at t = 0
  double t_fit_end = kNotMeasured;              // s
  int points = 0;
  double gamma_half = kNotMeasured;
  double rms_residual = kNotMeasured;  // m
};

struct RunResult {
  // Status and error indicators, always present.
  std::string status = "ok";     // to_string(RunStatus) or "exception"
  std::string message;
  double end_time = 0.0;         // s, simulated time reached
  int64_t pair_collisions = 0, wall_collisions = 0, piston_collisions = 0;
  int64_t shell_crossings = 0, stale_events = 0, tc_collisions = 0;
  double tc_fraction = 0.0;      // tc_collisions / collisions
  double max_overlap = 0.0;      // in units of d
  double energy_residual = 0.0;  // from EnergyResult if measured, else NaN
  double v_rms_t0 = 0.0;         // m/s at t = 0
  double v_rms_relaxed = 0.0;    // m/s at t = 0 before protocol.v_rms_at_removal (= v_rms_t0 without)
  double wall_seconds = 0.0, cpu_seconds = 0.0;
  int64_t particles = 0;
  // Measurements the scene asked for.
  PackingResult packing;
  PressureResult pressure;
  TopResult top;
  std::vector<Crack> cracks;
  BlockAccelerations blocks;
  EnergyResult energy;
  Snapshots snapshots;
  FallSummary fall;
};

}  // namespace fallens
