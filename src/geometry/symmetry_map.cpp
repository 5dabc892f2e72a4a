#include "geometry/symmetry_map.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <stdexcept>

namespace reflector {

const char* symmetryKindName(SymmetryKind kind) {
  switch (kind) {
    case SymmetryKind::None: return "none";
    case SymmetryKind::Bilateral: return "bilateral";
    case SymmetryKind::Biaxial: return "biaxial";
    case SymmetryKind::Rotational: return "rotational";
  }
  return "none";
}

namespace {

// Solves A x = b for a small dense symmetric positive definite A (Gaussian elimination with
// partial pivoting).
std::vector<double> solveDense(std::vector<double> a, std::vector<double> b) {
  const std::size_t n = b.size();
  for (std::size_t c = 0; c < n; ++c) {
    std::size_t pivot = c;
    for (std::size_t r = c + 1; r < n; ++r) {
      if (std::abs(a[r * n + c]) > std::abs(a[pivot * n + c])) pivot = r;
    }
    for (std::size_t k = 0; k < n; ++k) std::swap(a[c * n + k], a[pivot * n + k]);
    std::swap(b[c], b[pivot]);
    double diagonal = a[c * n + c];
    if (diagonal == 0.0) continue;
    for (std::size_t r = c + 1; r < n; ++r) {
      double factor = a[r * n + c] / diagonal;
      if (factor == 0.0) continue;
      for (std::size_t k = c; k < n; ++k) a[r * n + k] -= factor * a[c * n + k];
      b[r] -= factor * b[c];
    }
  }
  std::vector<double> x(n, 0.0);
  for (std::size_t c = n; c-- > 0;) {
    double sum = b[c];
    for (std::size_t k = c + 1; k < n; ++k) sum -= a[c * n + k] * x[k];
    x[c] = a[c * n + c] != 0.0 ? sum / a[c * n + c] : 0.0;
  }
  return x;
}

}  // namespace

ParameterMap::ParameterMap(const Lattice& lattice, SymmetryKind kind, Vec2 axis)
    : lattice_(&lattice), kind_(kind), axis_(axis), parameterOfPoint_(lattice.pointCount(), -1) {
  if (kind == SymmetryKind::Rotational) {
    // Knots over the free points' radii.
    std::vector<double> radii;
    for (std::size_t i : lattice.freeIndices()) radii.push_back(radiusOf(i));
    if (radii.empty()) return;
    std::sort(radii.begin(), radii.end());
    const double tolerance = 1e-9 * std::min(lattice.cellWidth(), lattice.cellDepth());
    std::size_t distinct = 1;
    for (std::size_t k = 1; k < radii.size(); ++k) distinct += radii[k] - radii[k - 1] > tolerance ? 1 : 0;
    std::size_t knots = std::min<std::size_t>({static_cast<std::size_t>(std::max(lattice.nx(), lattice.ny()) / 2 + 1), distinct, 64});
    double low = radii.front(), high = radii.back();
    if (knots <= 1 || high - low <= tolerance) {
      knotRadii_ = {low};
      return;
    }
    for (std::size_t k = 0; k < knots; ++k) knotRadii_.push_back(low + (high - low) * static_cast<double>(k) / static_cast<double>(knots - 1));
    knotRadii_.back() = high;
    return;
  }

  // Class maps: union the free points with their free mirror images.
  std::vector<std::size_t> parent(lattice.pointCount());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](std::size_t v) {
    while (parent[v] != v) v = parent[v] = parent[parent[v]];
    return v;
  };
  std::vector<std::size_t> unmatched;  // free points with an image that is no free point
  for (std::size_t i : lattice.freeIndices()) {
    Vec2 p = lattice.point(i);
    std::vector<Vec2> images;
    if (kind == SymmetryKind::Bilateral || kind == SymmetryKind::Biaxial) images.push_back({p.x, -p.y});
    if (kind == SymmetryKind::Biaxial) {
      images.push_back({-p.x, p.y});
      images.push_back({-p.x, -p.y});
    }
    bool matched = true;
    for (Vec2 image : images) {
      long j = lattice.indexAt(image);
      if (j >= 0 && lattice.isFree(static_cast<std::size_t>(j))) {
        std::size_t a = find(i), b = find(static_cast<std::size_t>(j));
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
      } else {
        matched = false;
      }
    }
    if (!matched) {
      ++unmatchedPoints_;
      unmatched.push_back(i);
    }
  }
  for (std::size_t i : lattice.freeIndices()) {
    std::size_t root = find(i);
    if (parameterOfPoint_[root] < 0) {
      parameterOfPoint_[root] = static_cast<long>(members_.size());
      members_.emplace_back();
    }
    parameterOfPoint_[i] = parameterOfPoint_[root];
    members_[static_cast<std::size_t>(parameterOfPoint_[i])].push_back(i);
  }
  for (std::size_t i : unmatched) aloneUnmatched_ += members_[static_cast<std::size_t>(parameterOfPoint_[i])].size() == 1;
}

