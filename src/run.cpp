#include "fallens/run.hpp"

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <memory>
#include <optional>

#include "fallens/continuum_model.hpp"
#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/observers/blocks_and_cracks.hpp"
#include "fallens/observers/energy_balance.hpp"
#include "fallens/observers/packing_fraction.hpp"
#include "fallens/observers/pile_top.hpp"
#include "fallens/observers/snapshot_recorder.hpp"
#include "fallens/observers/wall_pressure.hpp"

namespace fallens {
namespace {

// A crack must stay open this long, in units of sqrt(d/g), to be lasting (Crack::lasting), and
// the first lasting crack ends the compact-pile fit (collect()): 5 ms for the 1.5 mm beads.
constexpr double kLastingCrack = 0.4;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

// CPU time of this thread: runs of an ensemble may share a process, one per worker thread.
double thread_cpu_seconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// sqrt(<v^2>) at t = 0, the end of the relaxation (paper II B 3: about 0.05 m/s).
class RmsSpeedAtRemoval final : public Observer {
 public:
  [[nodiscard]] std::vector<double> sample_times() const override { return {0.0}; }
  void on_sample(const Snapshot& s, const SnapshotContext&) override {
    if (s.time != 0.0 || s.vx.empty()) return;
    double sum = 0.0;
    for (size_t i = 0; i < s.vx.size(); ++i) sum += s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i];
    v_rms = std::sqrt(sum / static_cast<double>(s.vx.size()));
  }
  double v_rms = kNaN;  // stays NaN if the run stopped before t = 0
};

// The observers the scene asks for; the others are never built. The engine keeps pointers to
// them, hence no copies.
struct Measurements {
  RmsSpeedAtRemoval speed_at_removal;
  std::optional<PackingFraction> packing;
  std::optional<WallPressure> pressure;
  std::optional<PileTop> top;
  std::optional<BlocksAndCracks> cracks;
  std::optional<EnergyBalance> energy;
  std::optional<SnapshotRecorder> snapshots;

