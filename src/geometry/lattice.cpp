#include "geometry/lattice.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"

namespace reflector {

Lattice::Lattice(Border border, int nx, int ny, CellSplit split)
    : border_(std::move(border)), nx_(nx), ny_(ny), split_(split) {
  if (nx < 1 || ny < 1) throw InputError("lattice needs nx, ny >= 1, got " + std::to_string(nx) + " x " + std::to_string(ny));
  cellWidth_ = bounds().width() / nx;
  cellDepth_ = bounds().depth() / ny;
  snapTolerance_ = kSnapFraction * std::min(cellWidth_, cellDepth_);
  free_.assign(pointCount(), 0);
  for (std::size_t i = 0; i < pointCount(); ++i) {
    Vec2 p = point(i);
    if (border_.contains(p) && border_.distance(p) >= snapTolerance_) {
      free_[i] = 1;
      freeIndices_.push_back(i);
    }
  }
}

std::vector<std::size_t> Lattice::freeNeighbours(std::size_t index) const {
  std::vector<std::size_t> neighbours;
  int k0 = column(index), l0 = row(index);
  for (int l = std::max(0, l0 - 1); l <= std::min(ny_ - 1, l0 + 1); ++l) {
    for (int k = std::max(0, k0 - 1); k <= std::min(nx_ - 1, k0 + 1); ++k) {
      if ((k != k0 || l != l0) && isFree(this->index(k, l))) neighbours.push_back(this->index(k, l));
    }
  }
  return neighbours;
}

std::size_t Lattice::nearestIndex(Vec2 p) const {
  auto k = static_cast<int>(std::floor((p.x - bounds().min.x) / cellWidth_));
  auto l = static_cast<int>(std::floor((p.y - bounds().min.y) / cellDepth_));
  return index(std::clamp(k, 0, nx_ - 1), std::clamp(l, 0, ny_ - 1));
}

long Lattice::indexAt(Vec2 p) const {
  std::size_t nearest = nearestIndex(p);
  Vec2 q = point(nearest);
  if (std::abs(q.x - p.x) <= 1e-9 * cellWidth_ && std::abs(q.y - p.y) <= 1e-9 * cellDepth_) {
    return static_cast<long>(nearest);
  }
  return -1;
}

std::string Lattice::toString() const {
  char buffer[200];
  std::snprintf(buffer, sizeof buffer, "Lattice[%d x %d, cell %.6g x %.6g mm, %zu free, %s]", nx_, ny_, cellWidth_,
                cellDepth_, freeIndices_.size(), border_.toString().c_str());
  return buffer;
}

}  // namespace reflector
