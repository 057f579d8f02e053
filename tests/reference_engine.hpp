#pragma once
// A deliberately simple event-driven engine for a few hundred particles at most, to check the
// Engine's machinery against: no cells, no neighbour lists or shells, no event queue, no
// per-particle times, no vector search. All particles are flown to each event time, and the next
// event is the earliest over every pair, every particle's lateral walls and the piston, found by
// brute force each time. What it shares with the Engine are the pure pieces that have their own
// closed-form tests (predictors, the collision rule, the wall friction map lookup) and the
// protocol of paper II B 3 as engine.cpp runs it:
//   * t in [-t_relax, 0]: on the piston, elastic and smooth everywhere, no TC model;
//   * t = 0: velocities (and spins) scaled by one factor to protocol.v_rms_at_removal if that is
//     > 0; the piston goes if protocol.remove_piston; the scene's coefficients and t_c apply;
//   * an event exactly at t = 0 still belongs to the relaxation;
//   * TC model: a collision at t is elastic and smooth if either partner's last collision (with
//     anything, relaxation included) was less than t_c before t;
//   * a phase in which some contact is rough takes every impulse from collision_impulse, one
//     without from smooth_collision_impulse (they agree to round-off on smooth contacts).
// O(N^2) per event: tens of microseconds for 200 particles.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "fallens/collision_rule.hpp"
#include "fallens/contact.hpp"
#include "fallens/engine.hpp"
#include "fallens/initial_state.hpp"
#include "fallens/observer.hpp"
#include "fallens/predictors.hpp"
#include "fallens/scene.hpp"
#include "fallens/wall_friction_map.hpp"

namespace fallens::reference {

struct Collision {
  double time;
  int32_t i, j;    // particles, or i and a Partner code j < 0
  double px, py;   // impulse on i
  double height;   // of the contact point (container frame)
  bool tc_elastic;
};

class ReferenceEngine {
 public:
  ReferenceEngine(const Scene& scene, const ParticleArrays& initial)
      : scene_(scene),
        radius_(scene.radius()),
        sigma_(2.0 * scene.radius()),
        mass_(scene.mass()),
        inertia_(scene.inertia()),
        gravity_(scene.gravity),
        // The round-off floor on the approach of touching pairs that defines a contact "now"
        // (time_to_pair_contact): the engine's own, a physics constant rather than machinery.
        min_approach_(sigma_ * Engine::kRoundOffApproach * scene.particles.diameter / scene.time_unit()),
        p_(initial),
        last_collision_(initial.size(), -kNever),
        now_(scene.protocol.t_relax > 0.0 ? -scene.protocol.t_relax : 0.0),
        relaxing_(now_ < 0.0) {
    if (!relaxing_) rescale_to_removal_speed();
  }

  // Carries out every event up to and including time t (>= now), switching phase at t = 0 on
  // the way, and appends the collisions to `out` in the order they happened.
  void run_until(double t, std::vector<Collision>& out) {
    if (relaxing_) {
      const Phase relaxation{kElasticSmooth, kElasticSmooth, &relax_wall_, &relax_wall_, true, false, 0.0};
      run_phase(relaxation, std::min(t, 0.0), out);
      if (t < 0.0) return;
      fly_all(0.0);
      rescale_to_removal_speed();
      relaxing_ = false;
    }
    run_phase(fall_phase(), t, out);
  }

  // Goes on from another engine's particles at the time run_until last reached, `state.time`;
  // the times of the last collisions (TC model) are this engine's own.
  void take_particles(const Snapshot& state) {
    p_ = ParticleArrays{state.x, state.y, state.vx, state.vy, state.w};
    now_ = state.time;
  }

  // The factor v_rms_at_removal scaled every velocity by at t = 0; 1 without it.
  [[nodiscard]] double removal_speed_factor() const { return removal_speed_factor_; }

 private:
  struct Phase {
    ContactCoefficients pair, piston;
    const WallFrictionMap* left;
    const WallFrictionMap* right;
    bool piston_present;
    bool rough;  // some contact can change spin
    double t_c;  // 0 = no TC model
  };

  [[nodiscard]] int32_t size() const { return static_cast<int32_t>(p_.size()); }

  [[nodiscard]] Phase fall_phase() const {
    const bool piston = !scene_.protocol.remove_piston;
    const bool rough = scene_.pair.rough() || scene_.left_wall.any_rough() || scene_.right_wall.any_rough() ||
                       (piston && scene_.piston.rough());
    return {scene_.pair, scene_.piston, &scene_.left_wall, &scene_.right_wall, piston, rough, scene_.stability.t_c};
  }

  void fly_all(double t) {
    const double dt = t - now_;
    for (int32_t i = 0; i < size(); ++i) {
      p_.x[i] += p_.vx[i] * dt;
      p_.y[i] += (p_.vy[i] - 0.5 * gravity_ * dt) * dt;
      p_.vy[i] -= gravity_ * dt;
    }
    now_ = t;
  }