  Measurements(const Scene& scene, Engine& engine) {
    const MeasurementSpec& m = scene.measure;
    const double t_end = scene.protocol.t_end;
    engine.add_observer(speed_at_removal);
    if (m.packing.enabled) engine.add_observer(packing.emplace(m.packing, scene.radius()));
    if (m.pressure.enabled)
      engine.add_observer(pressure.emplace(m.pressure, wall_segments(scene, m.pressure.segment_layers), t_end));
    // The pile top's bottom and the cracks need the same blocks at the times they share.
    const auto blocks = std::make_shared<BlockFinder>(m.cracks);
    if (m.top.enabled) engine.add_observer(top.emplace(m.top, m.cracks, t_end, blocks));
    if (m.cracks.enabled)
      engine.add_observer(cracks.emplace(m.cracks, t_end, scene.gravity, initial_pile_height(scene), blocks));
    if (m.energy.enabled) engine.add_observer(energy.emplace(m.energy, t_end, engine.counters()));
    if (m.snapshots.enabled) engine.add_observer(snapshots.emplace(m.snapshots));
  }
  Measurements(const Measurements&) = delete;
  Measurements& operator=(const Measurements&) = delete;
};

// Runs to t_end in one call, or in 100 steps with a progress report after each. Stepping only
// adds stopping points to run_until, which processes the same events in the same order. A stop
// request is the engine's alone: it asks the check every few ms and stops between two events.
StopReason run_to_end(Engine& engine, double t_end, const RunOptions& options, Clock::time_point wall_start) {
  const double t_start = engine.time();
  if (!options.progress || !(t_end > t_start)) return engine.run_until(t_end);
  constexpr int kSteps = 100;
  StopReason stop;
  for (int k = 1; k <= kSteps && stop.ok(); ++k) {
    const double t = k == kSteps ? t_end : t_start + (t_end - t_start) * k / kSteps;
    stop = engine.run_until(t);
    options.progress(RunProgress{engine.time(), t_start, t_end, engine.counters().collisions(),
                                 seconds_since(wall_start)});
  }
  return stop;
}

// Gamma of the fall before the first crack (paper III A, Eq. 7: Gamma = exp(-S0 K mu_w)), fitted
// to the centre of mass, h_cm(t) = h_cm(0) + v_cm(0) t - Gamma g t^2/2, not to the top as in
// Fig. 6. The ED pile is a dense hot gas (paper II C 1 ii): after the relaxation single
// particles fly above it, so max(y + a) may follow one particle's free flight for tens of ms,
// and once released the pile dilates, its top lagging behind the centre of mass by tenths of g
// even between frictionless walls (measured: Gamma_top = 0.6-0.8 there, 300 particles). The
// centre of mass feels only the walls (pair impulses cancel), so its Gamma is 1 - F_frict/(M g)
// exactly: 1 between frictionless walls. Its velocity at t = 0 (the relaxed pile still
// breathes, a few mm/s) is measured, not fitted: wall friction builds up during the fall, and a
// free velocity would absorb that curvature (paper scene: v fitted -0.070 m/s against -0.004
// measured, Gamma 0.66 against 0.79). S0 = h0/L with h0 the lattice's height, as in the paper
// ("80 layers so that S0 ~ 3.5"), not h_top(0), which flyers raise by a few d.
FallSummary summarise_fall(const TopResult& top, double t_fit_end, const Scene& scene) {
  FallSummary f;
  f.gamma = f.gamma_stderr = f.K_mu_w = f.K_mu_w_stderr = f.S0 = f.h0 = f.gamma_half = f.rms_residual = kNaN;
  f.t_fit_end = t_fit_end;
  if (top.t.empty() || top.t.front() != 0.0) return f;
  f.h0 = initial_pile_height(scene);
  f.S0 = f.h0 / scene.width;
  // A pile kept on its piston does not fall: there is no Eq. 7 to fit (the fit of a settling
  // pile read Gamma 0.02, K mu_w 4.2, and entered ensemble means as wall friction).
  if (!scene.protocol.remove_piston) return f;
  const FallFit fit = fit_fall(top.t, top.h_cm, scene.gravity, f.S0, t_fit_end, top.v_cm.front());
  f.gamma = fit.gamma;
  f.gamma_stderr = fit.gamma_stderr;
  f.K_mu_w = fit.K_mu_w;
  f.K_mu_w_stderr = fit.K_mu_w_stderr;
  f.points = fit.points;
  f.rms_residual = fit.rms_residual;
  f.gamma_half = fit_fall(top.t, top.h_cm, scene.gravity, f.S0, 0.5 * t_fit_end, top.v_cm.front()).gamma;
  return f;
}

void collect(const Engine& engine, const Measurements& m, const Scene& scene, RunResult& r) {
  const EngineCounters& c = engine.counters();
  r.end_time = engine.time();
  r.pair_collisions = c.pair_collisions;
  r.wall_collisions = c.wall_collisions;
  r.piston_collisions = c.piston_collisions;
  r.shell_crossings = c.shell_crossings;
  r.stale_events = c.stale_events;
  r.tc_collisions = c.tc_collisions;
  r.tc_fraction = c.collisions() > 0 ? static_cast<double>(c.tc_collisions) / static_cast<double>(c.collisions()) : 0.0;
  r.max_overlap = c.max_overlap;
  r.v_rms_t0 = m.speed_at_removal.v_rms;
  r.v_rms_relaxed = r.v_rms_t0 / engine.removal_speed_factor();
  if (m.packing) r.packing = m.packing->result();
  if (m.pressure) r.pressure = m.pressure->result(r.end_time);
  if (m.cracks) {
    r.cracks = m.cracks->cracks();
    r.blocks = m.cracks->accelerations();
  }
  if (m.energy) {
    r.energy = m.energy->result();
    // No sample, no balance: NaN as when energy is not measured, not a perfect 0.
    r.energy_residual = r.energy.t.empty() ? kNaN : r.energy.max_residual;
  }
  if (m.snapshots) r.snapshots = m.snapshots->result();
  const double t_run_end = std::min(r.end_time, scene.protocol.t_end);
  {
    // The stress resets on the time scale of the fall, sqrt(d/g), whatever the initial speeds.
    // A closed crack lasted t_close - t_open: both are the first analysis after the event (its
    // opening, its closing), so the sampling delays cancel on average. A crack still open at
    // the end has lasted at least to the end; what comes after is not known, so it counts only
    // if that much is long enough.
    const double t_unit = scene.gravity > 0.0 ? std::sqrt(scene.particles.diameter / scene.gravity)
                                              : scene.time_unit();
    for (Crack& crack : r.cracks)
      crack.lasting = (crack.t_close >= 0.0 ? crack.t_close : t_run_end) - crack.t_open >= kLastingCrack * t_unit;
  }
  if (m.top) {
    r.top = m.top->result();
    // The model holds while the pile is compact: up to the first lasting crack (paper III B:
    // the stress resets there), or the whole run. Gaps that close within a few analyses are
    // rattling, and fitting only up to them would measure the first milliseconds of the fall,
    // before wall friction has built up.
    double t_fit_end = t_run_end;
    for (const Crack& crack : r.cracks)
      if (crack.lasting) t_fit_end = std::min(t_fit_end, crack.t_open);
    r.fall = summarise_fall(r.top, t_fit_end, scene);
  }
  // The continuum model's verdicts on what was measured (paper III B): each crack's stability
  // by h_d < h0/2, and the product law (Eq. 9) on the blocks against the compact pile's Gamma_0.
  for (Crack& crack : r.cracks) crack.predicted_stable = crack_is_stable(crack.mass_below, 1.0);
  if (r.fall.points > 0 && r.fall.gamma > 0.0)
    for (double product : r.blocks.product)
      r.blocks.product_residual.push_back(product_law_residual(std::span<const double>(&product, 1), r.fall.gamma));
}

}  // namespace

