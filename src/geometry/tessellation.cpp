#include "geometry/tessellation.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <unordered_map>

#include "core/error.h"

namespace reflector {

namespace {

enum class KeyType : std::uint64_t { Lattice = 0, Corner = 1, VerticalCrossing = 2, HorizontalCrossing = 3 };

std::uint64_t makeKey(KeyType type, std::uint64_t a, std::uint64_t b = 0) {
  return (static_cast<std::uint64_t>(type) << 60) | (a << 30) | b;
}
KeyType typeOfKey(std::uint64_t key) { return static_cast<KeyType>(key >> 60); }
std::uint64_t firstOfKey(std::uint64_t key) { return (key >> 30) & ((1u << 30) - 1); }

double cross(Vec2 a, Vec2 b) { return a.x * b.y - a.y * b.x; }
double triangleArea(Vec2 a, Vec2 b, Vec2 c) { return 0.5 * cross(b - a, c - a); }

// a + t·(b − a), exact at t = 0 and t = 1.
double lerpExact(double a, double b, double t) { return t <= 0.5 ? a + t * (b - a) : b + (1.0 - t) * (a - b); }

// Points on or next to grid lines are resolved by symbolic perturbation: the border is
// thought of as translated by (ε, ε²), which is exactly the rule "a point on a grid line lies
// on its +x / +y side". Quantities that tie at ε = 0 are compared by their first and second
// order terms in ε.
struct Perturbed {
  double value = 0.0, first = 0.0, second = 0.0;
  bool operator<(const Perturbed& o) const {
    if (value != o.value) return value < o.value;
    if (first != o.first) return first < o.first;
    return second < o.second;
  }
  bool operator==(const Perturbed& o) const = default;
};

// A position on a cell's boundary: the side (0 bottom, 1 right, 2 top, 3 left, run
// counter-clockwise) and the distance along it from the side's first corner, with the
// perturbation's terms. A point at a corner belongs to the side that starts there, so corners
// compare exactly.
struct ArcPosition {
  int side = 0;
  Perturbed offset;
};

// Counter-clockwise order of boundary positions seen from a start position: how many sides
// ahead, then the offset along that side. A position equal to the start is 0 ahead; one just
// before it is 4 sides ahead.
struct ArcAhead {
  int sides = 0;
  Perturbed offset;
  bool operator<(const ArcAhead& o) const { return sides != o.sides ? sides < o.sides : offset < o.offset; }
};
ArcAhead arcAhead(const ArcPosition& from, const ArcPosition& to) {
  int sides = (to.side - from.side + 4) % 4;
  if (sides == 0 && to.offset < from.offset) sides = 4;
  return {sides, to.offset};
}

// A crossing of the border with the boundary of one cell.
struct Event {
  std::size_t edge;
  Perturbed t;  // parameter along the edge
  bool entering;
  unsigned vertex;
  ArcPosition arc;
};

struct Chain {
  std::vector<unsigned> vertices;  // entry crossing, border corners inside, exit crossing
  ArcPosition arcIn, arcOut;
};

class Builder {
 public:
  explicit Builder(const Lattice& lattice) : lattice_(lattice), border_(lattice.border()) {
    const int nx = lattice.nx(), ny = lattice.ny();
    gridX_.push_back(lattice.bounds().min.x - lattice.cellWidth());
    for (int k = 0; k < nx; ++k) gridX_.push_back(lattice.x(k));
    gridX_.push_back(lattice.bounds().max.x + lattice.cellWidth());
    gridY_.push_back(lattice.bounds().min.y - lattice.cellDepth());
    for (int l = 0; l < ny; ++l) gridY_.push_back(lattice.y(l));
    gridY_.push_back(lattice.bounds().max.y + lattice.cellDepth());
    tolerance_ = lattice.snapTolerance();
    // A border vertex within rounding of a lattice line (37.5 against 37.500000000000014) is
    // put exactly on it: exact coincidences are resolved by the perturbation, near ones by
    // rounding would not be. The lattice points move by that rounding at most.
    auto snapLines = [](std::vector<double>& lines, double tolerance, auto coordinate, const std::vector<Vec2>& points) {
      for (Vec2 p : points) {
        double v = coordinate(p);
        auto it = std::lower_bound(lines.begin() + 1, lines.end() - 1, v);
        for (auto candidate : {it, it - 1}) {
          if (candidate > lines.begin() && candidate < lines.end() - 1 && std::abs(*candidate - v) <= tolerance) *candidate = v;
        }
      }
    };
    snapLines(gridX_, 1e-9 * lattice.cellWidth(), [](Vec2 p) { return p.x; }, border_.points());
    snapLines(gridY_, 1e-9 * lattice.cellDepth(), [](Vec2 p) { return p.y; }, border_.points());
    cellCountX_ = nx + 1;
    cellCountY_ = ny + 1;
  }

