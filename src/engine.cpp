#include "fallens/engine.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>

#include "fallens/collision_rule.hpp"
#include "fallens/pair_search.hpp"
#include "fallens/predictors.hpp"

namespace fallens {

std::string_view to_string(RunStatus s) {
  switch (s) {
    case RunStatus::kOk: return "ok";
    case RunStatus::kInelasticCollapse: return "inelastic_collapse";
    case RunStatus::kEventRateRunaway: return "event_rate_runaway";
    case RunStatus::kTimeStuck: return "time_stuck";
    case RunStatus::kOverlap: return "overlap";
    case RunStatus::kNonFinite: return "non_finite";
    case RunStatus::kEventLimit: return "event_limit";
    case RunStatus::kInterrupted: return "interrupted";
  }
  return "unknown";
}

Energies energies(const Snapshot& s, const SnapshotContext& c) {
  Energies e;
  for (size_t i = 0; i < s.x.size(); ++i) {
    e.kinetic += 0.5 * c.mass * (s.vx[i] * s.vx[i] + s.vy[i] * s.vy[i]);
    e.rotational += 0.5 * c.inertia * s.w[i] * s.w[i];
    e.potential += c.mass * c.gravity * s.y[i];
  }
  return e;
}

Engine::Engine(const Scene& scene, const ParticleArrays& initial)
    : scene_(scene),
      radius_(scene.radius()),
      sigma_(2.0 * scene.radius()),
      mass_(scene.mass()),
      inertia_(scene.inertia()),
      gravity_(scene.gravity),
      width_(scene.width),
      time_unit_(scene.time_unit()),
      min_approach_(sigma_ * kRoundOffApproach * scene.particles.diameter / time_unit_),
      inv_sigma_(1.0 / sigma_),
      inv_mass_(1.0 / mass_),
      shell_half_width_(kShellHalfWidth * sigma_),
      list_sigma_(sigma_ * (1.0 + 1e-9)),
      neighbours_(static_cast<int32_t>(initial.size())),
      queue_(static_cast<int32_t>(initial.size()), static_cast<int32_t>(initial.size()) >= kLargeQueue) {
  static_assert(sizeof(Body) == 64 && alignof(Body) == 64, "a particle record fills one cache line");
  static_assert(offsetof(Body, x) == 0 && offsetof(Body, y) == 8 && offsetof(Body, vx) == 16 &&
                    offsetof(Body, vy) == 24 && offsetof(Body, t) == 32,
                "pair_search reads x, y, vx, vy, t as the first five doubles");
  static_assert(sizeof(EventQueue<PendingEvent>::Event) == 32 && alignof(EventQueue<PendingEvent>::Event) == 32,
                "a particle's event and shell share half a cache line");
  const auto n = static_cast<int32_t>(initial.size());
  bodies_.resize(n);
  now_ = scene.protocol.t_relax > 0.0 ? -scene.protocol.t_relax : 0.0;
  double y_top = 0.0;
  for (int32_t i = 0; i < n; ++i) {
    bodies_[i] = Body{initial.x[i], initial.y[i], initial.vx[i], initial.vy[i], now_, initial.w[i],
                      -kNever, 0, 0};
    y_top = std::max(y_top, initial.y[i]);
  }
  // Rows reach from where the pile can fall by t_end down to a little above its top; the end
  // rows are unbounded, so this only sets how finely the falling pile is resolved.
  const double t_fall = std::max(scene.protocol.t_end, 0.0);
  double v_max = 0.0;
  for (int32_t i = 0; i < n; ++i) v_max = std::max(v_max, std::hypot(initial.vx[i], initial.vy[i]));
  const double drop = 0.5 * gravity_ * t_fall * t_fall + v_max * t_fall;
  const double rise = v_max * v_max / (2.0 * std::max(gravity_, 1e-300));
  grid_ = CellGrid::make(width_, sigma_ + 2.0 * shell_half_width_, -drop - sigma_,
                         y_top + std::min(rise, 100 * sigma_) + 2 * sigma_, n,
                         std::max<int64_t>(4096, 8 * static_cast<int64_t>(n)));
  // Every particle starts at the centre of its shell; the shell frame starts at rest at 0.
  frame_.t0 = now_;
  for (int32_t i = 0; i < n; ++i) {
    queue_.payload(i).shell = ShellCentre{bodies_[i].x, bodies_[i].y};
    bodies_[i].cell = grid_.cell(grid_.column_of(bodies_[i].x), grid_.row_of(bodies_[i].y));
    grid_.insert(i, bodies_[i].cell);
    if (link_neighbours(i) >= 0)
      throw std::invalid_argument("particle " + std::to_string(i) + " starts overlapping others: more than " +
                                  std::to_string(kNeighbourSlots) + " neighbours");
  }
  block_size_ = std::max<int64_t>(10000, 10 * static_cast<int64_t>(n));
  prefetch_ = n >= kPrefetch;
  block_start_time_ = now_;
  // Relaxation (paper II B 3): elastic and frictionless everywhere, on the piston.
  relaxing_ = now_ < 0.0;
  if (relaxing_) {
    enter_phase(Phase{kElasticSmooth, &relax_wall_, &relax_wall_, kElasticSmooth, true, false, false, 0.0});
  } else {
    rescale_to_removal_speed();
    enter_phase(fall_phase());
  }
}

Engine::Phase Engine::fall_phase() const {
  const bool piston = !scene_.protocol.remove_piston;
  const bool rough = scene_.pair.rough() || scene_.left_wall.any_rough() || scene_.right_wall.any_rough() ||
                     (piston && scene_.piston.rough());
  const bool dissipative = scene_.pair.dissipative() || scene_.left_wall.any_dissipative() ||
                           scene_.right_wall.any_dissipative() || (piston && scene_.piston.dissipative());
  return Phase{scene_.pair, &scene_.left_wall, &scene_.right_wall, scene_.piston, piston,
               rough, dissipative, scene_.stability.t_c};
}

void Engine::add_observer(Observer& observer) {
  observers_.push_back(&observer);
  if (observer.wants_collisions()) collision_observers_.push_back(&observer);
  for (double t : observer.sample_times())
    if (t >= now_) sample_times_.push_back(t);
  std::sort(sample_times_.begin(), sample_times_.end());
  sample_times_.erase(std::unique(sample_times_.begin(), sample_times_.end()), sample_times_.end());
  next_sample_ = 0;
}

void Engine::rescale_to_removal_speed() {
  const double target = scene_.protocol.v_rms_at_removal;
  if (!(target > 0.0) || bodies_.empty()) return;
  double sum = 0.0;
  for (Body& b : bodies_) {
    fly(b, now_);
    sum += b.vx * b.vx + b.vy * b.vy;
  }
  if (!(sum > 0.0)) return;  // a pile at rest has no direction to scale
  // One factor for all: the relaxed velocity field keeps its shape, only its temperature is set.
  const double f = target / std::sqrt(sum / static_cast<double>(bodies_.size()));
  removal_speed_factor_ = f;
  for (Body& b : bodies_) {
    b.vx *= f;
    b.vy *= f;
    b.w *= f;
  }
}

void Engine::enter_phase(const Phase& phase) {
  phase_ = phase;
  // Synchronise everyone at the switch: the coefficients and the piston change for all.
  for (int32_t i = 0; i < size(); ++i) fly(bodies_[i], now_);
  for (int32_t i = 0; i < size(); ++i) predict(i);
}

inline void Engine::fly(Body& b, double t) const {
  const double dt = t - b.t;
  b.x += b.vx * dt;
  b.y += (b.vy - 0.5 * gravity_ * dt) * dt;
  b.vy -= gravity_ * dt;
  b.t = t;
}

// a if c, else b, both computed and picked by a bit mask, which the compiler cannot turn into
// a branch (a ternary it may).
static inline double select(bool c, double a, double b) {
  const uint64_t mask = 0 - static_cast<uint64_t>(c);
  return std::bit_cast<double>((std::bit_cast<uint64_t>(a) & mask) | (std::bit_cast<uint64_t>(b) & ~mask));
}

// The three steps of a prediction are forced inline: as calls (GCC would not inline them) the
// prediction passed through memory and the paper's scene ran 7 % slower.
[[gnu::always_inline]] inline Engine::Prediction Engine::sideways_event(int32_t i) const {
  const Body& b = bodies_[i];
  // The nearer of the wall and the shell's side, one linear flight to either.
  const ShellCentre shell = this->shell(i);  // a copy: the filing rewrites the record
  const double h = shell_half_width_;
  // Selects, not branches: the sign of vx is a coin toss to the branch predictor (2 % on the
  // paper's scene). A ball at rest sideways (vx = 0) gets kNever from time_to_plane.
  const bool leftward = b.vx < 0.0;
  const double wall = select(leftward, b.x - radius_, width_ - radius_ - b.x);
  const double side = select(leftward, b.x - (shell.x - h), shell.x + h - b.x);
  const int32_t wall_kind = leftward ? kLeftWall : kRightWall;
  Prediction p{kNever, kNone, 0, shell};
  const double dt = time_to_plane(std::min(wall, side), std::fabs(b.vx));
  if (dt < p.best) {
    p.best = dt;
    p.partner = wall <= side ? wall_kind : kShellExit;
  }
  return p;
}

// The contact search of particle i, to beat the earliest event found so far.
[[gnu::always_inline]] inline PairSearch Engine::pair_search(int32_t i, double best) const {
  const Body& b = bodies_[i];
  return PairSearch{FlightState{b.x, b.y, b.vx, b.vy, b.t}, neighbours_.ids(i), neighbours_.count(i), best, -1};
}

// The winner of a contact search, if one beat the events found before it.
[[gnu::always_inline]] inline void Engine::take_pair_contact(Prediction& p, const PairSearch& s) const {
  if (s.winner < 0) return;
  p.best = s.best;
  p.partner = s.ids[s.winner];
  p.partner_collisions = bodies_[p.partner].collisions;
}

[[gnu::always_inline]] inline void Engine::finish_prediction(int32_t i, Prediction p) {
  const Body& b = bodies_[i];
  double& best = p.best;
  const auto consider = [&](double dt, int32_t kind) {
    if (dt < best) {
      best = dt;
      p.partner = kind;
    }
  };
  // Vertically, the shell's top or bottom at height +- h above its moving centre, where the
  // height z is a parabola under gravity g - a >= 0 (a rise that stays below the top comes
  // back down to the bottom), and the piston. Each root is taken only if the flight can reach
  // that far before the earliest event so far: rising by at most max(v, 0) t, falling by at
  // most max(-v, 0) t + g t^2 / 2. The margin in the lists' sigma covers the round-off.
  const double h = shell_half_width_;
  const double z = b.y - (p.shell.y + frame_.y(b.t)), vz = b.vy - frame_.vy(b.t), gz = gravity_ - frame_.a;
  if (!(std::max(vz, 0.0) * best < h - z && (std::max(-vz, 0.0) + 0.5 * gz * best) * best < h + z)) {
    const double up = time_to_ceiling(z, vz, gz, h);
    consider(up < kNever ? up : time_to_floor(z, vz, gz, -h), kShellExit);
  }
  if (phase_.piston_present && !((std::max(-b.vy, 0.0) + 0.5 * gravity_ * best) * best < b.y - radius_))
    consider(time_to_floor(b.y, b.vy, gravity_, radius_), kPiston);
  queue_.update(i, b.t + best, PendingEvent{p.partner, p.partner_collisions, p.shell});
}

void Engine::predict(int32_t i) {
  Prediction p = sideways_event(i);
  PairSearch s = pair_search(i, p.best);
  s.winner = earliest_pair_contact(s.flight, &bodies_.data()->x, kBodyStride, s.ids, s.count, gravity_, sigma_,
                                   min_approach_, s.best);
  take_pair_contact(p, s);
  finish_prediction(i, p);
}

void Engine::predict_partners(int32_t i, int32_t j) {
  Prediction p = sideways_event(i), q = sideways_event(j);
  PairSearch si = pair_search(i, p.best), sj = pair_search(j, q.best);
  earliest_pair_contacts(si, sj, &bodies_.data()->x, kBodyStride, gravity_, sigma_, min_approach_);
  take_pair_contact(p, si);
  take_pair_contact(q, sj);
  finish_prediction(i, p);
  finish_prediction(j, q);
}

StopReason Engine::run_until(double t_target) {
  StopReason stop;
  while (true) {
    // The phase, not the clock: a stop exactly at an event at t = 0 leaves now_ = 0 in the
    // relaxation, and the next call must still make the switch.
    const bool relaxing = relaxing_;
    double segment_end = t_target;
    if (relaxing) segment_end = std::min(segment_end, 0.0);
    if (next_sample_ < sample_times_.size())
      segment_end = std::min(segment_end, sample_times_[next_sample_]);
    if (phase_.rough) {
      stop = collision_observers_.empty() ? advance_to<true, false>(segment_end)
                                          : advance_to<true, true>(segment_end);
    } else {
      stop = collision_observers_.empty() ? advance_to<false, false>(segment_end)
                                          : advance_to<false, true>(segment_end);
    }
    if (!stop.ok()) return stop;
    now_ = segment_end;
    const bool removal = relaxing && now_ >= 0.0;
    if (removal) rescale_to_removal_speed();  // before the t = 0 samples see the velocities
    while (next_sample_ < sample_times_.size() && sample_times_[next_sample_] <= now_) {
      const Snapshot snap = snapshot(sample_times_[next_sample_]);
      const SnapshotContext ctx = context();
      for (Observer* o : observers_) o->on_sample(snap, ctx);
      ++next_sample_;
    }
    if (removal) {
      // t = 0 (paper II B 3): the piston goes, dissipation and friction switch on.
      enter_phase(fall_phase());
      relaxing_ = false;
    }
    if (now_ >= t_target) break;
  }
  stop.time = now_;
  return stop;
}

template <bool Rough, bool Observed>
StopReason Engine::advance_to(double t_stop) {
  StopReason stop;
  while (queue_.top_time() <= t_stop) {
    const int32_t i = queue_.top();
    const double t = queue_.event(i).time;
    const PendingEvent e = queue_.event(i).what;
    if (prefetch_) prefetch_event_data(e.partner);
    if (++block_events_ >= block_size_ && !watchdog(t, stop)) return stop;
    if (e.partner >= 0) {
      if (bodies_[e.partner].collisions != e.partner_collisions) {
        ++counters_.stale_events;  // the partner changed course since this was predicted
        fly(bodies_[i], t);
        predict(i);
        continue;
      }
      if (!collide_pair<Rough, Observed>(i, e.partner, t, stop)) return stop;
    } else if (e.partner >= kPiston) {
      if (!collide_boundary<Rough, Observed>(i, e.partner, t, stop)) return stop;
    } else {
      fly(bodies_[i], t);
      if (!rebuild_neighbours(i, t, stop)) return stop;
      predict(i);
      if (counters_.shell_crossings - frame_crossings_ > size()) follow_pile(t);
    }
    if (prefetch_) walk_next_bucket();  // its second step this event
    if (scene_.stability.max_events > 0 && counters_.collisions() >= scene_.stability.max_events) {
      stop = {RunStatus::kEventLimit, "reached max_events = " + std::to_string(scene_.stability.max_events), t};
      now_ = t;
      return stop;
    }
  }
  return stop;
}

// One step of the walk of the bucket ahead (EventQueue::prefetch_next_bucket), and the
// particle and list of the id it stepped over: an early start on the stage below.
void Engine::walk_next_bucket() {
  const int32_t id = queue_.prefetch_next_bucket();
  if (id >= 0) {
    __builtin_prefetch(&bodies_[id]);
    __builtin_prefetch(neighbours_.ids(id));
  }
}

// Large systems miss cache on every event, so the data of coming events is fetched in stages,
// each using what the previous one brought: while the bucket ahead is walked, its events (the
// queue's records, which hold the shells), particles and lists; when it starts draining, the
// particles and lists of its events and of their partners, and the partners' records; for the
// likely next event (the runner-up, passing over the top's partner, whose mirror event this
// collision makes stale), the particles on its list and on its partner's list.
void Engine::prefetch_event_data(int32_t top_partner) {
  walk_next_bucket();
  if (queue_.drained_buckets() != prefetched_bucket_) {
    prefetched_bucket_ = queue_.drained_buckets();
    for (int32_t m = 0, n = queue_.current_count(); m < n; ++m) {
      const int32_t k = queue_.current_id(m);
      __builtin_prefetch(&bodies_[k]);
      __builtin_prefetch(neighbours_.ids(k));
      const int32_t q = queue_.event(k).what.partner;
      if (q >= 0) {
        __builtin_prefetch(&bodies_[q]);
        __builtin_prefetch(neighbours_.ids(q));
        queue_.prefetch_event(q);
      }
    }
  }
  const int32_t k = queue_.runner_up(top_partner);
  if (k >= 0) {
    prefetch_neighbours(k);
    const int32_t q = queue_.event(k).what.partner;
    if (q >= 0) prefetch_neighbours(q);
  }
}

void Engine::prefetch_neighbours(int32_t i) {
  const int32_t* ids = neighbours_.ids(i);
  for (int32_t m = 0, n = neighbours_.count(i); m < n; ++m) __builtin_prefetch(&bodies_[ids[m]]);
}

bool Engine::watchdog(double t, StopReason& stop) {
  const double span = t - block_start_time_;
  const double n = static_cast<double>(size());
  const double min_span = static_cast<double>(block_events_) * time_unit_ /
                          (scene_.stability.max_rate_per_particle * n);
  const int64_t events = block_events_;
  block_events_ = 0;
  block_start_time_ = t;
  if (stop_check_ && stop_check_()) {
    stop.status = RunStatus::kInterrupted;
    stop.message = "stop requested";
    stop.time = now_ = t;
    return false;
  }
  if (span >= min_span) return true;
  std::ostringstream msg;
  msg << events << " events within " << span << " s at t = " << t << " s (limit "
      << scene_.stability.max_rate_per_particle << " events per particle per time unit of " << time_unit_ << " s)";
  if (phase_.t_c <= 0.0 && phase_.dissipative) {
    stop.status = RunStatus::kInelasticCollapse;
    msg << "; the TC model is off (t_c = 0) in a dissipative phase";
  } else if (span <= 0.0) {
    stop.status = RunStatus::kTimeStuck;
  } else {
    stop.status = RunStatus::kEventRateRunaway;
  }
  stop.message = msg.str();
  stop.time = t;
  now_ = t;
  return false;
}

// Records the largest overlap seen at a collision (in d); beyond the tolerance the run stops.
// `who` names the contact; it is called only when the run stops, off the common path.
template <class Who>
bool Engine::within_overlap_tolerance(double overlap, double t, StopReason& stop, Who who) {
  if (overlap <= counters_.max_overlap) return true;
  counters_.max_overlap = overlap;
  if (overlap <= scene_.stability.overlap_tolerance) return true;
  std::ostringstream msg;
  msg << who() << " overlap by " << overlap << " d at t = " << t << " s (tolerance "
      << scene_.stability.overlap_tolerance << " d)";
  stop = {RunStatus::kOverlap, msg.str(), t};
  now_ = t;
  return false;
}

void Engine::notify(const CollisionRecord& record) {
  for (Observer* o : collision_observers_) o->on_collision(record);
}

template <bool Rough, bool Observed>
bool Engine::collide_pair(int32_t i, int32_t j, double t, StopReason& stop) {
  Body& b1 = bodies_[i];
  Body& b2 = bodies_[j];
  fly(b1, t);
  fly(b2, t);
  const double rx = b1.x - b2.x, ry = b1.y - b2.y;
  const double dist = std::sqrt(rx * rx + ry * ry);
  const double inv_dist = 1.0 / dist;
  const double nx = rx * inv_dist, ny = ry * inv_dist;
  if (!within_overlap_tolerance((sigma_ - dist) * inv_sigma_, t, stop, [&] {
        return "particles " + std::to_string(i) + " and " + std::to_string(j);
      }))
    return false;
  // TC model: a particle that collided less than t_c ago collides elastically and smoothly.
  const bool tc = phase_.t_c > 0.0 && (t - b1.t_last_collision < phase_.t_c || t - b2.t_last_collision < phase_.t_c);
  const ContactCoefficients& c = tc ? kElasticSmooth : phase_.pair;
  const ContactBody p1{b1.vx, b1.vy, b1.w, radius_, mass_}, p2{b2.vx, b2.vy, b2.w, radius_, mass_};
  // Energy is booked only where it can be lost: an elastic smooth collision keeps it exactly.
  const bool lossy = !tc && c.dissipative();
  const auto pair_energy = [&] {
    return 0.5 * mass_ * (b1.vx * b1.vx + b1.vy * b1.vy + b2.vx * b2.vx + b2.vy * b2.vy) +
           0.5 * inertia_ * (b1.w * b1.w + b2.w * b2.w);
  };
  const double e_before = lossy ? pair_energy() : 0.0;
  const Impulse dp = Rough ? collision_impulse(nx, ny, p1, p2, c) : smooth_collision_impulse(nx, ny, p1, p2, c.eps);
  const double dvx = dp.px * inv_mass_, dvy = dp.py * inv_mass_;
  b1.vx += dvx;
  b1.vy += dvy;
  b2.vx -= dvx;
  b2.vy -= dvy;
  if constexpr (Rough) {
    const double dw = spin_change(dp, radius_, inertia_);
    b1.w += dw;
    b2.w += dw;  // Eq. (1d): the same expression for the partner
  }
  if (!std::isfinite(b1.vx + b1.vy + b2.vx + b2.vy + b1.w + b2.w)) {
    std::ostringstream msg;
    msg << "non-finite velocity after the collision of " << i << " and " << j << " at t = " << t << " s";
    stop = {RunStatus::kNonFinite, msg.str(), t};
    now_ = t;
    return false;
  }
  const double e_after = lossy ? pair_energy() : 0.0;
  counters_.energy_dissipated += e_before - e_after;
  ++counters_.pair_collisions;
  counters_.tc_collisions += tc;
  ++b1.collisions;
  ++b2.collisions;
  b1.t_last_collision = b2.t_last_collision = t;
  if constexpr (Observed) {
    notify(CollisionRecord{t, i, j, dp.px, dp.py, nx, ny, b1.x - radius_ * nx, b1.y - radius_ * ny,
                           e_before - e_after, tc});
  }
  predict_partners(i, j);
  return true;
}

template <bool Rough, bool Observed>
bool Engine::collide_boundary(int32_t i, int32_t kind, double t, StopReason& stop) {
  Body& b = bodies_[i];
  fly(b, t);
  double nx = 0.0, ny = 0.0, cx = b.x, cy = b.y, gap = 0.0;
  const ContactCoefficients* coeff;
  Partner partner;
  if (kind == kLeftWall) {
    nx = 1.0; cx = 0.0; gap = b.x - radius_;
    coeff = &phase_.left->at(b.y);
    partner = Partner::kLeftWall;
  } else if (kind == kRightWall) {
    nx = -1.0; cx = width_; gap = width_ - radius_ - b.x;
    coeff = &phase_.right->at(b.y);
    partner = Partner::kRightWall;
  } else {
    ny = 1.0; cy = 0.0; gap = b.y - radius_;
    coeff = &phase_.piston;
    partner = Partner::kPiston;
    // A particle touching the piston and rising at vy comes back after 2 vy/g (time_to_floor);
    // below the clock's resolution that flight takes no time, and the particle would arrive with
    // vy instead of -vy, so that Eq. 2 pulls it down. It arrives with -vy, as the exact flight.
    if (b.vy > 0.0) b.vy = -b.vy;
  }
  if (!within_overlap_tolerance(-gap * inv_sigma_, t, stop,
                                [&] { return "particle " + std::to_string(i) + " and a boundary"; }))
    return false;
  const bool tc = phase_.t_c > 0.0 && t - b.t_last_collision < phase_.t_c;
  const ContactCoefficients& c = tc ? kElasticSmooth : *coeff;
  const ContactBody p{b.vx, b.vy, b.w, radius_, mass_};
  constexpr ContactBody wall{0.0, 0.0, 0.0, 0.0, kNever};
  const bool lossy = c.dissipative();
  const auto energy = [&] { return 0.5 * mass_ * (b.vx * b.vx + b.vy * b.vy) + 0.5 * inertia_ * b.w * b.w; };
  const double e_before = lossy ? energy() : 0.0;
  const Impulse dp = Rough ? collision_impulse(nx, ny, p, wall, c) : smooth_collision_impulse(nx, ny, p, wall, c.eps);
  b.vx += dp.px * inv_mass_;
  b.vy += dp.py * inv_mass_;
  if constexpr (Rough) b.w += spin_change(dp, radius_, inertia_);
  if (!std::isfinite(b.vx + b.vy + b.w)) {
    std::ostringstream msg;
    msg << "non-finite velocity after a boundary collision of " << i << " at t = " << t << " s";
    stop = {RunStatus::kNonFinite, msg.str(), t};
    now_ = t;
    return false;
  }
  const double e_after = lossy ? energy() : 0.0;
  counters_.energy_dissipated += e_before - e_after;
  if (kind == kPiston) ++counters_.piston_collisions;
  else ++counters_.wall_collisions;
  counters_.tc_collisions += tc;
  ++b.collisions;
  b.t_last_collision = t;
  if constexpr (Observed) {
    notify(CollisionRecord{t, i, static_cast<int32_t>(partner), dp.px, dp.py, nx, ny, cx, cy,
                           e_before - e_after, tc});
  }
  predict(i);
  return true;
}

// The particle left its shell: a new shell around where it is, and a new list of the
// particles whose shells come within sigma of it. Its course is unchanged, so every pending
// event stays valid; its own is predicted afresh by the caller.
bool Engine::rebuild_neighbours(int32_t i, double t, StopReason& stop) {
  Body& b = bodies_[i];
  neighbours_.unlink_all(i);
  grid_.remove(i, b.cell);
  ShellCentre& own = queue_.payload(i).shell;
  own = ShellCentre{b.x, b.y - frame_.y(t)};
  b.cell = grid_.cell(grid_.column_of(b.x), grid_.row_of(own.y));
  grid_.insert(i, b.cell);
  ++counters_.shell_crossings;
  if (link_neighbours(i) < 0) return true;
  // Impossible without overlap (the packing bound in neighbour_lists.hpp).
  std::ostringstream msg;
  msg << "particles overlap near particle " << i << " at t = " << t << " s: more than " << kNeighbourSlots
      << " neighbours";
  stop = {RunStatus::kOverlap, msg.str(), t};
  now_ = t;
  return false;
}

// Links particle i with every particle filed in the grid whose shell comes within sigma of its
// own (cells are >= sigma + 2h, so the 3x3 block around its cell holds them all). Returns -1,
// or a particle that found a list full.
int32_t Engine::link_neighbours(int32_t i) {
  const ShellCentre& own = shell(i);
  const int32_t cy = bodies_[i].cell / grid_.nx, cx = bodies_[i].cell - cy * grid_.nx;
  for (int32_t r = std::max(cy - 1, 0); r <= std::min(cy + 1, grid_.ny - 1); ++r)
    for (int32_t c = std::max(cx - 1, 0); c <= std::min(cx + 1, grid_.nx - 1); ++c)
      for (int32_t j = grid_.head[grid_.cell(c, r)]; j >= 0; j = grid_.next[j])
        if (j != i && shells_within(shell(j).x - own.x, shell(j).y - own.y, shell_half_width_, list_sigma_) &&
            !neighbours_.link(i, j))
          return j;
  return -1;
}

// Many particles left their shells since the frame was last set: the pile's fall may have
// changed. The frame would take the mean vertical velocity now and the mean deceleration since
// then (within [0, g], so shells see a non-negative gravity), its height kept continuous so
// every particle stays inside its shell. Setting it means predicting every event afresh, so it
// is kept as it is when the new motion would have moved the shells by less than h/10 over the
// same time: the crossings then come from the particles' own agitation (a gas), not the fall.
void Engine::follow_pile(double t) {
  frame_crossings_ = counters_.shell_crossings;
  double sum_vy = 0.0;
  for (Body& b : bodies_) {
    fly(b, t);
    sum_vy += b.vy;
  }
  const double mean_vy = sum_vy / size();
  const double elapsed = t - frame_.t0;
  const double a = elapsed > 0.0 ? std::clamp((frame_.v - mean_vy) / elapsed, 0.0, std::max(gravity_, 0.0)) : frame_.a;
  const double drift = std::fabs(mean_vy - frame_.vy(t)) * elapsed + 0.5 * std::fabs(a - frame_.a) * elapsed * elapsed;
  if (drift < 0.1 * shell_half_width_) return;
  frame_ = ShellFrame{t, frame_.y(t), mean_vy, a};
  for (int32_t i = 0; i < size(); ++i) predict(i);
}

Snapshot Engine::snapshot(double t) const {
  Snapshot s;
  s.time = t;
  const size_t n = bodies_.size();
  s.x.resize(n); s.y.resize(n); s.vx.resize(n); s.vy.resize(n); s.w.resize(n);
  for (size_t i = 0; i < n; ++i) {
    Body b = bodies_[i];
    fly(b, t);
    s.x[i] = b.x; s.y[i] = b.y; s.vx[i] = b.vx; s.vy[i] = b.vy; s.w[i] = b.w;
  }
  return s;
}

SnapshotContext Engine::context() const {
  return {radius_, mass_, inertia_, gravity_, width_, phase_.piston_present};
}

size_t Engine::bytes() const {
  return bodies_.capacity() * sizeof(Body) + neighbours_.bytes() + grid_.bytes() + queue_.bytes();
}

}  // namespace fallens
