#include "fallens/observers/blocks_and_cracks.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

#include "fallens/observers/packing_fraction.hpp"  // regular_times

namespace fallens {

namespace {

int32_t find_root(std::vector<int32_t>& parent, int32_t i) {
  while (parent[static_cast<size_t>(i)] != i) {
    parent[static_cast<size_t>(i)] = parent[static_cast<size_t>(parent[static_cast<size_t>(i)])];
    i = parent[static_cast<size_t>(i)];
  }
  return i;
}

// For each particle of `from`, its nearest particle of `to` (sorted by height, with `to_y` their
// heights) within centre distance `reach`: index into `to`, or -1; and that distance.
void nearest_within(const Snapshot& s, const std::vector<int32_t>& from, const std::vector<int32_t>& to,
                    const std::vector<double>& to_y, double reach, std::vector<int32_t>& nearest,
                    std::vector<double>& distance) {
  nearest.assign(from.size(), -1);
  distance.assign(from.size(), std::numeric_limits<double>::infinity());
  const double reach2 = reach * reach;
  for (size_t k = 0; k < from.size(); ++k) {
    const auto p = static_cast<size_t>(from[k]);
    const auto lo = std::lower_bound(to_y.begin(), to_y.end(), s.y[p] - reach) - to_y.begin();
    double best = reach2;
    for (auto m = static_cast<size_t>(lo); m < to.size() && to_y[m] <= s.y[p] + reach; ++m) {
      const auto q = static_cast<size_t>(to[m]);
      const double dx = s.x[q] - s.x[p], dy = s.y[q] - s.y[p], r2 = dx * dx + dy * dy;
      if (r2 <= best) {
        best = r2;
        nearest[k] = static_cast<int32_t>(m);
      }
    }
    if (nearest[k] >= 0) distance[k] = std::sqrt(best);
  }
}

}  // namespace

std::vector<Block> find_blocks(const Snapshot& s, double radius, double width, const CrackSpec& rule) {
  const size_t n = s.y.size();
  if (n == 0) return {};
  const double d = 2.0 * radius;
  const double reach = d * (1.0 + rule.bond_gap);  // bonded below this centre distance
  const double reach2 = reach * reach;
  // Cell list with cells at least `reach` wide: bonds only join neighbouring cells.
  const auto [xlo, xhi] = std::minmax_element(s.x.begin(), s.x.end());
  const auto [ylo, yhi] = std::minmax_element(s.y.begin(), s.y.end());
  const auto nx = static_cast<size_t>(std::floor((*xhi - *xlo) / reach)) + 1;
  const auto ny = static_cast<size_t>(std::floor((*yhi - *ylo) / reach)) + 1;
  std::vector<size_t> cell(n), start(nx * ny + 1, 0), order(n);
  for (size_t i = 0; i < n; ++i) {
    const auto cx = std::min(static_cast<size_t>((s.x[i] - *xlo) / reach), nx - 1);
    const auto cy = std::min(static_cast<size_t>((s.y[i] - *ylo) / reach), ny - 1);
    cell[i] = cy * nx + cx;
    ++start[cell[i] + 1];
  }
  std::partial_sum(start.begin(), start.end(), start.begin());
  {
    std::vector<size_t> fill(start.begin(), start.end() - 1);
    for (size_t i = 0; i < n; ++i) order[fill[cell[i]]++] = i;
  }
  std::vector<int32_t> parent(n);
  std::iota(parent.begin(), parent.end(), 0);
  // Each pair once: within a cell, and with the four cells ahead of it (right, and the three
  // above); bonds do not depend on the order they are found in.
  const auto bond_within = [&](size_t k_begin, size_t k_end, size_t m_begin, size_t m_end, bool same) {
    for (size_t k = k_begin; k < k_end; ++k) {
      const size_t i = order[k];
      const double xi = s.x[i], yi = s.y[i];
      for (size_t m = same ? k + 1 : m_begin; m < m_end; ++m) {
        const size_t j = order[m];
        const double dx = s.x[j] - xi, dy = s.y[j] - yi;
        if (dx * dx + dy * dy >= reach2) continue;
        const int32_t a = find_root(parent, static_cast<int32_t>(i)), b = find_root(parent, static_cast<int32_t>(j));
        if (a != b) parent[static_cast<size_t>(std::max(a, b))] = std::min(a, b);
      }
    }
  };
  for (size_t cy = 0; cy < ny; ++cy)
    for (size_t cx = 0; cx < nx; ++cx) {
      const size_t c = cy * nx + cx;
      if (start[c] == start[c + 1]) continue;
      bond_within(start[c], start[c + 1], 0, start[c + 1], true);
      const auto with = [&](size_t other) { bond_within(start[c], start[c + 1], start[other], start[other + 1], false); };
      if (cx + 1 < nx) with(c + 1);
      if (cy + 1 < ny) {
        if (cx > 0) with(c + nx - 1);
        with(c + nx);
        if (cx + 1 < nx) with(c + nx + 1);
      }
    }
  // Clusters, in order of their lowest index; those of at least one row are blocks.
  std::vector<int32_t> cluster_of(n, -1);
  std::vector<Block> clusters;
  for (size_t i = 0; i < n; ++i) {
    const auto r = static_cast<size_t>(find_root(parent, static_cast<int32_t>(i)));
    if (cluster_of[r] < 0) {
      cluster_of[r] = static_cast<int32_t>(clusters.size());
      Block b;
      b.bottom = std::numeric_limits<double>::infinity();
      b.top = -std::numeric_limits<double>::infinity();
      clusters.push_back(std::move(b));
    }
    Block& b = clusters[static_cast<size_t>(cluster_of[r])];
    b.particles.push_back(static_cast<int32_t>(i));
    b.bottom = std::min(b.bottom, s.y[i] - radius);
    b.top = std::max(b.top, s.y[i] + radius);
    b.cm += s.y[i];
  }
  const auto row = static_cast<size_t>(std::max(std::floor(width / d), 1.0));
  std::erase_if(clusters, [&](const Block& b) { return b.particles.size() < row; });
  for (Block& b : clusters) b.cm /= static_cast<double>(b.particles.size());
  std::stable_sort(clusters.begin(), clusters.end(), [](const Block& a, const Block& b) { return a.cm < b.cm; });
  return clusters;
}

double pile_bottom(const std::vector<Block>& blocks) {
  if (blocks.empty()) return std::numeric_limits<double>::quiet_NaN();
  double bottom = std::numeric_limits<double>::infinity();
  for (const Block& b : blocks) bottom = std::min(bottom, b.bottom);
  return bottom;
}

CrackInterface crack_interface(const Snapshot& s, double radius, const Block& lower, const Block& upper,
                               const CrackSpec& rule) {
  const double d = 2.0 * radius, window = rule.min_gap * d;
  CrackInterface out;
  out.height = out.width = std::numeric_limits<double>::quiet_NaN();
  if (lower.particles.empty() || upper.particles.empty()) return out;
  // A bound on the smallest cross distance: the lower block's highest particle to the upper block.
  const auto highest = *std::max_element(lower.particles.begin(), lower.particles.end(), [&](int32_t a, int32_t b) {
    return s.y[static_cast<size_t>(a)] < s.y[static_cast<size_t>(b)];
  });
  double r_est = std::numeric_limits<double>::infinity();
  double upper_low = std::numeric_limits<double>::infinity(), lower_high = -upper_low;
  for (const int32_t q : upper.particles) {
    const double dx = s.x[static_cast<size_t>(q)] - s.x[static_cast<size_t>(highest)];
    const double dy = s.y[static_cast<size_t>(q)] - s.y[static_cast<size_t>(highest)];
    r_est = std::min(r_est, std::hypot(dx, dy));
    upper_low = std::min(upper_low, s.y[static_cast<size_t>(q)]);
  }
  for (const int32_t p : lower.particles) lower_high = std::max(lower_high, s.y[static_cast<size_t>(p)]);
  // Pairs farther than `reach` cannot be cross pairs; particles farther than `reach` from the
  // other block's extreme height have no partner within it.
  const double reach = r_est + window;
  const auto candidates = [&](const Block& b, auto keep) {
    std::vector<int32_t> c;
    for (const int32_t p : b.particles)
      if (keep(s.y[static_cast<size_t>(p)])) c.push_back(p);
    std::sort(c.begin(), c.end(), [&](int32_t a, int32_t bb) { return s.y[static_cast<size_t>(a)] < s.y[static_cast<size_t>(bb)]; });
    std::vector<double> y;
    for (const int32_t p : c) y.push_back(s.y[static_cast<size_t>(p)]);
    return std::pair{c, y};
  };
  const auto [lo, lo_y] = candidates(lower, [&](double y) { return y >= upper_low - reach; });
  const auto [up, up_y] = candidates(upper, [&](double y) { return y <= lower_high + reach; });
  std::vector<int32_t> lo_nn, up_nn;
  std::vector<double> lo_r, up_r;
  nearest_within(s, lo, up, up_y, reach, lo_nn, lo_r);
  nearest_within(s, up, lo, lo_y, reach, up_nn, up_r);
  const double r_min = *std::min_element(lo_r.begin(), lo_r.end());
  double height = 0.0, gap = 0.0;
  for (size_t k = 0; k < lo.size(); ++k) {
    const int32_t m = lo_nn[k];
    // Mutual nearest neighbours, up to ties (a lattice row facing another has two equidistant
    // partners): p's nearest q, and p is as near to q as q's nearest lower particle.
    if (m < 0 || lo_r[k] > up_r[static_cast<size_t>(m)] * (1.0 + 1e-9) || lo_r[k] > r_min + window) continue;
    height += 0.5 * (lo_y[k] + up_y[static_cast<size_t>(m)]);
    gap += lo_r[k] - d;
    ++out.pairs;
  }
  if (out.pairs > 0) {
    out.height = height / static_cast<double>(out.pairs);
    out.width = gap / static_cast<double>(out.pairs);
  }
  return out;
}

BlocksAndCracks::BlocksAndCracks(const CrackSpec& spec, double t_end, double gravity, double pile_height,
                                 std::shared_ptr<BlockFinder> finder)
    : spec_(spec),
      finder_(finder ? std::move(finder) : std::make_shared<BlockFinder>(spec)),
      times_(regular_times(spec.dt, t_end)),
      gravity_(gravity),
      h0_(pile_height) {
  if (!(spec.bin_height > 0.0) || !(spec.min_gap > 0.0) || !(spec.bond_gap > 0.0))
    throw std::invalid_argument("cracks: bin_height, bond_gap and min_gap must be positive");
  if (!(pile_height > 0.0)) throw std::invalid_argument("cracks: the pile height h0 must be positive");
}

void BlocksAndCracks::on_sample(const Snapshot& s, const SnapshotContext& c) {
  if (!std::binary_search(times_.begin(), times_.end(), s.time)) return;  // another's time
  const std::vector<Block>& blocks = finder_->blocks(s, c);
  const size_t n = s.y.size();
  std::vector<int32_t> block_of(n, -1);
  for (size_t b = 0; b < blocks.size(); ++b)
    for (const int32_t p : blocks[b].particles) block_of[static_cast<size_t>(p)] = static_cast<int32_t>(b);

  if (!analysed_) bin_height_ = spec_.bin_height * 2.0 * c.radius;

  // Each block's sources: the blocks of the previous analysis that gave it most of its particles
  // (`main_source`) or at least a row's worth (a block's least size; fewer are a few disks that
  // hopped across), and of these the lowest and the highest in the previous bottom-to-top order
  // (all -1 if no particle of it was in a block). A block formed by a merge has the merged
  // blocks as sources.
  std::vector<int32_t> main_source(blocks.size(), -1), lowest_source(blocks.size(), -1),
      highest_source(blocks.size(), -1);
  if (analysed_) {
    const auto least_block = static_cast<int64_t>(std::max(std::floor(c.width / (2.0 * c.radius)), 1.0));
    std::vector<int64_t> shared(last_block_count_);
    for (size_t b = 0; b < blocks.size(); ++b) {
      std::fill(shared.begin(), shared.end(), 0);
      for (const int32_t p : blocks[b].particles)
        if (const int32_t a = last_block_[static_cast<size_t>(p)]; a >= 0) ++shared[static_cast<size_t>(a)];
      const auto most = std::max_element(shared.begin(), shared.end());
      if (most == shared.end() || *most == 0) continue;
      main_source[b] = lowest_source[b] = highest_source[b] = static_cast<int32_t>(most - shared.begin());
      for (size_t a = 0; a < shared.size(); ++a)
        if (shared[a] >= least_block) {
          lowest_source[b] = std::min(lowest_source[b], static_cast<int32_t>(a));
          highest_source[b] = std::max(highest_source[b], static_cast<int32_t>(a));
        }
    }
    // Gamma_i = -a_i/g with a_i the mean dv_y of the block's particles over the interval.
    const double dt = s.time - last_time_;
    if (!blocks.empty() && dt > 0.0) {
      std::vector<double> row;
      for (const Block& b : blocks) {
        double dv = 0.0;
        for (const int32_t p : b.particles) dv += s.vy[static_cast<size_t>(p)] - last_vy_[static_cast<size_t>(p)];
        row.push_back(-dv / (static_cast<double>(b.particles.size()) * dt * gravity_));
      }
      gamma_t_.push_back(s.time);
      gamma_rows_.push_back(std::move(row));
    }
  }

  // An interface continues an open crack when its blocks' main sources are the crack's two
  // blocks, or when the highest source of the block below it and the lowest source of the block
  // above it are: the crack's faces are still apart after the blocks on either side of it merged.
  // (With main sources alone, two blocks above a crack that merged into one drawn mostly from
  // the upper of them closed the crack and opened a new one at the same height.)
  std::vector<bool> continued(open_.size(), false);
  std::vector<OpenCrack> still_open;
  const double bottom = pile_bottom(blocks);
  std::vector<size_t> up_to(blocks.size() + 1, 0);  // particles in blocks 0 .. b-1
  for (size_t b = 0; b < blocks.size(); ++b) up_to[b + 1] = up_to[b] + blocks[b].particles.size();
  for (size_t b = 0; b + 1 < blocks.size(); ++b) {
    const CrackInterface face = crack_interface(s, c.radius, blocks[b], blocks[b + 1], spec_);
    const double width = face.width;
    size_t match = open_.size();
    const auto continues = [&](const OpenCrack& o) {  // o's blocks: two, both >= 0
      return (o.lower == main_source[b] && o.upper == main_source[b + 1]) ||
             (o.lower == highest_source[b] && o.upper == lowest_source[b + 1]);
    };
    for (size_t o = 0; o < open_.size() && match == open_.size(); ++o)
      if (!continued[o] && continues(open_[o])) match = o;
    size_t index;
    if (match < open_.size()) {
      continued[match] = true;
      index = open_[match].crack;
    } else {
      Crack crack;
      crack.t_open = s.time;
      crack.height = face.height - bottom;
      crack.relative_height = crack.height / h0_;
      crack.mass_below = static_cast<double>(up_to[b + 1]) / static_cast<double>(up_to.back());
      index = cracks_.size();
      cracks_.push_back(std::move(crack));
    }
    cracks_[index].t.push_back(s.time);
    cracks_[index].width.push_back(width);
    still_open.push_back({index, static_cast<int32_t>(b), static_cast<int32_t>(b + 1)});
  }
  for (size_t o = 0; o < open_.size(); ++o)
    if (!continued[o]) cracks_[open_[o].crack].t_close = s.time;
  open_ = std::move(still_open);

  last_block_ = std::move(block_of);
  last_vy_ = s.vy;
  last_block_count_ = blocks.size();
  last_time_ = s.time;
  analysed_ = true;
}

std::vector<Crack> BlocksAndCracks::cracks() const {
  std::vector<Crack> out = cracks_;
  for (Crack& c : out) {
    const double first = std::max(c.width.front(), bin_height_);
    c.stable = c.t_close < 0.0 && c.width.back() > 2.0 * first;
  }
  return out;
}

BlockAccelerations BlocksAndCracks::accelerations() const {
  BlockAccelerations a;
  a.t = gamma_t_;
  size_t cols = 0;
  for (const auto& row : gamma_rows_) cols = std::max(cols, row.size());
  a.gamma = Table{gamma_rows_.size(), cols,
                  std::vector<double>(gamma_rows_.size() * cols, std::numeric_limits<double>::quiet_NaN())};
  for (size_t r = 0; r < gamma_rows_.size(); ++r) {
    double product = 1.0;  // Eq. 9: prod_i Gamma_i, to be compared with Gamma_0
    for (size_t b = 0; b < gamma_rows_[r].size(); ++b) {
      a.gamma.data[r * cols + b] = gamma_rows_[r][b];
      product *= gamma_rows_[r][b];
    }
    a.product.push_back(product);
  }
  return a;
}

}  // namespace fallens
