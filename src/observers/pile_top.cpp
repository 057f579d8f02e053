#include "fallens/observers/pile_top.hpp"

#include <algorithm>
#include <limits>
#include <stdexcept>

#include "fallens/observers/blocks_and_cracks.hpp"
#include "fallens/observers/packing_fraction.hpp"

namespace fallens {

PileTop::PileTop(const TopSpec& spec, const CrackSpec& block_rule, double t_end,
                 std::shared_ptr<BlockFinder> finder)
    : finder_(finder ? std::move(finder) : std::make_shared<BlockFinder>(block_rule)),
      times_(regular_times(spec.dt, t_end)) {
  if (!(block_rule.bin_height > 0.0))
    throw std::invalid_argument("top: the block rule's bin_height must be positive");
}

void PileTop::on_sample(const Snapshot& s, const SnapshotContext& c) {
  if (!std::binary_search(times_.begin(), times_.end(), s.time)) return;  // another's time
  double top = -std::numeric_limits<double>::infinity(), sum = 0.0, sum_v = 0.0;
  for (const double y : s.y) {
    top = std::max(top, y + c.radius);
    sum += y;
  }
  for (const double vy : s.vy) sum_v += vy;
  const std::vector<Block>& blocks = finder_->blocks(s, c);
  result_.t.push_back(s.time);
  result_.h_top.push_back(top);
  result_.h_bottom.push_back(pile_bottom(blocks));  // NaN without a block
  const double n = static_cast<double>(s.y.size());
  result_.h_cm.push_back(s.y.empty() ? std::numeric_limits<double>::quiet_NaN() : sum / n);
  result_.v_cm.push_back(s.y.empty() ? std::numeric_limits<double>::quiet_NaN() : sum_v / n);
}

}  // namespace fallens