  Tessellation build() {
    bucketEdges();
    for (int j = 0; j < cellCountY_; ++j) {
      for (int i = 0; i < cellCountX_; ++i) buildCell(i, j);
    }
    return finish();
  }

 private:
  // The cell index (along one axis) holding coordinate v: lines[i] <= v < lines[i + 1].
  static int cellOf(const std::vector<double>& lines, double v) {
    auto it = std::upper_bound(lines.begin(), lines.end(), v);
    int i = static_cast<int>(it - lines.begin()) - 1;
    return std::clamp(i, 0, static_cast<int>(lines.size()) - 2);
  }

  void bucketEdges() {
    buckets_.assign(static_cast<std::size_t>(cellCountX_ * cellCountY_), {});
    for (std::size_t e = 0; e < border_.size(); ++e) {
      Vec2 p = border_.edgeStart(e), q = border_.edgeEnd(e);
      int i0 = cellOf(gridX_, std::min(p.x, q.x)), i1 = cellOf(gridX_, std::max(p.x, q.x));
      int j0 = cellOf(gridY_, std::min(p.y, q.y)), j1 = cellOf(gridY_, std::max(p.y, q.y));
      for (int j = j0; j <= j1; ++j) {
        for (int i = i0; i <= i1; ++i) buckets_[static_cast<std::size_t>(j * cellCountX_ + i)].push_back(e);
      }
    }
  }

  unsigned vertexFor(std::uint64_t key, Vec2 position) {
    auto [it, inserted] = idOfKey_.try_emplace(key, static_cast<unsigned>(positions_.size()));
    if (inserted) {
      positions_.push_back(position);
      keys_.push_back(key);
    }
    return it->second;
  }

  unsigned latticeVertex(int gridI, int gridJ) {
    if (gridI < 1 || gridI > lattice_.nx() || gridJ < 1 || gridJ > lattice_.ny()) {
      throw std::logic_error("tessellation: a cell piece reached the margin outside the border's bounding box");
    }
    std::size_t index = lattice_.index(gridI - 1, gridJ - 1);
    return vertexFor(makeKey(KeyType::Lattice, index), {gridX_[gridI], gridY_[gridJ]});
  }

  unsigned cornerVertex(std::size_t corner) { return vertexFor(makeKey(KeyType::Corner, corner), border_.points()[corner]); }

  void addPiece(int i, int j, std::vector<unsigned> piece) {
    pieces_.push_back(std::move(piece));
    pieceCells_.push_back(j * cellCountX_ + i);
  }

  // A cell the border does not enter is wholly inside or wholly outside; only inner cells (all
  // four corners lattice points) can be inside. Inside cells give two triangles.
  void addWholeCellIfInside(int i, int j) {
    bool inner = i >= 1 && i < cellCountX_ - 1 && j >= 1 && j < cellCountY_ - 1;
    if (!inner || !border_.contains({0.5 * (gridX_[i] + gridX_[i + 1]), 0.5 * (gridY_[j] + gridY_[j + 1])})) return;
    unsigned v00 = latticeVertex(i, j), v10 = latticeVertex(i + 1, j);
    unsigned v11 = latticeVertex(i + 1, j + 1), v01 = latticeVertex(i, j + 1);
    addPiece(i, j, {v10, v11, v01, v00});  // ear clipping cuts it along v00–v11
  }

