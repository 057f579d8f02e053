#pragma once
// Height-dependent contact coefficients of one lateral wall: a base value plus bands
// [y_lo, y_hi) with their own coefficients (segments, engraved strips, random patches).
// Heights are in the container frame (the piston top is y = 0); the wall does not move.
#include <span>
#include <string>
#include <vector>

#include "fallens/contact.hpp"

namespace fallens {

struct FrictionBand {
  double y_lo = 0.0;
  double y_hi = 0.0;
  ContactCoefficients coefficients;
  friend bool operator==(const FrictionBand&, const FrictionBand&) = default;
};

class WallFrictionMap {
 public:
  WallFrictionMap() = default;
  explicit WallFrictionMap(ContactCoefficients base) : base_(base) {}

  // Adds a band; later bands override earlier ones where they overlap (a strip engraved on
  // top of segments). Throws std::invalid_argument if y_hi <= y_lo.
  void add_band(const FrictionBand& band);

  [[nodiscard]] bool uniform() const { return edges_.empty(); }
  [[nodiscard]] const ContactCoefficients& base() const { return base_; }
  // The coefficients at contact height y. A uniform wall returns base() without a search.
  [[nodiscard]] const ContactCoefficients& at(double y) const {
    if (edges_.empty()) return base_;
    return at_banded(y);
  }
  [[nodiscard]] bool any_rough() const;
  [[nodiscard]] bool any_dissipative() const;
  // The flattened piecewise-constant map: edges e_0 < e_1 < ... and one value per interval
  // [e_k, e_k+1); outside [e_0, e_last) the base applies.
  [[nodiscard]] std::span<const double> edges() const { return edges_; }
  [[nodiscard]] std::span<const ContactCoefficients> values() const { return values_; }

 private:
  [[nodiscard]] const ContactCoefficients& at_banded(double y) const;
  ContactCoefficients base_ = kElasticSmooth;
  std::vector<double> edges_;
  std::vector<ContactCoefficients> values_;  // values_[k] on [edges_[k], edges_[k+1])
  friend bool operator==(const WallFrictionMap&, const WallFrictionMap&) = default;
};

}  // namespace fallens
