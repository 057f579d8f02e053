#include "fallens/wall_friction_map.hpp"

#include <algorithm>
#include <stdexcept>

namespace fallens {

void WallFrictionMap::add_band(const FrictionBand& band) {
  if (!(band.y_hi > band.y_lo)) throw std::invalid_argument("friction band needs y_hi > y_lo");
  // Rebuild the flattened map: collect all edges, then paint each interval with the last band
  // covering it. Maps have few bands, so clarity wins over cleverness here.
  std::vector<FrictionBand> bands;
  for (size_t k = 0; k + 1 < edges_.size(); ++k)
    if (!(values_[k] == base_)) bands.push_back({edges_[k], edges_[k + 1], values_[k]});
  bands.push_back(band);
  std::vector<double> edges;
  for (const auto& b : bands) {
    edges.push_back(b.y_lo);
    edges.push_back(b.y_hi);
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::vector<ContactCoefficients> values(edges.size() - 1, base_);
  for (const auto& b : bands)
    for (size_t k = 0; k + 1 < edges.size(); ++k)
      if (edges[k] >= b.y_lo && edges[k + 1] <= b.y_hi) values[k] = b.coefficients;
  edges_ = std::move(edges);
  values_ = std::move(values);
}

const ContactCoefficients& WallFrictionMap::at_banded(double y) const {
  // Written so that a NaN height also gets the base: upper_bound would return the end.
  if (!(y >= edges_.front() && y < edges_.back())) return base_;
  const auto it = std::upper_bound(edges_.begin(), edges_.end(), y);
  return values_[static_cast<size_t>(it - edges_.begin()) - 1];
}

bool WallFrictionMap::any_rough() const {
  return base_.rough() ||
         std::any_of(values_.begin(), values_.end(), [](const auto& c) { return c.rough(); });
}

bool WallFrictionMap::any_dissipative() const {
  return base_.dissipative() || std::any_of(values_.begin(), values_.end(),
                                            [](const auto& c) { return c.dissipative(); });
}

}  // namespace fallens