  void buildCell(int i, int j) {
    const auto& bucket = buckets_[static_cast<std::size_t>(j * cellCountX_ + i)];
    const double a1 = gridX_[i], a2 = gridX_[i + 1], b1 = gridY_[j], b2 = gridY_[j + 1];
    if (bucket.empty()) {
      addWholeCellIfInside(i, j);
      return;
    }

    // Step 1: where the border enters and leaves this cell, in border order. A point counts
    // as inside when a1 <= x < a2 and b1 <= y < b2.
    std::vector<Event> events;
    for (std::size_t e : bucket) {
      Vec2 p = border_.edgeStart(e), q = border_.edgeEnd(e);
      bool conditions[4] = {p.y >= b1, p.x < a2, p.y < b2, p.x >= a1};  // bottom, right, top, left
      struct LineCrossing {
        Perturbed t;
        int side;
        bool atGridPoint = false;  // the edge passes through the cell corner on this line
      };
      LineCrossing crossings[4];
      int count = 0;
      const double dx = q.x - p.x, dy = q.y - p.y;
      // With the border moved by (ε, ε²): x + ε = a moves t by −ε/dx, y + ε² = b by −ε²/dy.
      auto addVertical = [&](double a, int side) {
        if ((p.x < a) != (q.x < a)) crossings[count++] = {{(a - p.x) / dx, -1.0 / dx, 0.0}, side};
      };
      auto addHorizontal = [&](double b, int side) {
        if ((p.y < b) != (q.y < b)) crossings[count++] = {{(b - p.y) / dy, 0.0, -1.0 / dy}, side};
      };
      addHorizontal(b1, 0);
      addVertical(a2, 1);
      addHorizontal(b2, 2);
      addVertical(a1, 3);
      // An edge through a cell corner crosses both lines there: rounding must not order the two
      // crossings, the perturbation does.
      for (int v = 0; v < count; ++v) {
        for (int hz = 0; hz < count; ++hz) {
          bool vertical = crossings[v].side % 2 == 1, horizontal = crossings[hz].side % 2 == 0;
          if (vertical && horizontal && std::abs(crossings[v].t.value - crossings[hz].t.value) <= 1e-12) {
            crossings[hz].t.value = crossings[v].t.value;
            crossings[v].atGridPoint = crossings[hz].atGridPoint = true;
          }
        }
      }
      for (int a = 1; a < count; ++a) {  // insertion sort of at most 4
        for (int b = a; b > 0 && crossings[b].t < crossings[b - 1].t; --b) std::swap(crossings[b], crossings[b - 1]);
      }
      bool inside = conditions[0] && conditions[1] && conditions[2] && conditions[3];
      for (int c = 0; c < count; ++c) {
        int side = crossings[c].side;
        conditions[side] = !conditions[side];
        bool now = conditions[0] && conditions[1] && conditions[2] && conditions[3];
        if (now == inside) continue;
        inside = now;
        double t = crossings[c].t.value;
        Vec2 point;
        std::uint64_t key;
        Perturbed offset;
        if (side == 1 || side == 3) {
          int gridI = side == 3 ? i : i + 1;
          point = {gridX_[gridI], lerpExact(p.y, q.y, t)};
          if (crossings[c].atGridPoint) point.y = std::abs(point.y - b1) < std::abs(point.y - b2) ? b1 : b2;
          key = makeKey(KeyType::VerticalCrossing, e, static_cast<std::uint64_t>(gridI));
        } else {
          int gridJ = side == 0 ? j : j + 1;
          point = {lerpExact(p.x, q.x, t), gridY_[gridJ]};
          if (crossings[c].atGridPoint) point.x = std::abs(point.x - a1) < std::abs(point.x - a2) ? a1 : a2;
          key = makeKey(KeyType::HorizontalCrossing, e, static_cast<std::uint64_t>(gridJ));
        }
        unsigned vertex = vertexFor(key, point);
        point = positions_[vertex];
        // The crossing point moves along the side with the perturbation.
        // Along a side the position is the raw coordinate, signed to grow counter-clockwise
        // (differences of far-apart coordinates would lose the bits that order close points).
        switch (side) {
          case 0: offset = {point.x, 1.0, -dx / dy}; break;
          case 1: offset = {point.y, -dy / dx, 1.0}; break;
          case 2: offset = {-point.x, -1.0, dx / dy}; break;
          default: offset = {-point.y, dy / dx, -1.0}; break;
        }
        ArcPosition arc{side, offset};
        const double sideStart[4] = {a1, b1, -a2, -b2};
        const double sideEnd[4] = {a2, b2, -a1, -b1};
        arc.offset.value = std::max(arc.offset.value, sideStart[side]);
        if (arc.offset.value >= sideEnd[side]) arc = {(side + 1) % 4, {sideStart[(side + 1) % 4], offset.first, offset.second}};
        events.push_back({e, crossings[c].t, now, vertex, arc});
      }
    }
    if (events.empty()) {
      addWholeCellIfInside(i, j);  // the bucket's edges only pass by
      return;
    }
    std::sort(events.begin(), events.end(), [](const Event& x, const Event& y) {
      return x.edge < y.edge || (x.edge == y.edge && x.t < y.t);
    });

    // Step 2: chains of the border inside the cell, each from an entry to the next exit.
    std::size_t first = 0;
    while (first < events.size() && !events[first].entering) ++first;
    if (first == events.size() || events.size() % 2 != 0) {
      throw std::logic_error("tessellation: border entries and exits of a cell do not alternate");
    }
    std::vector<Chain> chains;
    const std::size_t n = border_.size();
    for (std::size_t m = 0; m < events.size(); m += 2) {
      const Event& entry = events[(first + m) % events.size()];
      const Event& exit = events[(first + m + 1) % events.size()];
      if (!entry.entering || exit.entering) {
        throw std::logic_error("tessellation: border entries and exits of a cell do not alternate");
      }
      Chain chain;
      chain.arcIn = entry.arc;
      chain.arcOut = exit.arc;
      chain.vertices.push_back(entry.vertex);
      if (exit.edge != entry.edge || exit.t < entry.t) {
        for (std::size_t corner = (entry.edge + 1) % n;; corner = (corner + 1) % n) {
          chain.vertices.push_back(cornerVertex(corner));
          if (corner == exit.edge) break;
        }
      }
      chain.vertices.push_back(exit.vertex);
      // Chains of zero length (the border touching a grid line) are kept: their order along
      // the cell boundary is exact under the perturbation, and their vertices are shared with
      // the neighbouring cell.
      chains.push_back(std::move(chain));
    }
    if (chains.empty()) {
      addWholeCellIfInside(i, j);  // the border only touches the cell's boundary
      return;
    }

    // Step 3: pieces: follow a chain, then the cell boundary counter-clockwise (passing the
    // cell's corners) to the next entry, until the piece closes.
    const ArcPosition cornerArcs[4] = {{0, {a1, 0.0, 0.0}}, {1, {b1, 0.0, 0.0}}, {2, {-a2, 0.0, 0.0}}, {3, {-b2, 0.0, 0.0}}};
    const int cornerGrid[4][2] = {{i, j}, {i + 1, j}, {i + 1, j + 1}, {i, j + 1}};
    std::vector<bool> used(chains.size(), false);
    for (std::size_t start = 0; start < chains.size(); ++start) {
      if (used[start]) continue;
      std::vector<unsigned> piece;
      std::size_t current = start;
      for (std::size_t guard = 0;; ++guard) {
        if (guard > chains.size()) throw std::logic_error("tessellation: a cell piece does not close");
        used[current] = true;
        const Chain& chain = chains[current];
        piece.insert(piece.end(), chain.vertices.begin(), chain.vertices.end());
        std::size_t next = chains.size();
        ArcAhead bestDistance{5, {}};
        for (std::size_t c = 0; c < chains.size(); ++c) {
          ArcAhead distance = arcAhead(chain.arcOut, chains[c].arcIn);
          if (distance < bestDistance) {
            bestDistance = distance;
            next = c;
          }
        }
        std::vector<std::pair<ArcAhead, int>> passed;
        const ArcAhead here = arcAhead(chain.arcOut, chain.arcOut);
        for (int corner = 0; corner < 4; ++corner) {
          ArcAhead distance = arcAhead(chain.arcOut, cornerArcs[corner]);
          if (here < distance && distance < bestDistance) passed.push_back({distance, corner});
        }
        std::sort(passed.begin(), passed.end(),
                  [](const std::pair<ArcAhead, int>& x, const std::pair<ArcAhead, int>& y) { return x.first < y.first; });
        for (const auto& [distance, corner] : passed) {
          piece.push_back(latticeVertex(cornerGrid[corner][0], cornerGrid[corner][1]));
        }
        if (next == start) break;
        if (used[next]) throw std::logic_error("tessellation: cell pieces overlap");
        current = next;
      }
      addPiece(i, j, std::move(piece));
    }
  }