  void rescale_to_removal_speed() {
    const double target = scene_.protocol.v_rms_at_removal;
    if (!(target > 0.0) || p_.size() == 0) return;
    double sum = 0.0;
    for (int32_t i = 0; i < size(); ++i) sum += p_.vx[i] * p_.vx[i] + p_.vy[i] * p_.vy[i];
    if (!(sum > 0.0)) return;
    const double f = target / std::sqrt(sum / static_cast<double>(p_.size()));
    removal_speed_factor_ = f;
    for (int32_t i = 0; i < size(); ++i) {
      p_.vx[i] *= f;
      p_.vy[i] *= f;
      p_.w[i] *= f;
    }
  }

  // Carries out every event up to and including t_stop, each the earliest of all candidates
  // (ties go to the lowest particle index, as the Engine's (time, id) order does).
  void run_phase(const Phase& phase, double t_stop, std::vector<Collision>& out) {
    const int32_t n = size();
    while (true) {
      double best = kNever;
      int32_t who = -1, partner = 0;
      const auto consider = [&](double dt, int32_t i, int32_t j) {
        if (dt < best) {
          best = dt;
          who = i;
          partner = j;
        }
      };
      for (int32_t i = 0; i < n; ++i) {
        const double x = p_.x[i], y = p_.y[i], vx = p_.vx[i], vy = p_.vy[i];
        if (vx < 0.0) consider(time_to_plane(x - radius_, -vx), i, static_cast<int32_t>(Partner::kLeftWall));
        if (vx > 0.0)
          consider(time_to_plane(scene_.width - radius_ - x, vx), i, static_cast<int32_t>(Partner::kRightWall));
        if (phase.piston_present)
          consider(time_to_floor(y, vy, gravity_, radius_), i, static_cast<int32_t>(Partner::kPiston));
        for (int32_t j = i + 1; j < n; ++j)
          consider(time_to_pair_contact(x - p_.x[j], y - p_.y[j], vx - p_.vx[j], vy - p_.vy[j], sigma_, min_approach_),
                   i, j);
      }
      if (!(now_ + best <= t_stop)) return;
      fly_all(now_ + best);
      out.push_back(partner >= 0 ? collide_pair(phase, who, partner) : collide_boundary(phase, who, partner));
    }
  }

  [[nodiscard]] bool tc_elastic(const Phase& phase, int32_t i) const {
    return phase.t_c > 0.0 && now_ - last_collision_[i] < phase.t_c;
  }

  Impulse impulse(const Phase& phase, double nx, double ny, const ContactBody& b1, const ContactBody& b2,
                  const ContactCoefficients& c) const {
    return phase.rough ? collision_impulse(nx, ny, b1, b2, c) : smooth_collision_impulse(nx, ny, b1, b2, c.eps);
  }

  Collision collide_pair(const Phase& phase, int32_t i, int32_t j) {
    const double rx = p_.x[i] - p_.x[j], ry = p_.y[i] - p_.y[j];
    const double dist = std::hypot(rx, ry);
    const bool tc = tc_elastic(phase, i) || tc_elastic(phase, j);
    const Impulse dp = impulse(phase, rx / dist, ry / dist, {p_.vx[i], p_.vy[i], p_.w[i], radius_, mass_},
                               {p_.vx[j], p_.vy[j], p_.w[j], radius_, mass_}, tc ? kElasticSmooth : phase.pair);
    p_.vx[i] += dp.px / mass_;
    p_.vy[i] += dp.py / mass_;
    p_.vx[j] -= dp.px / mass_;
    p_.vy[j] -= dp.py / mass_;
    const double dw = spin_change(dp, radius_, inertia_);  // Eq. (1d): the same for both
    p_.w[i] += dw;
    p_.w[j] += dw;
    last_collision_[i] = last_collision_[j] = now_;
    return {now_, i, j, dp.px, dp.py, 0.5 * (p_.y[i] + p_.y[j]), tc};
  }

  Collision collide_boundary(const Phase& phase, int32_t i, int32_t partner) {
    double nx = 0.0, ny = 0.0;
    ContactCoefficients c = phase.piston;
    if (partner == static_cast<int32_t>(Partner::kLeftWall)) {
      nx = 1.0;
      c = phase.left->at(p_.y[i]);
    } else if (partner == static_cast<int32_t>(Partner::kRightWall)) {
      nx = -1.0;
      c = phase.right->at(p_.y[i]);
    } else {
      ny = 1.0;
    }
    const bool tc = tc_elastic(phase, i);
    constexpr ContactBody wall{0.0, 0.0, 0.0, 0.0, kNever};  // infinite mass, at rest
    const Impulse dp =
        impulse(phase, nx, ny, {p_.vx[i], p_.vy[i], p_.w[i], radius_, mass_}, wall, tc ? kElasticSmooth : c);
    p_.vx[i] += dp.px / mass_;
    p_.vy[i] += dp.py / mass_;
    p_.w[i] += spin_change(dp, radius_, inertia_);
    last_collision_[i] = now_;
    return {now_, i, partner, dp.px, dp.py, ny > 0.0 ? 0.0 : p_.y[i], tc};
  }

  const Scene& scene_;
  double radius_, sigma_, mass_, inertia_, gravity_, min_approach_;
  ParticleArrays p_;                    // every particle at now_
  std::vector<double> last_collision_;  // per particle, for the TC model
  double now_;
  bool relaxing_;  // before t = 0
  double removal_speed_factor_ = 1.0;
  WallFrictionMap relax_wall_{kElasticSmooth};
};

}  // namespace fallens::reference
