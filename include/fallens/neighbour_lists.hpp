#pragma once
// Neighbour lists with square shells (after Smallenburg's EDMD, ed-speed.md item 4). Each
// particle owns a square shell of half-width h around the centre it had when its list was last
// built, and stays inside it until a shell-crossing event rebuilds the list. Two particles can
// touch before either leaves its shell only if their shells come within sigma of each other,
// so a particle's candidates are the particles whose shells do: about 6 in a dense pile, where
// a 3x3 cell search visits about 9. Lists are symmetric and held in fixed slots: no allocation
// while running.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fallens {

// Whether two square shells of half-width h whose centres are (dx, dy) apart come within sigma
// of each other: the gap between the squares, per axis |d| - 2h, clipped at 0.
inline bool shells_within(double dx, double dy, double h, double sigma) {
  const double gx = std::max(std::fabs(dx) - 2.0 * h, 0.0);
  const double gy = std::max(std::fabs(dy) - 2.0 * h, 0.0);
  return gx * gx + gy * gy <= sigma * sigma;
}

// How many particles a list can hold. A neighbour's centre lies in the region shells_within
// allows around this particle's centre, and the neighbour itself within h (per axis) of its own
// centre: its position lies in a rounded square of inner side 6h and rim d, whose points at
// least d apart (no overlap) number at most (2/sqrt 3) area / d^2 + perimeter / (2 d) + 1
// (Folkman and Graham's bound for convex regions), this particle included. For h <= 0.175 d
// that is at most 16, so 15 slots always suffice.
inline constexpr int kNeighbourSlots = 15;
inline constexpr double kShellHalfWidth = 0.17;  // h in units of d, within that bound

class NeighbourLists {
 public:
  explicit NeighbourLists(int32_t n) : lists_(static_cast<size_t>(n)) {}

  [[nodiscard]] int32_t count(int32_t i) const { return lists_[i].count; }
  [[nodiscard]] const int32_t* ids(int32_t i) const { return lists_[i].ids; }
  // Adds the pair (a, b) to both lists; false if a list is full (only with overlaps beyond
  // what the packing bound allows).
  bool link(int32_t a, int32_t b) {
    List& la = lists_[a];
    List& lb = lists_[b];
    if (la.count >= kNeighbourSlots || lb.count >= kNeighbourSlots) return false;
    la.ids[la.count++] = b;
    lb.ids[lb.count++] = a;
    return true;
  }
  // Takes `a` out of every list it is in, and empties its own.
  void unlink_all(int32_t a) {
    List& la = lists_[a];
    for (int32_t k = 0; k < la.count; ++k) {
      List& lb = lists_[la.ids[k]];
      for (int32_t m = 0; m < lb.count; ++m)
        if (lb.ids[m] == a) {
          lb.ids[m] = lb.ids[--lb.count];
          break;
        }
    }
    la.count = 0;
  }
  [[nodiscard]] size_t bytes() const { return lists_.capacity() * sizeof(List); }

 private:
  struct alignas(64) List {  // one cache line
    int32_t count = 0;
    int32_t ids[kNeighbourSlots];
  };
  std::vector<List> lists_;
};

}  // namespace fallens