  // Union-find over vertex ids; the root is the vertex of highest priority.
  unsigned find(unsigned v) {
    while (parent_[v] != v) {
      parent_[v] = parent_[parent_[v]];
      v = parent_[v];
    }
    return v;
  }
  int priority(unsigned v) const {
    switch (typeOfKey(keys_[v])) {
      case KeyType::Corner: return 2;
      case KeyType::Lattice: return 0;
      default: return 1;
    }
  }
  void merge(unsigned a, unsigned b) {
    a = find(a);
    b = find(b);
    if (a == b) return;
    if (priority(b) > priority(a) || (priority(b) == priority(a) && b < a)) std::swap(a, b);
    parent_[b] = a;
  }

  // Cells of a hash grid with side tolerance.
  std::int64_t hashCell(double v) const { return static_cast<std::int64_t>(std::floor(v / tolerance_)); }
  static std::uint64_t hashKey(std::int64_t cx, std::int64_t cy) {
    return static_cast<std::uint64_t>(cx) * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint64_t>(cy);
  }

  void snapVertices() {
    parent_.resize(positions_.size());
    std::iota(parent_.begin(), parent_.end(), 0u);
    const std::size_t n = border_.size();
    // Crossings next to one of their edge's ends become that corner.
    const std::size_t originalCount = positions_.size();
    for (unsigned v = 0; v < originalCount; ++v) {
      KeyType type = typeOfKey(keys_[v]);
      if (type != KeyType::VerticalCrossing && type != KeyType::HorizontalCrossing) continue;
      std::size_t edge = firstOfKey(keys_[v]);
      for (std::size_t corner : {edge, (edge + 1) % n}) {
        if (glm::length(positions_[v] - border_.points()[corner]) < tolerance_) {
          unsigned c = cornerVertex(corner);
          if (parent_.size() < positions_.size()) parent_.push_back(c);
          merge(c, v);
        }
      }
    }
    // Fixed vertices (crossings, corners) closer than the tolerance merge; corners never merge
    // with each other, so the border polygon is kept.
    std::unordered_multimap<std::uint64_t, unsigned> grid;
    for (unsigned v = 0; v < positions_.size(); ++v) {
      if (typeOfKey(keys_[v]) == KeyType::Lattice) continue;
      grid.emplace(hashKey(hashCell(positions_[v].x), hashCell(positions_[v].y)), v);
    }
    auto forNearbyFixed = [&](Vec2 p, int reach, auto&& visit) {
      std::int64_t cx = hashCell(p.x), cy = hashCell(p.y);
      for (std::int64_t dy = -reach; dy <= reach; ++dy) {
        for (std::int64_t dx = -reach; dx <= reach; ++dx) {
          auto range = grid.equal_range(hashKey(cx + dx, cy + dy));
          for (auto it = range.first; it != range.second; ++it) visit(it->second);
        }
      }
    };
    for (unsigned v = 0; v < positions_.size(); ++v) {
      KeyType type = typeOfKey(keys_[v]);
      if (type == KeyType::Lattice) continue;
      forNearbyFixed(positions_[v], 1, [&](unsigned other) {
        if (other == v || (type == KeyType::Corner && typeOfKey(keys_[other]) == KeyType::Corner)) return;
        if (glm::length(positions_[other] - positions_[v]) < tolerance_) merge(other, v);
      });
    }
    // Lattice points that are not free (on or next to the border) become the nearest fixed vertex.
    for (unsigned v = 0; v < positions_.size(); ++v) {
      if (typeOfKey(keys_[v]) != KeyType::Lattice || lattice_.isFree(firstOfKey(keys_[v]))) continue;
      double best = 2.0 * tolerance_;
      unsigned nearest = v;
      forNearbyFixed(positions_[v], 2, [&](unsigned other) {
        double d = glm::length(positions_[other] - positions_[v]);
        if (d < best) {
          best = d;
          nearest = other;
        }
      });
      if (nearest != v) merge(nearest, v);
    }
  }

