#include "fallens/cell_grid.hpp"

#include <algorithm>
#include <cmath>

namespace fallens {

CellGrid CellGrid::make(double width, double min_size, double y_lo, double y_hi, int32_t particles,
                        int64_t max_cells) {
  CellGrid g;
  // Cells a hair wider than asked: two points that close are then always in neighbouring
  // cells, even when one sits on a cell edge up to round-off.
  min_size *= 1.0 + 1e-9;
  g.nx = std::max<int32_t>(1, static_cast<int32_t>(std::floor(width / min_size)));
  g.cell_width = width / g.nx;
  g.cell_height = std::max(g.cell_width, min_size);
  g.y_min = y_lo;
  const double rows = std::ceil((y_hi - y_lo) / g.cell_height);
  const double row_cap = std::max<double>(3.0, static_cast<double>(max_cells) / g.nx);
  g.ny = static_cast<int32_t>(std::clamp(rows, 3.0, row_cap));
  g.head.assign(static_cast<size_t>(g.nx) * g.ny, -1);
  g.next.assign(particles, -1);
  g.prev.assign(particles, -1);
  return g;
}

int32_t CellGrid::column_of(double x) const {
  return std::clamp(static_cast<int32_t>(std::floor(x / cell_width)), 0, nx - 1);
}

int32_t CellGrid::row_of(double y) const {
  const double r = std::floor((y - y_min) / cell_height);
  return static_cast<int32_t>(std::clamp(r, 0.0, static_cast<double>(ny - 1)));
}

}  // namespace fallens
