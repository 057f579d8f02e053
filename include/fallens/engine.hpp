#pragma once
// The exact event-driven engine: particles fly on parabolas between instantaneous collisions
// (paper II B 2). It knows scenes, observers and nothing of YAML, MPI or HDF5.
#include <algorithm>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "fallens/cell_grid.hpp"
#include "fallens/event_queue.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/neighbour_lists.hpp"
#include "fallens/observer.hpp"
#include "fallens/scene.hpp"

namespace fallens {

struct PairSearch;  // pair_search.hpp: the engine's contact searches, kept out of this header

// How a run ended. Everything but kOk is a watchdog stop with a named cause.
enum class RunStatus : int32_t {
  kOk = 0,
  kInelasticCollapse,   // event rate runaway with the TC model off in a dissipative phase
  kEventRateRunaway,    // events per particle and time unit beyond the stated limit
  kTimeStuck,           // a whole block of events at one instant
  kOverlap,             // two particles (or a particle and a wall) overlap beyond tolerance
  kNonFinite,           // a velocity became NaN or infinite
  kEventLimit,          // the scene's max_events was reached
  kInterrupted,         // the stop check asked to end the run (e.g. Ctrl-C)
};
std::string_view to_string(RunStatus);

struct StopReason {
  RunStatus status = RunStatus::kOk;
  std::string message;
  double time = 0.0;
  [[nodiscard]] bool ok() const { return status == RunStatus::kOk; }
};

struct EngineCounters {
  int64_t pair_collisions = 0;
  int64_t wall_collisions = 0;    // lateral walls
  int64_t piston_collisions = 0;
  int64_t shell_crossings = 0;   // neighbour-list rebuilds (a particle left its shell)
  int64_t stale_events = 0;       // events found invalid when they came up (lazy invalidation)
  int64_t tc_collisions = 0;      // collisions the TC model made elastic and smooth
  double energy_dissipated = 0.0; // J, summed over collisions
  double max_overlap = 0.0;       // largest overlap at a collision, in units of d
  [[nodiscard]] int64_t collisions() const {
    return pair_collisions + wall_collisions + piston_collisions;
  }
};

struct Energies {
  double kinetic = 0.0, rotational = 0.0, potential = 0.0;
  [[nodiscard]] double total() const { return kinetic + rotational + potential; }
};
Energies energies(const Snapshot&, const SnapshotContext&);

class Engine {
 public:
  // `initial` holds the particles at t = -t_relax (or t = 0 without relaxation).
  Engine(const Scene& scene, const ParticleArrays& initial);
  Engine(const Engine&) = delete;  // phases point into the engine's own scene
  Engine& operator=(const Engine&) = delete;

  // Touching pairs approaching slower than kRoundOffApproach times the scene's speed unit
  // d / time_unit do not collide (time_to_pair_contact): |b| = |r.v| below sigma times that
  // speed. A fraction.
  static constexpr double kRoundOffApproach = 1e-12;

  // Observers must outlive the engine's run calls; add them before running.
  void add_observer(Observer& observer);
  // Asked once per watchdog block, which it shortens to at most kStopCheckEvents (a few ms):
  // true ends the run there with status kInterrupted, between two events. Lets a caller stop a
  // run whose simulated time crawls, which no stop between run_until calls would reach.
  static constexpr int64_t kStopCheckEvents = 1 << 14;
  void set_stop_check(std::function<bool()> check) {
    stop_check_ = std::move(check);
    block_size_ = std::min(block_size_, kStopCheckEvents);
  }

  // Runs the protocol to t_end: relaxation on the piston, then the fall.
  StopReason run() { return run_until(scene_.protocol.t_end); }
  // Advances to time t (>= time()), switching phase at t = 0 on the way.
  StopReason run_until(double t);

  [[nodiscard]] double time() const { return now_; }
  [[nodiscard]] const EngineCounters& counters() const { return counters_; }
  [[nodiscard]] const Scene& scene() const { return scene_; }
  [[nodiscard]] bool piston_present() const { return phase_.piston_present; }
  [[nodiscard]] bool spins_active() const { return phase_.rough; }
  // The factor protocol.v_rms_at_removal multiplied every velocity by at t = 0; 1 without it.
  [[nodiscard]] double removal_speed_factor() const { return removal_speed_factor_; }
  // All particles at time t >= time(), by exact flight from their last event (const).
  [[nodiscard]] Snapshot snapshot(double t) const;
  [[nodiscard]] Snapshot snapshot() const { return snapshot(now_); }
  [[nodiscard]] SnapshotContext context() const;
  // Bytes held by particle, event, cell and queue storage.
  [[nodiscard]] size_t bytes() const;
  [[nodiscard]] int32_t size() const { return static_cast<int32_t>(bodies_.size()); }