  std::vector<std::array<unsigned, 3>> earClip(std::vector<unsigned> polygon, double minimumArea) const {
    std::vector<std::array<unsigned, 3>> triangles;
    auto position = [&](unsigned v) { return positions_[v]; };
    while (polygon.size() > 3) {
      const std::size_t m = polygon.size();
      std::size_t bestEar = m;
      for (std::size_t c = 0; c < m && bestEar == m; ++c) {
        unsigned a = polygon[(c + m - 1) % m], b = polygon[c], d = polygon[(c + 1) % m];
        Vec2 pa = position(a), pb = position(b), pd = position(d);
        if (triangleArea(pa, pb, pd) <= minimumArea) continue;
        bool blocked = false;
        for (std::size_t o = 0; o < m && !blocked; ++o) {
          unsigned v = polygon[o];
          if (v == a || v == b || v == d) continue;
          Vec2 p = position(v);
          if (p == pa || p == pb || p == pd) continue;
          double eps = -1e-12 * (std::abs(triangleArea(pa, pb, pd)) + minimumArea);
          if (triangleArea(pa, pb, p) >= eps && triangleArea(pb, pd, p) >= eps && triangleArea(pd, pa, p) >= eps) {
            blocked = true;
          }
        }
        if (!blocked) bestEar = c;
      }
      if (bestEar == m) {
        // Numerically stuck: take the largest convex corner.
        double bestArea = minimumArea;
        for (std::size_t c = 0; c < m; ++c) {
          double area = triangleArea(position(polygon[(c + m - 1) % m]), position(polygon[c]), position(polygon[(c + 1) % m]));
          if (area > bestArea) {
            bestArea = area;
            bestEar = c;
          }
        }
        // (Corners all flat to rounding: a border of points closer than the lattice resolves.)
        if (bestEar == m) {
          const std::string& origin = border_.origin();
          throw InputError((origin.empty() ? std::string("the border") : origin) +
                           ": a cell piece of the " + std::to_string(lattice_.nx()) + " x " + std::to_string(lattice_.ny()) +
                           " lattice cannot be triangulated (its corners along the border are flat to rounding): give "
                           "the border fewer points, or its points more room between them");
        }
      }
      triangles.push_back({polygon[(bestEar + m - 1) % m], polygon[bestEar], polygon[(bestEar + 1) % m]});
      polygon.erase(polygon.begin() + static_cast<long>(bestEar));
    }
    if (triangleArea(position(polygon[0]), position(polygon[1]), position(polygon[2])) > minimumArea) {
      triangles.push_back({polygon[0], polygon[1], polygon[2]});
    }
    return triangles;
  }

