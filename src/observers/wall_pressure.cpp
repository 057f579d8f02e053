#include "fallens/observers/wall_pressure.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace fallens {

WallPressure::WallPressure(const PressureSpec& spec, const WallSegments& segments, double t_end)
    : segments_(segments), profile_times_(spec.profile_times), window_(spec.window),
      series_dt_(spec.series_dt), t_end_(t_end) {
  if (!(window_ > 0.0) || !(series_dt_ > 0.0) || !(segments_.height > 0.0))
    throw std::invalid_argument("pressure: window, series_dt and the segment height must be positive");
  std::sort(profile_times_.begin(), profile_times_.end());
  // The tolerance keeps round-off (0.1 / 1e-4 = 1000.0000000000001) from adding an interval.
  samples_ = t_end > 0.0 ? static_cast<size_t>(std::ceil(t_end / series_dt_ - 1e-9)) : 0;
  for (WallSums* w : {&left_, &right_}) {
    w->profile.assign(profile_times_.size() * segments_.count, 0.0);
    w->series.assign(segments_.count * samples_, 0.0);
  }
  total_.assign(samples_, 0.0);
}

void WallPressure::on_collision(const CollisionRecord& r) {
  WallSums* wall = r.j == static_cast<int32_t>(Partner::kLeftWall)    ? &left_
                   : r.j == static_cast<int32_t>(Partner::kRightWall) ? &right_
                                                                      : nullptr;
  if (wall == nullptr) return;
  const double momentum = std::abs(r.px);  // the wall normal is horizontal
  const double z = std::floor((r.contact_y - segments_.bottom) / segments_.height);
  const bool in_frame = z >= 0.0 && z < static_cast<double>(segments_.count);
  const auto seg = in_frame ? static_cast<size_t>(z) : 0;
  if (in_frame) {
    for (size_t p = 0; p < profile_times_.size(); ++p) {
      const double t_end_window = profile_times_[p];
      if (r.time > t_end_window - window_ && r.time <= t_end_window)
        wall->profile[p * segments_.count + seg] += momentum;
    }
  }
  if (r.time < 0.0 || r.time > t_end_ || samples_ == 0) return;
  const auto k = std::min(static_cast<size_t>(std::floor(r.time / series_dt_)), samples_ - 1);
  total_[k] += momentum;
  if (in_frame) wall->series[seg * samples_ + k] += momentum;
}

PressureResult WallPressure::result(double t_reached) const {
  PressureResult r;
  size_t profiles = 0;
  while (profiles < profile_times_.size() && profile_times_[profiles] <= t_reached) ++profiles;
  const size_t done = t_reached > 0.0
      ? std::min(samples_, static_cast<size_t>(std::floor(t_reached / series_dt_ + 1e-9)))
      : 0;
  // A run that ended before any window or interval closed measured nothing: its result is
  // empty, as if pressure had not been asked for, not a frame of segments with no data.
  if (profiles == 0 && done == 0) return r;
  const size_t nseg = segments_.count;
  r.segment_height = segments_.height;
  for (size_t s = 0; s < nseg; ++s)
    r.segment_bottoms.push_back(segments_.bottom + static_cast<double>(s) * segments_.height);
  r.window = window_;
  r.series_dt = series_dt_;
  r.profile_times.assign(profile_times_.begin(), profile_times_.begin() + static_cast<std::ptrdiff_t>(profiles));
  const double to_profile = 1.0 / (window_ * segments_.height);
  const double to_series = 1.0 / (series_dt_ * segments_.height);
  const auto fill = [&](const WallSums& w, Table& profile, Table& series) {
    profile = Table{profiles, nseg, {}};
    for (size_t i = 0; i < profiles * nseg; ++i) profile.data.push_back(w.profile[i] * to_profile);
    series = Table{nseg, done, {}};
    for (size_t s = 0; s < nseg; ++s)
      for (size_t k = 0; k < done; ++k) series.data.push_back(w.series[s * samples_ + k] * to_series);
  };
  fill(left_, r.left_profile, r.left_series);
  fill(right_, r.right_profile, r.right_series);
  for (size_t k = 0; k < done; ++k) r.total_series.push_back(total_[k] / series_dt_);
  return r;
}

}  // namespace fallens
