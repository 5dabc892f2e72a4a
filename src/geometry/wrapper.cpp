#include "geometry/wrapper.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "geometry/akima.h"

namespace reflector {

SurfaceWrapper::SurfaceWrapper(const Lattice& lattice, const ParameterMap& map, std::vector<double> surfaceHeights)
    : lattice_(&lattice), map_(&map), exposedFlag_(map.parameterCount(), 0) {
  setSurfaceHeights(std::move(surfaceHeights));
}

void SurfaceWrapper::setSurfaceHeights(std::vector<double> heights) {
  if (heights.size() != lattice_->pointCount()) throw std::invalid_argument("SurfaceWrapper: wrong number of heights");
  surface_ = std::move(heights);
  surfaceParameters_ = map_->parametersFromHeights(surface_);
}

std::vector<std::size_t> SurfaceWrapper::freeVertices() const {
  std::vector<std::size_t> vertices(vertexCount());
  for (std::size_t v = 0; v < vertices.size(); ++v) vertices[v] = v;
  return vertices;
}

void SurfaceWrapper::exposeVertices(const std::vector<std::size_t>& vertices) {
  for (std::size_t v : vertices) {
    if (v >= vertexCount()) throw std::out_of_range("exposeVertices: vertex " + std::to_string(v) + " out of range");
  }
  // New vertices start at their current wrapped value (the surface itself before the first
  // exposure).
  std::vector<double> current = wrappedParameters();
  for (std::size_t v : vertices) {
    if (exposedFlag_[v]) continue;
    exposedFlag_[v] = 1;
    exposed_.push_back(v);
    exposedValues_.push_back(current[v]);
  }
}

std::vector<double> SurfaceWrapper::parameters() const { return exposedValues_; }

void SurfaceWrapper::setParameters(const std::vector<double>& values) {
  if (values.size() != exposed_.size()) {
    throw std::invalid_argument("setParameters: " + std::to_string(values.size()) + " values for " + std::to_string(exposed_.size()) +
                                " exposed vertices");
  }
  exposedValues_ = values;
}

// Where a wrapper vertex sits in the interpolation's plane: its member points, or (r, 0).
std::vector<Vec2> SurfaceWrapper::sitesOf(std::size_t vertex) const {
  if (map_->kind() == SymmetryKind::Rotational) return {Vec2(map_->knotRadii()[vertex], 0.0)};
  std::vector<Vec2> sites;
  for (std::size_t i : map_->members()[vertex]) sites.push_back(lattice_->point(i));
  return sites;
}

std::vector<double> SurfaceWrapper::wrappedParameters() const {
  std::vector<double> values = surfaceParameters_;
  if (exposed_.empty()) return values;
  if (exposed_.size() == vertexCount()) {
    // Nothing hidden: nothing to interpolate (the optimizer's common case at a complete level).
    for (std::size_t n = 0; n < exposed_.size(); ++n) values[exposed_[n]] = exposedValues_[n];
    return values;
  }
  std::vector<Vec2> points;
  std::vector<double> data;
  for (std::size_t n = 0; n < exposed_.size(); ++n) {
    for (Vec2 site : sitesOf(exposed_[n])) {
      points.push_back(site);
      data.push_back(exposedValues_[n]);
    }
  }
  ScatteredAkima interpolator(std::move(points), std::move(data));
  // Each hidden vertex takes the mean of the interpolation over its sites (they agree for
  // symmetric data up to the triangulation's choice of diagonals).
  std::vector<Vec2> queries;
  std::vector<std::size_t> owner;
  for (std::size_t v = 0; v < vertexCount(); ++v) {
    if (exposedFlag_[v]) continue;
    for (Vec2 site : sitesOf(v)) {
      queries.push_back(site);
      owner.push_back(v);
    }
  }
  std::vector<double> sampled = interpolator.evaluate(queries);
  std::vector<double> sums(vertexCount(), 0.0), counts(vertexCount(), 0.0);
  for (std::size_t q = 0; q < queries.size(); ++q) {
    sums[owner[q]] += sampled[q];
    counts[owner[q]] += 1.0;
  }
  for (std::size_t v = 0; v < vertexCount(); ++v) {
    if (!exposedFlag_[v] && counts[v] > 0.0) values[v] = sums[v] / counts[v];
  }
  for (std::size_t n = 0; n < exposed_.size(); ++n) values[exposed_[n]] = exposedValues_[n];
  return values;
}

std::vector<double> SurfaceWrapper::wrappedHeights() const { return map_->heightsFromParameters(wrappedParameters()); }

WrapError SurfaceWrapper::wrapErrorHeights(const std::vector<double>& heights) const {
  if (heights.size() != lattice_->pointCount()) throw std::invalid_argument("wrapErrorHeights: wrong number of heights");
  std::vector<double> wrapped = wrappedHeights();
  WrapError error;
  double sum = 0.0;
  for (std::size_t i : lattice_->freeIndices()) {
    double d = std::abs(wrapped[i] - heights[i]);
    sum += d * d;
    error.maxMm = std::max(error.maxMm, d);
  }
  if (lattice_->freeCount() > 0) error.rmsMm = std::sqrt(sum / static_cast<double>(lattice_->freeCount()));
  return error;
}

std::vector<std::size_t> SurfaceWrapper::neighbours(std::size_t vertex) const {
  std::vector<std::size_t> result;
  if (map_->kind() == SymmetryKind::Rotational) {
    if (vertex > 0) result.push_back(vertex - 1);
    if (vertex + 1 < vertexCount()) result.push_back(vertex + 1);
    return result;
  }
  for (std::size_t i : map_->members()[vertex]) {
    for (std::size_t j : lattice_->freeNeighbours(i)) {
      auto p = static_cast<std::size_t>(map_->parameterOfPoint(j));
      if (p != vertex) result.push_back(p);
    }
  }
  std::sort(result.begin(), result.end());
  result.erase(std::unique(result.begin(), result.end()), result.end());
  return result;
}

double SurfaceWrapper::coverageArea(std::size_t candidate) const {
  const double cellArea = lattice_->cellWidth() * lattice_->cellDepth();
  auto distanceToSites = [](Vec2 p, const std::vector<Vec2>& sites) {
    double best = std::numeric_limits<double>::infinity();
    for (Vec2 s : sites) best = std::min(best, glm::length(p - s));
    return best;
  };
  std::vector<Vec2> candidateSites = sitesOf(candidate);
  std::vector<Vec2> exposedSites;
  for (std::size_t v : exposed_) {
    auto sites = sitesOf(v);
    exposedSites.insert(exposedSites.end(), sites.begin(), sites.end());
  }
  double area = 0.0;
  for (std::size_t i : lattice_->freeIndices()) {
    long owner = map_->kind() == SymmetryKind::Rotational ? -1 : map_->parameterOfPoint(i);
    if (owner >= 0 && exposedFlag_[static_cast<std::size_t>(owner)]) continue;
    Vec2 p = map_->kind() == SymmetryKind::Rotational ? Vec2(glm::length(lattice_->point(i) - map_->axis()), 0.0) : lattice_->point(i);
    if (distanceToSites(p, candidateSites) < distanceToSites(p, exposedSites)) area += cellArea;
  }
  return area;
}

}  // namespace reflector