  Tessellation finish() {
    snapVertices();
    Tessellation result;
    std::vector<unsigned> finalIndex(positions_.size(), std::numeric_limits<unsigned>::max());
    auto finalVertex = [&](unsigned v) {
      unsigned root = find(v);
      if (finalIndex[root] == std::numeric_limits<unsigned>::max()) {
        finalIndex[root] = static_cast<unsigned>(result.vertices.size());
        TessellationVertex vertex;
        vertex.position = positions_[root];
        if (typeOfKey(keys_[root]) == KeyType::Lattice) {
          std::size_t index = firstOfKey(keys_[root]);
          if (lattice_.isFree(index)) vertex.latticeIndex = static_cast<long>(index);
        }
        result.vertices.push_back(vertex);
      }
      return finalIndex[root];
    };
    const double cellArea = lattice_.cellWidth() * lattice_.cellDepth();
    const double minimumArea = 1e-12 * cellArea;

    // Step 1: resolve merged vertices and drop the repeats they leave.
    std::vector<std::vector<unsigned>> polygons;
    std::vector<std::vector<unsigned>> verticesOfCell(static_cast<std::size_t>(cellCountX_ * cellCountY_));
    for (std::size_t p = 0; p < pieces_.size(); ++p) {
      std::vector<unsigned> polygon;
      for (unsigned v : pieces_[p]) {
        unsigned root = find(v);
        if (polygon.empty() || polygon.back() != root) polygon.push_back(root);
      }
      while (polygon.size() > 1 && polygon.back() == polygon.front()) polygon.pop_back();
      auto& cellVertices = verticesOfCell[static_cast<std::size_t>(pieceCells_[p])];
      cellVertices.insert(cellVertices.end(), polygon.begin(), polygon.end());
      polygons.push_back(std::move(polygon));
    }
    for (auto& cellVertices : verticesOfCell) {
      std::sort(cellVertices.begin(), cellVertices.end());
      cellVertices.erase(std::unique(cellVertices.begin(), cellVertices.end()), cellVertices.end());
    }

    // Step 2: a vertex of a neighbouring piece lying on a piece's edge (the border touching a
    // cell side, or a vertex moved there by snapping) is inserted into that edge, so both sides
    // share it and no T-junction remains.
    for (std::size_t p = 0; p < polygons.size(); ++p) {
      const auto& polygon = polygons[p];
      if (polygon.size() < 3) continue;
      const int cell = pieceCells_[p];
      const int ci = cell % cellCountX_, cj = cell / cellCountX_;
      std::vector<unsigned> candidates;
      for (int j = std::max(0, cj - 1); j <= std::min(cellCountY_ - 1, cj + 1); ++j) {
        for (int i = std::max(0, ci - 1); i <= std::min(cellCountX_ - 1, ci + 1); ++i) {
          const auto& cellVertices = verticesOfCell[static_cast<std::size_t>(j * cellCountX_ + i)];
          candidates.insert(candidates.end(), cellVertices.begin(), cellVertices.end());
        }
      }
      std::sort(candidates.begin(), candidates.end());
      candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
      std::vector<unsigned> refined;
      for (std::size_t k = 0; k < polygon.size(); ++k) {
        unsigned a = polygon[k], b = polygon[(k + 1) % polygon.size()];
        refined.push_back(a);
        Vec2 pa = positions_[a], ab = positions_[b] - pa;
        double length2 = glm::dot(ab, ab);
        if (length2 == 0.0) continue;
        std::vector<std::pair<double, unsigned>> onEdge;
        for (unsigned c : candidates) {
          if (c == a || c == b) continue;
          Vec2 pc = positions_[c];
          double u = glm::dot(pc - pa, ab) / length2;
          if (u <= 0.0 || u >= 1.0) continue;
          if (glm::length(pa + u * ab - pc) < tolerance_ && glm::length(pc - pa) >= tolerance_ &&
              glm::length(pc - positions_[b]) >= tolerance_) {
            onEdge.push_back({u, c});
          }
        }
        std::sort(onEdge.begin(), onEdge.end());
        for (const auto& entry : onEdge) refined.push_back(entry.second);
      }
      polygons[p] = std::move(refined);
    }

    // Step 3: split polygons pinched at a repeated vertex, then triangulate each loop.
    std::vector<std::vector<unsigned>> loops;
    for (auto& polygon : polygons) {
      std::vector<std::vector<unsigned>> pending{std::move(polygon)};
      while (!pending.empty()) {
        std::vector<unsigned> loop = std::move(pending.back());
        pending.pop_back();
        bool split = false;
        for (std::size_t x = 0; x < loop.size() && !split; ++x) {
          for (std::size_t y = x + 1; y < loop.size() && !split; ++y) {
            if (loop[x] != loop[y]) continue;
            pending.emplace_back(loop.begin() + static_cast<long>(x), loop.begin() + static_cast<long>(y));
            std::vector<unsigned> rest(loop.begin() + static_cast<long>(y), loop.end());
            rest.insert(rest.end(), loop.begin(), loop.begin() + static_cast<long>(x));
            pending.push_back(std::move(rest));
            split = true;
          }
        }
        if (!split) loops.push_back(std::move(loop));
      }
    }
    for (const auto& polygon : loops) {
      if (polygon.size() < 3) continue;
      std::vector<Vec2> points;
      for (unsigned v : polygon) points.push_back(positions_[v]);
      if (signedArea(points) <= minimumArea) continue;
      for (const auto& triangle : earClip(polygon, minimumArea)) {
        result.triangles.push_back({finalVertex(triangle[0]), finalVertex(triangle[1]), finalVertex(triangle[2])});
      }
    }
    std::size_t used = 0;
    for (unsigned v = 0; v < positions_.size(); ++v) used += (find(v) == v) ? 1 : 0;
    result.mergedVertices = positions_.size() - used;
    return result;
  }

