#pragma once
// Pressure on the lateral walls (paper II C 2, Fig. 5): the normal momentum |Delta P_x| (Eq. 2)
// that particles hand to a wall segment within a time window, over the window and the segment
// height. In 2D this is a force per unit wall length, N/m.
//
// Frame: the segments of wall_segments (scene.hpp), fixed to the container and anchored at the
// piston top, reaching from a diameter below the lowest height the pile can reach by t_end,
// -(g t_end^2/2 + v0 t_end) - d (free fall plus the largest initial speed; -d if the piston
// stays), to one diameter above the initial lattice top. Every run of a scene therefore has the
// same segments. A collision outside the frame still counts in total_series (all heights).
#include <cstddef>
#include <vector>

#include "fallens/measurement_spec.hpp"
#include "fallens/observer.hpp"
#include "fallens/run_result.hpp"
#include "fallens/scene.hpp"

namespace fallens {

class WallPressure final : public Observer {
 public:
  // Profiles for windows (T - window, T] at each profile time T (windows may reach into the
  // relaxation); the series covers [0, t_end) in intervals [k series_dt, (k + 1) series_dt), a
  // collision at exactly t_end going into the last one. Throws std::invalid_argument unless
  // window, series_dt and the segment height are positive.
  WallPressure(const PressureSpec& spec, const WallSegments& segments, double t_end);

  [[nodiscard]] bool wants_collisions() const override { return true; }
  void on_collision(const CollisionRecord& record) override;

  // Profiles whose window ended by t_reached, and the series intervals completed by then.
  [[nodiscard]] PressureResult result(double t_reached) const;

 private:
  // Momentum sums; converted to pressures only in result().
  struct WallSums {
    std::vector<double> profile;  // [profile_times x segments]
    std::vector<double> series;   // [segments x samples]
  };
  WallSegments segments_;
  std::vector<double> profile_times_;
  double window_, series_dt_, t_end_;
  size_t samples_;
  WallSums left_, right_;
  std::vector<double> total_;  // both walls, every height, per series interval
};

}  // namespace fallens