RunResult run_scene(const Scene& scene, const RunOptions& options) {
  const Clock::time_point wall_start = Clock::now();
  const double cpu_start = thread_cpu_seconds();
  RunResult r;
  r.energy_residual = kNaN;
  r.v_rms_t0 = r.v_rms_relaxed = kNaN;
  const auto stop_clocks = [&] {
    r.wall_seconds = seconds_since(wall_start);
    r.cpu_seconds = thread_cpu_seconds() - cpu_start;
  };
  std::unique_ptr<Engine> engine;
  std::unique_ptr<Measurements> measurements;
  try {
    const ParticleArrays initial = build_initial_state(scene);
    r.particles = static_cast<int64_t>(initial.size());
    engine = std::make_unique<Engine>(scene, initial);
    measurements = std::make_unique<Measurements>(scene, *engine);
  } catch (const std::exception& e) {
    r.status = "exception";
    r.message = e.what();
    stop_clocks();
    return r;
  }
  // What was measured before an exception in the run is kept, like after a watchdog stop.
  try {
    if (options.stop_requested) engine->set_stop_check(options.stop_requested);
    const StopReason stop = run_to_end(*engine, scene.protocol.t_end, options, wall_start);
    const bool interrupted = stop.status == RunStatus::kInterrupted;
    r.status = std::string(to_string(stop.status));
    r.message = interrupted ? "stopped on request at t = " + std::to_string(engine->time()) + " s" : stop.message;
  } catch (const std::exception& e) {
    r.status = "exception";
    r.message = e.what();
  }
  collect(*engine, *measurements, scene, r);
  stop_clocks();
  return r;
}

}  // namespace fallens
