#pragma once
// Blocks, cracks and sub-pile accelerations (paper III B, Eqs. 8 and 9).
//
// Blocks (geometric). Two particles are bonded when the gap between their disks, |r_ij| - d, is
// below the bond cutoff bond_gap * d (CrackSpec, default 0.2; the paper scene uses 0.05). A
// block is a connected cluster of bonded particles holding at least
// one row's worth of particles, floor(L/d); smaller clusters are rain below the pile or flyers
// above the hot top layers (paper II C 1 ii) and belong to no block. Bonds are found with a cell
// list, so the analysis is O(N). Blocks are ordered bottom to top by their centre of mass; a
// block's extent (bottom, top) is that of its disks. Unlike horizontal density bins, this sees
// inclined and inverted-V cracks: any separation spanning the box from wall to wall.
// Why 0.2 d: in the paper scene (s = 1.01 d, v_rms ~ 0.05 m/s) the median nearest-neighbour gap
// in the dense pile is ~0.001 d and its sixth neighbour lies within ~0.02-0.08 d, so cutoffs of
// 0.01-0.03 d cut the dilated lower part and the rain into spurious clusters of 20-100 particles,
// while 0.1-0.3 d keep every contiguous packing, dense or dilated, in one block and leave only
// true separations. Note that the inverted-V "cracks" seen in the paper scene's snapshots are
// dilation bands (coordination 6 -> 4) that stay bonded at any cutoff >= 0.01 d; the scene thus
// reports no crack with 0.2 d.
//
// Cracks. A crack is the interface between two blocks adjacent in the centre-of-mass order (no
// other block's centre of mass between theirs). Its cross pairs are the mutual nearest
// neighbours across it (p of the lower block and q of the upper block, each the other's nearest
// in the other block, up to ties: a lattice row faces the next half a spacing aside) whose gap is at most the smallest cross gap plus min_gap * d (CrackSpec;
// reused: a window in units of d, default 1). The crack's width is the mean gap of its cross
// pairs and its height the mean height of their midpoints, above the pile bottom (the lowest
// block bottom). An inclined or V-shaped crack thus gets the mean height of its whole trace.
//
// Cracks over time. A block's sources are the blocks of the previous analysis that gave it
// most of its particles (its main source) or at least a row's worth (a block's least size). An
// interface continues a crack seen at the previous analysis when the main sources of its lower
// and upper blocks are that crack's lower and upper blocks, or when the highest source of its
// lower block and the lowest source of its upper block are (particle identity, not a height
// window): a crack survives its blocks splitting, merging with others on either side of it, and
// a few disks or a row crossing it. A crack closes (t_close) at the first analysis where no interface
// continues it: its blocks merged, or one of them stopped being a block.
//
// Mass below. The continuum model splits a compact pile into sub-piles of heights h_d and
// h0 - h_d (paper III B), so its h_d / h0 counts material: a crack's mass_below is the fraction of
// the particles in blocks at its opening that lie in the blocks below it. Rain and flyers, in no
// block, count on neither side: they are no longer part of a sub-pile the walls hold. The
// geometric relative_height overstates h_d / h0 once the lower part has dilated or shed rain.
//
// Stability. A crack is stable when it is still open at the last analysis and its last width
// exceeds twice its first width, a first width below bin_height d counting as bin_height d (the
// resolution below which a width is not known better). The model predicts stable cracks only
// below h0/2 (crack_is_stable in continuum_model.hpp), which the run layer applies to
// mass_below; the ensemble summary's "below h0/2" counts use the geometric relative_height, the
// paper's "lower half of the pile" as seen.
//
// Accelerations. Gamma_i = -a_i/g where a_i is the mean change of vertical velocity of block i's
// particles since the previous analysis, over the interval: the centre-of-mass acceleration of
// exactly that material (internal collisions cancel, only walls and neighbours act).
#include <cstdint>
#include <memory>
#include <vector>

#include "fallens/measurement_spec.hpp"
#include "fallens/observer.hpp"
#include "fallens/run_result.hpp"

namespace fallens {

struct Block {
  double bottom = 0.0, top = 0.0;  // m, extent of its disks
  double cm = 0.0;                 // m, mean height of its particles
  std::vector<int32_t> particles;  // indices into the snapshot, ascending
};

// Blocks ordered by centre of mass, bottom first, by the rule above.
std::vector<Block> find_blocks(const Snapshot& snapshot, double radius, double width,
                               const CrackSpec& rule);

struct CrackInterface {
  double height = 0.0;  // m, mean height of the cross-pair midpoints (absolute)
  double width = 0.0;   // m, mean gap of the cross pairs
  size_t pairs = 0;     // number of cross pairs
};

// The interface between two blocks (lower, upper) by the cross-pair rule above.
CrackInterface crack_interface(const Snapshot& snapshot, double radius, const Block& lower,
                               const Block& upper, const CrackSpec& rule);

// The lowest block bottom, NaN without blocks.
double pile_bottom(const std::vector<Block>& blocks);

// The blocks of the latest snapshot, found once however many measurements ask for them: the
// pile top and the crack analysis share every crack analysis time, and the engine hands all
// observers one snapshot per time.
class BlockFinder {
 public:
  explicit BlockFinder(const CrackSpec& rule) : rule_(rule) {}
  const std::vector<Block>& blocks(const Snapshot& snapshot, const SnapshotContext& context) {
    if (!found_ || snapshot.time != time_) {
      blocks_ = find_blocks(snapshot, context.radius, context.width, rule_);
      time_ = snapshot.time;
      found_ = true;
    }
    return blocks_;
  }

 private:
  CrackSpec rule_;
  bool found_ = false;
  double time_ = 0.0;
  std::vector<Block> blocks_;
};

class BlocksAndCracks final : public Observer {
 public:
  // Analyses every spec.dt from t = 0 to t_end. Crack heights are given relative to
  // pile_height, the h0 of the continuum model: the run layer passes the lattice's height, the
  // same h0 as S0's (the highest particle at t = 0 flies a few d above the pile). Throws
  // std::invalid_argument unless dt, bin_height, bond_gap, min_gap and pile_height are positive.
  // `finder` may be shared with other measurements of the same run (its rule is spec's).
  BlocksAndCracks(const CrackSpec& spec, double t_end, double gravity, double pile_height,
                  std::shared_ptr<BlockFinder> finder = nullptr);

  [[nodiscard]] std::vector<double> sample_times() const override { return times_; }
  void on_sample(const Snapshot& snapshot, const SnapshotContext& context) override;

  // Every crack seen, in order of opening, with stability decided as of the last analysis.
  [[nodiscard]] std::vector<Crack> cracks() const;
  [[nodiscard]] BlockAccelerations accelerations() const;
  // h0, the pile height crack heights are relative to.
  [[nodiscard]] double initial_height() const { return h0_; }

 private:
  struct OpenCrack {
    size_t crack;              // index into cracks_
    int32_t lower, upper;      // its blocks at the last analysis
  };
  CrackSpec spec_;
  std::shared_ptr<BlockFinder> finder_;
  std::vector<double> times_;
  double gravity_;
  double h0_ = 0.0;
  bool analysed_ = false;
  double last_time_ = 0.0;
  std::vector<int32_t> last_block_;  // per particle: its block at the last analysis, or -1
  std::vector<double> last_vy_;
  size_t last_block_count_ = 0;
  std::vector<Crack> cracks_;
  std::vector<OpenCrack> open_;
  std::vector<double> gamma_t_;
  std::vector<std::vector<double>> gamma_rows_;
  double bin_height_ = 0.0;  // m, set at the first analysis from the particle size
};

}  // namespace fallens