  const Lattice& lattice_;
  const Border& border_;
  std::vector<double> gridX_, gridY_;
  int cellCountX_ = 0, cellCountY_ = 0;
  double tolerance_ = 0.0;
  std::vector<std::vector<std::size_t>> buckets_;
  std::unordered_map<std::uint64_t, unsigned> idOfKey_;
  std::vector<Vec2> positions_;
  std::vector<std::uint64_t> keys_;
  std::vector<std::vector<unsigned>> pieces_;
  std::vector<int> pieceCells_;
  std::vector<unsigned> parent_;
};

}  // namespace

namespace {

// Replaces the triangles on the upper side of the border frame's axis (y > 0 when mirrorY, else
// x > 0) by the mirror images of those on the lower side, keeping the row of cells the axis
// runs through (an even lattice's middle row: its inner cells are planar under mirrored
// heights, so their diagonal does not matter). False, with the tessellation unchanged, when the
// region is not symmetric: a vertex without a mirror image of the same kind (a free lattice
// point's image is the mirror lattice point, a fixed vertex's a fixed vertex), or areas that
// differ.
bool mirrorHalf(Tessellation& tessellation, const Lattice& lattice, bool mirrorY) {
  const auto& vertices = tessellation.vertices;
  const int n = mirrorY ? lattice.ny() : lattice.nx();
  auto along = [&](Vec2 p) { return mirrorY ? p.y : p.x; };
  auto image = [&](Vec2 p) { return mirrorY ? Vec2(p.x, -p.y) : Vec2(-p.x, p.y); };
  auto line = [&](int i) { return mirrorY ? lattice.y(i) : lattice.x(i); };
  // Vertices closer than the snap tolerance were merged into the one made first, which on the
  // two sides of the axis need not be mirror images (a convex octagon's at 19 × 15 were 0.0085 mm
  // apart): a vertex's image is the nearest vertex within the snap tolerance (unique but for
  // ties: the merged vertices are at least that far apart).
  const double tolerance = lattice.snapTolerance();
  // Each vertex's mirror image, found on a grid of the tolerance (and its neighbouring cells).
  auto cellKey = [&](long a, long b) { return (static_cast<std::uint64_t>(a) << 32) ^ static_cast<std::uint64_t>(b & 0xffffffff); };
  std::unordered_map<std::uint64_t, std::vector<unsigned>> byCell;
  auto quantize = [&](double v) { return std::lround(v / (4.0 * tolerance)); };
  for (unsigned v = 0; v < vertices.size(); ++v) {
    byCell[cellKey(quantize(vertices[v].position.x), quantize(vertices[v].position.y))].push_back(v);
  }
  std::vector<unsigned> mirror(vertices.size());
  for (unsigned v = 0; v < vertices.size(); ++v) {
    const Vec2 target = image(vertices[v].position);
    const long qx = quantize(target.x), qy = quantize(target.y);
    long found = -1;
    double nearest = tolerance;
    for (long dx = -1; dx <= 1; ++dx) {
      for (long dy = -1; dy <= 1; ++dy) {
        auto it = byCell.find(cellKey(qx + dx, qy + dy));
        if (it == byCell.end()) continue;
        for (unsigned w : it->second) {
          const double distance = glm::length(vertices[w].position - target);
          if (distance <= nearest) {
            nearest = distance;
            found = w;
          }
        }
      }
    }
    if (found < 0) return false;
    const long index = vertices[v].latticeIndex, other = vertices[static_cast<std::size_t>(found)].latticeIndex;
    if (index < 0 || other < 0) {
      if (index != other) return false;
    } else {
      const auto point = static_cast<std::size_t>(index);
      const int k = lattice.column(point), l = lattice.row(point);
      const std::size_t expected = mirrorY ? lattice.index(k, lattice.ny() - 1 - l) : lattice.index(lattice.nx() - 1 - k, l);
      if (static_cast<std::size_t>(other) != expected) return false;
    }
    mirror[v] = static_cast<unsigned>(found);
  }
  // Sides by the triangles' centroids: −1 below the axis, +1 above, 0 in the middle row.
  const bool middleRow = n % 2 == 0;
  const double middleLow = middleRow ? line(n / 2 - 1) : 0.0, middleHigh = middleRow ? line(n / 2) : 0.0;
  auto side = [&](const std::array<unsigned, 3>& t) {
    const double c = (along(vertices[t[0]].position) + along(vertices[t[1]].position) + along(vertices[t[2]].position)) / 3.0;
    if (middleRow && c > middleLow && c < middleHigh) return 0;
    return c < 0.0 ? -1 : 1;
  };
  auto area = [&](const std::array<unsigned, 3>& t) {
    return std::abs(triangleArea(vertices[t[0]].position, vertices[t[1]].position, vertices[t[2]].position));
  };
  std::vector<std::array<unsigned, 3>> result;
  double lowerArea = 0.0, upperArea = 0.0;
  for (const auto& t : tessellation.triangles) {
    const int s = side(t);
    if (s > 0) {
      upperArea += area(t);
      continue;
    }
    result.push_back(t);
    if (s < 0) {
      lowerArea += area(t);
      // A mirror reverses the orientation: two corners swap to keep it counter-clockwise.
      result.push_back({mirror[t[0]], mirror[t[2]], mirror[t[1]]});
    }
  }
  // (Snapped vertices a little off their images change the areas by about the tolerance times
  // the border's length; a misclassified triangle by a whole cell's share.)
  if (std::abs(lowerArea - upperArea) > 1e-4 * std::max(lowerArea, upperArea)) return false;
  tessellation.triangles = std::move(result);
  return true;
}

}  // namespace

Tessellation tessellate(const Lattice& lattice) {
  Tessellation tessellation = Builder(lattice).build();
  if (lattice.cellSplit() == CellSplit::Paper) return tessellation;
  Tessellation mirrored = tessellation;
  bool symmetric = mirrorHalf(mirrored, lattice, true);
  if (symmetric && lattice.cellSplit() == CellSplit::MirroredXY) symmetric = mirrorHalf(mirrored, lattice, false);
  if (!symmetric) return tessellation;
  mirrored.mirrored = true;
  return mirrored;
}

}  // namespace reflector
