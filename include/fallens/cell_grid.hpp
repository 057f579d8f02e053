#pragma once
// Cell lists over the container: nx columns of width >= a minimum size across the box and ny
// rows of height >= it. The lowest row reaches down without bound and the highest row up
// without bound, so a falling pile never leaves the grid (those rows just hold more points).
// The engine files shell centres here, which move only when a neighbour list is rebuilt.
#include <cstddef>
#include <cstdint>
#include <vector>

namespace fallens {

struct CellGrid {
  int32_t nx = 1, ny = 1;
  double cell_width = 1.0, cell_height = 1.0;
  double y_min = 0.0;  // bottom edge of row 1's lower neighbour, i.e. row r spans [y_min + r h, ...)
  std::vector<int32_t> head;  // first particle of each cell, -1 if empty
  std::vector<int32_t> next, prev;

  // Grid for a box [0, width] with points expected in [y_lo, y_hi] and cells >= min_size.
  static CellGrid make(double width, double min_size, double y_lo, double y_hi, int32_t particles,
                       int64_t max_cells);

  [[nodiscard]] int32_t column_of(double x) const;
  [[nodiscard]] int32_t row_of(double y) const;
  [[nodiscard]] int32_t cell(int32_t column, int32_t row) const { return row * nx + column; }

  void insert(int32_t i, int32_t c) {
    prev[i] = -1;
    next[i] = head[c];
    if (head[c] >= 0) prev[head[c]] = i;
    head[c] = i;
  }
  void remove(int32_t i, int32_t c) {
    if (prev[i] >= 0) next[prev[i]] = next[i];
    else head[c] = next[i];
    if (next[i] >= 0) prev[next[i]] = prev[i];
  }
  [[nodiscard]] size_t bytes() const {
    return (head.capacity() + next.capacity() + prev.capacity()) * sizeof(int32_t);
  }
};

}  // namespace fallens