std::optional<std::string> ParameterMap::unmatchedWarning() const {
  if (unmatchedPoints_ == 0) return std::nullopt;
  return "symmetry '" + std::string(symmetryKindName(kind_)) + "': " + std::to_string(unmatchedPoints_) + " of " +
         std::to_string(lattice_->freeCount()) + " free points of the " + std::to_string(lattice_->nx()) + " x " +
         std::to_string(lattice_->ny()) +
         " lattice lack a mirror image among its free points (the border is not symmetric about the axes): " +
         (aloneUnmatched_ == unmatchedPoints_ ? std::string("they keep heights of their own")
          : aloneUnmatched_ == 0
              ? std::string("each shares its height with the images it has")
              : std::to_string(aloneUnmatched_) + " keep heights of their own, the rest share theirs with the images they have");
}

std::vector<std::vector<std::size_t>> ParameterMap::equalHeightGroups() const {
  std::vector<std::vector<std::size_t>> groups;
  if (kind_ != SymmetryKind::Rotational) {
    for (const auto& group : members_)
      if (group.size() >= 2) groups.push_back(group);
    return groups;
  }
  std::vector<std::pair<double, std::size_t>> byRadius;
  for (std::size_t i : lattice_->freeIndices()) byRadius.emplace_back(radiusOf(i), i);
  std::sort(byRadius.begin(), byRadius.end());
  for (std::size_t k = 0; k < byRadius.size();) {
    std::size_t end = k + 1;
    while (end < byRadius.size() && byRadius[end].first - byRadius[k].first <= 1e-6) ++end;
    if (end - k >= 2) {
      std::vector<std::size_t> group;
      for (std::size_t m = k; m < end; ++m) group.push_back(byRadius[m].second);
      groups.push_back(std::move(group));
    }
    k = end;
  }
  return groups;
}

double ParameterMap::radiusOf(std::size_t index) const { return glm::length(lattice_->point(index) - axis_); }

std::vector<double> ParameterMap::heightsFromParameters(const std::vector<double>& parameters) const {
  if (parameters.size() != parameterCount()) {
    throw std::invalid_argument("heightsFromParameters: " + std::to_string(parameters.size()) + " parameters for a map of " +
                                std::to_string(parameterCount()));
  }
  std::vector<double> heights(lattice_->pointCount(), 0.0);
  if (kind_ != SymmetryKind::Rotational) {
    for (std::size_t p = 0; p < members_.size(); ++p) {
      for (std::size_t i : members_[p]) heights[i] = parameters[p];
    }
    return heights;
  }
  if (knotRadii_.empty()) return heights;
  for (std::size_t i : lattice_->freeIndices()) {
    double r = radiusOf(i);
    if (knotRadii_.size() == 1) {
      heights[i] = parameters[0];
      continue;
    }
    auto it = std::upper_bound(knotRadii_.begin(), knotRadii_.end(), r);
    std::size_t k = std::clamp<std::size_t>(static_cast<std::size_t>(it - knotRadii_.begin()), 1, knotRadii_.size() - 1) - 1;
    double t = std::clamp((r - knotRadii_[k]) / (knotRadii_[k + 1] - knotRadii_[k]), 0.0, 1.0);
    heights[i] = (1.0 - t) * parameters[k] + t * parameters[k + 1];
  }
  return heights;
}

