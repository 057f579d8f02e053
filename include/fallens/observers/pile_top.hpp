#pragma once
// The top and the bottom of the falling pile (paper III A, Fig. 6). h_top(t) = max (y + a) over
// all particles, the uppermost layer whose fall the continuum model predicts (Eq. 7).
// h_bottom(t) is the bottom of the pile: the lowest disk bottom of any block, by the block rule
// of blocks_and_cracks.hpp (bonded clusters of at least a row, with the scene's crack settings),
// so raining particles below the pile do not count; NaN while there is no block.
// h_cm(t) is the centre of mass of all particles: Newton's law for the whole pile,
// M g Gamma = M g - F_frict (Eq. 4 summed over slices), holds for it exactly, whatever the
// flyers above the pile and its dilation do to h_top. v_cm(t) is its velocity, the mean vy.
#include <memory>
#include <vector>

#include "fallens/measurement_spec.hpp"
#include "fallens/observers/blocks_and_cracks.hpp"
#include "fallens/observer.hpp"
#include "fallens/run_result.hpp"

namespace fallens {

class PileTop final : public Observer {
 public:
  // Samples every spec.dt from t = 0 to t_end. Throws std::invalid_argument unless dt > 0
  // and the block rule's bin_height > 0.
  // `finder` may be shared with the crack analysis of the same run (its rule is block_rule).
  PileTop(const TopSpec& spec, const CrackSpec& block_rule, double t_end,
          std::shared_ptr<BlockFinder> finder = nullptr);

  [[nodiscard]] std::vector<double> sample_times() const override { return times_; }
  void on_sample(const Snapshot& snapshot, const SnapshotContext& context) override;

  [[nodiscard]] const TopResult& result() const { return result_; }

 private:
  std::shared_ptr<BlockFinder> finder_;
  std::vector<double> times_;
  TopResult result_;
};

}  // namespace fallens