 private:
  // One particle at its own time t: 64 bytes, aligned so that each is one cache line (a
  // malloc'd array starts 16 bytes into a line, and then a body's counter sat in the next line:
  // a second miss per body touched in large systems).
  struct alignas(64) Body {
    double x, y, vx, vy, t, w, t_last_collision;
    uint32_t collisions;  // bumped at each collision: invalidates others' events with it
    int32_t cell;
  };
  enum EventKind : int32_t {
    kLeftWall = -1, kRightWall = -2, kPiston = -3, kShellExit = -4, kNone = -5,
  };
  struct ShellCentre {
    double x, y;  // y in the shell frame: the centre is at height y + frame_.y(t)
  };
  // What the queue holds for a particle beside its pending event's time. The shell centre
  // rides along because every prediction reads it and then writes the event: one cache line
  // serves both (in large systems a separate array cost a miss per prediction).
  struct PendingEvent {
    int32_t partner;              // particle id >= 0, or an EventKind < 0
    uint32_t partner_collisions;  // the partner's counter when this was predicted
    ShellCentre shell;            // the particle's shell, kept through re-predictions
  };
  // All shells move together with one vertical motion, chosen to follow the pile's mean fall,
  // so a pile falling as a whole leaves its shells rarely. A common motion keeps the distances
  // between shells, and so the neighbour lists, unchanged.
  struct ShellFrame {
    // y(t) = y0 + v (t - t0) - a (t - t0)^2 / 2; v is the particles' mean vy when it was set.
    double t0 = 0.0, y0 = 0.0, v = 0.0, a = 0.0;
    [[nodiscard]] double y(double t) const { return y0 + (v - 0.5 * a * (t - t0)) * (t - t0); }
    [[nodiscard]] double vy(double t) const { return v - a * (t - t0); }
  };
  struct Phase {
    ContactCoefficients pair;
    const WallFrictionMap* left;
    const WallFrictionMap* right;
    ContactCoefficients piston;
    bool piston_present;
    bool rough;        // some contact can change spin
    bool dissipative;  // some contact loses energy
    double t_c;        // TC model duration, 0 = off
  };

  [[nodiscard]] Phase fall_phase() const;
  // At t = 0: all particles to now_, velocities scaled to protocol.v_rms_at_removal (if > 0).
  void rescale_to_removal_speed();
  void enter_phase(const Phase& phase);
  template <bool Rough, bool Observed>
  StopReason advance_to(double t_stop);
  void fly(Body& b, double t) const;
  // A particle's next event, from its list, the walls, its shell and the piston, filed in the
  // queue; in three steps (the sideways event, the pairs, then the vertical events and the
  // filing), so that the partners of a collision can have their contact searches side by side.
  void predict(int32_t i);
  void predict_partners(int32_t i, int32_t j);  // predict(i), then predict(j), bit for bit
  struct Prediction {  // the earliest event found so far
    double best;       // its time from the particle's own time
    int32_t partner;
    uint32_t partner_collisions;
    ShellCentre shell;
  };
  [[nodiscard]] Prediction sideways_event(int32_t i) const;
  [[nodiscard]] PairSearch pair_search(int32_t i, double best) const;
  void take_pair_contact(Prediction& p, const PairSearch& s) const;
  void finish_prediction(int32_t i, Prediction p);
  static constexpr int kBodyStride = sizeof(Body) / sizeof(double);
  template <bool Rough, bool Observed>
  bool collide_pair(int32_t i, int32_t j, double t, StopReason& stop);
  template <bool Rough, bool Observed>
  bool collide_boundary(int32_t i, int32_t kind, double t, StopReason& stop);
  bool rebuild_neighbours(int32_t i, double t, StopReason& stop);
  int32_t link_neighbours(int32_t i);
  void follow_pile(double t);
  bool watchdog(double t, StopReason& stop);
  void prefetch_event_data(int32_t top_partner);
  void walk_next_bucket();
  void prefetch_neighbours(int32_t i);
  [[nodiscard]] const ShellCentre& shell(int32_t i) const { return queue_.event(i).what.shell; }
  template <class Who>
  bool within_overlap_tolerance(double overlap, double t, StopReason& stop, Who who);
  void notify(const CollisionRecord& record);

  Scene scene_;
  double radius_, sigma_, mass_, inertia_, gravity_, width_, time_unit_;
  double min_approach_;  // sigma kRoundOffApproach d / time_unit, in m^2/s
  double inv_sigma_, inv_mass_;
  double shell_half_width_;  // h, see neighbour_lists.hpp
  double list_sigma_;        // sigma with a margin of 1e-9 d for round-off at shell sides
  WallFrictionMap relax_wall_{kElasticSmooth};
  Phase phase_{};
  std::vector<Body> bodies_;
  ShellFrame frame_;
  int64_t frame_crossings_ = 0;       // shell crossings when the frame was last set
  NeighbourLists neighbours_;
  CellGrid grid_;  // of shell centres, cells >= sigma + 2h: used only to rebuild lists
  EventQueue<PendingEvent> queue_;  // one pending event per particle
  EngineCounters counters_;
  double now_ = 0.0;
  // Watchdog block: events since block_start_time_.
  int64_t block_events_ = 0, block_size_ = 0;
  bool relaxing_ = false;  // before t = 0: on the piston, elastic and smooth
  double removal_speed_factor_ = 1.0;
  double block_start_time_ = 0.0;
  // Speed hints for large systems, which leave every result unchanged. From kPrefetch particles
  // on, the engine's data (190 B a particle) outgrow the caches and the engine prefetches the
  // coming events' data. From kLargeQueue on, the queue's list heads (8 B per two particles,
  // 1 MB at 2e5 against a 512 kB L2) do too, and the queue keeps two lists per bucket and
  // files late (paired rounds at 1e6: +7 % and +13 %; at 1e5 they cost 2-3 %).
  static constexpr int32_t kPrefetch = 20000, kLargeQueue = 200000;
  bool prefetch_ = false;
  uint32_t prefetched_bucket_ = ~0u;  // the queue bucket whose records were prefetched
  std::vector<Observer*> observers_;
  std::function<bool()> stop_check_;
  std::vector<Observer*> collision_observers_;
  std::vector<double> sample_times_;  // merged from observers, ascending
  size_t next_sample_ = 0;
};

}  // namespace fallens