std::vector<double> ParameterMap::parametersFromHeights(const std::vector<double>& heights) const {
  if (heights.size() != lattice_->pointCount()) throw std::invalid_argument("parametersFromHeights: wrong number of heights");
  std::vector<double> parameters(parameterCount(), 0.0);
  if (kind_ != SymmetryKind::Rotational) {
    for (std::size_t p = 0; p < members_.size(); ++p) {
      double sum = 0.0;
      for (std::size_t i : members_[p]) sum += heights[i];
      parameters[p] = sum / static_cast<double>(members_[p].size());
    }
    return parameters;
  }
  const std::size_t k = knotRadii_.size();
  if (k == 0) return parameters;
  if (k == 1) {
    double sum = 0.0;
    for (std::size_t i : lattice_->freeIndices()) sum += heights[i];
    parameters[0] = sum / static_cast<double>(lattice_->freeCount());
    return parameters;
  }
  // Least squares: rows are the hat functions of each free point's radius.
  std::vector<double> normal(k * k, 0.0), rhs(k, 0.0);
  for (std::size_t i : lattice_->freeIndices()) {
    double r = radiusOf(i);
    auto it = std::upper_bound(knotRadii_.begin(), knotRadii_.end(), r);
    std::size_t a = std::clamp<std::size_t>(static_cast<std::size_t>(it - knotRadii_.begin()), 1, k - 1) - 1;
    double t = std::clamp((r - knotRadii_[a]) / (knotRadii_[a + 1] - knotRadii_[a]), 0.0, 1.0);
    double w[2] = {1.0 - t, t};
    std::size_t col[2] = {a, a + 1};
    for (int x = 0; x < 2; ++x) {
      rhs[col[x]] += w[x] * heights[i];
      for (int y = 0; y < 2; ++y) normal[col[x] * k + col[y]] += w[x] * w[y];
    }
  }
  double trace = 0.0;
  for (std::size_t d = 0; d < k; ++d) trace += normal[d * k + d];
  const double lambda = 1e-9 * trace / static_cast<double>(k);
  for (std::size_t d = 1; d + 1 < k; ++d) {
    const std::size_t col[3] = {d - 1, d, d + 1};
    const double w[3] = {1.0, -2.0, 1.0};
    for (int x = 0; x < 3; ++x) {
      for (int y = 0; y < 3; ++y) normal[col[x] * k + col[y]] += lambda * w[x] * w[y];
    }
  }
  return solveDense(std::move(normal), std::move(rhs));
}

std::vector<double> ParameterMap::symmetrize(const std::vector<double>& heights) const {
  return heightsFromParameters(parametersFromHeights(heights));
}

std::vector<double> ParameterMap::symmetrizeWithin(const std::vector<double>& heights, double low, double high) const {
  std::vector<double> parameters = parametersFromHeights(heights);
  for (double& value : parameters) value = std::clamp(value, low, high);
  return heightsFromParameters(parameters);
}

std::string symmetrizedShapeWarning(const ParameterMap& map, double movedMm) {
  char moved[32];
  std::snprintf(moved, sizeof moved, "%.3g", movedMm);
  if (map.kind() == SymmetryKind::Rotational) {
    return "the start shape, taken as the rotational profile of " + std::to_string(map.parameterCount()) +
           " knots the optimizer varies (a least-squares fit, linear between knots), moved by up to " + moved +
           " mm: a curved profile moves where the lattice's radii fall between knots, most at a kink (where it "
           "meets 0 inside the border), and a shape not rotational about the lamp's axis moves too";
  }
  return std::string("the start shape is not ") + symmetryKindName(map.kind()) + "-symmetric; symmetrized (heights moved by up to " +
         moved + " mm)";
}

}  // namespace reflector
