#include "app/mesh_summary.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <unordered_set>

#include "core/math.h"
#include "geometry/mesh_io.h"

namespace reflector {

namespace {
std::string formatNumber(double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}
}  // namespace

nlohmann::ordered_json meshSummaryJson(const std::string& file, const TriangleMesh& mesh, std::optional<double> caseHeightMm,
                                       std::size_t fileVertexCount) {
  const FileMesh own = fileMesh(mesh, fileVertexCount);
  const MeshTopology topology = own.topology();
  Bounds3 bounds = mesh.bounds();
  nlohmann::ordered_json j;
  j["file"] = file;
  j["vertices"] = own.positions.size();
  j["faces"] = mesh.faceCount();
  j["edges"] = topology.edgeCount;
  j["bounds_mm"] = {{"min", {bounds.min.x, bounds.min.y, bounds.min.z}}, {"max", {bounds.max.x, bounds.max.y, bounds.max.z}}};
  j["area_mm2"] = mesh.area();
  j["projected_area_mm2"] = mesh.projectedArea();

  // Boundary: loops and their length.
  std::unordered_set<unsigned> boundaryVertices;
  double boundaryLength = 0.0;
  for (const auto& loop : topology.boundaryLoops) {
    for (std::size_t k = 0; k < loop.size(); ++k) {
      boundaryVertices.insert(loop[k]);
      boundaryLength += glm::length(own.positions[loop[(k + 1) % loop.size()]] - own.positions[loop[k]]);
    }
  }
  for (const auto& chain : topology.boundaryChains) {
    for (std::size_t k = 0; k < chain.size(); ++k) {
      boundaryVertices.insert(chain[k]);
      if (k + 1 < chain.size()) boundaryLength += glm::length(own.positions[chain[k + 1]] - own.positions[chain[k]]);
    }
  }
  j["boundary"] = {{"loops", topology.boundaryLoops.size()},
                   {"open_chains", topology.boundaryChains.size()},
                   {"edges", topology.boundaryEdgeCount},
                   {"length_mm", boundaryLength}};
  j["manifold"] = topology.manifold();
  j["oriented"] = topology.oriented();
  j["degenerate_faces"] = topology.degenerateFaceCount;
  j["free_vertices"] = own.positions.size() - boundaryVertices.size() - topology.isolatedVertexCount;

  std::size_t down = 0, up = 0;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    double z = mesh.faceNormal(f).z;
    if (z < 0.0) ++down;
    else if (z > 0.0) ++up;
  }
  j["normals"] = {{"down", down}, {"up", up}};

  // Slopes: each face's inclination from the horizontal, acos |n_z| (0° flat, 90° a vertical
  // wall). Spinning and hydroforming a mirror need walls short of vertical; the area share of
  // steep faces says how much of the surface a tool would have to reach at a grazing angle.
  double steepest = 0.0, weighted = 0.0, total = 0.0, over60 = 0.0, over80 = 0.0;
  for (std::size_t f = 0; f < mesh.faceCount(); ++f) {
    const auto [a, b, c] = mesh.triangle(f);
    const Vec3 cross = glm::cross(mesh.position(b) - mesh.position(a), mesh.position(c) - mesh.position(a));
    const double twiceArea = glm::length(cross), area = 0.5 * twiceArea;
    if (!(twiceArea > 0.0)) continue;  // a degenerate face has no normal
    const double slope = degrees(std::acos(std::min(1.0, std::abs(cross.z) / twiceArea)));
    steepest = std::max(steepest, slope);
    weighted += slope * area;
    total += area;
    // (By more than 0.01°: a face designed at a 60° max_slope_deg, written as floats, reads a
    // hair above it.)
    if (slope > 60.01) over60 += area;
    if (slope > 80.01) over80 += area;
  }
  j["slope_deg"] = {{"max", steepest}, {"area_mean", total > 0.0 ? weighted / total : 0.0}};
  j["steep_area_share"] = {{"over_60_deg", total > 0.0 ? over60 / total : 0.0},
                           {"over_80_deg", total > 0.0 ? over80 / total : 0.0}};

  // Constraints 2 and 3 of the paper: the boundary at z = 0, heights in [0, case height].
  std::size_t belowZero = 0, aboveCase = 0, offPlane = 0;
  double worstExcess = 0.0;
  for (std::size_t v = 0; v < own.positions.size(); ++v) {
    double z = own.positions[v].z;
    if (z < 0.0) {
      ++belowZero;
      worstExcess = std::max(worstExcess, -z);
    }
    if (caseHeightMm && z > *caseHeightMm) {
      ++aboveCase;
      worstExcess = std::max(worstExcess, z - *caseHeightMm);
    }
    if (boundaryVertices.count(static_cast<unsigned>(v)) && z != 0.0) ++offPlane;
  }
  nlohmann::ordered_json constraints;
  constraints["below_zero"] = belowZero;
  if (caseHeightMm) {
    constraints["case_height_mm"] = *caseHeightMm;
    constraints["above_case"] = aboveCase;
  }
  constraints["boundary_off_plane"] = offPlane;
  constraints["worst_excess_mm"] = worstExcess;
  j["constraints"] = constraints;
  return j;
}

std::string meshSummaryText(const nlohmann::ordered_json& j) {
  std::ostringstream out;
  auto vec = [](const nlohmann::ordered_json& v) {
    char buffer[100];
    std::snprintf(buffer, sizeof buffer, "(%.6g, %.6g, %.6g)", v[0].get<double>(), v[1].get<double>(), v[2].get<double>());
    return std::string(buffer);
  };
  out << "file:            " << j["file"].get<std::string>() << "\n";
  out << "vertices:        " << j["vertices"].get<std::size_t>() << " (" << j["free_vertices"].get<std::size_t>()
      << " free: not on the boundary)\n";
  out << "faces:           " << j["faces"].get<std::size_t>() << "\n";
  out << "bounds:          " << vec(j["bounds_mm"]["min"]) << " .. " << vec(j["bounds_mm"]["max"]) << " mm\n";
  out << "area:            " << formatNumber(j["area_mm2"].get<double>()) << " mm² (projected "
      << formatNumber(j["projected_area_mm2"].get<double>()) << " mm²)\n";
  out << "boundary:        " << j["boundary"]["loops"].get<std::size_t>() << " loop(s), "
      << j["boundary"]["edges"].get<std::size_t>() << " edges, " << formatNumber(j["boundary"]["length_mm"].get<double>()) << " mm";
  if (const std::size_t chains = j["boundary"]["open_chains"].get<std::size_t>(); chains > 0) {
    out << "; " << chains << " open chain(s) ending at edges of three or more faces";
  }
  out << "\n";
  out << "topology:        " << (j["manifold"].get<bool>() ? "manifold" : "NOT manifold") << ", "
      << (j["oriented"].get<bool>() ? "consistently oriented" : "NOT consistently oriented") << ", "
      << j["degenerate_faces"].get<std::size_t>() << " degenerate faces\n";
  out << "normals:         " << j["normals"]["down"].get<std::size_t>() << " down (towards a lamp below), "
      << j["normals"]["up"].get<std::size_t>() << " up\n";
  char slopes[200];
  std::snprintf(slopes, sizeof slopes, "max %.3g°, area-weighted mean %.3g°; %.3g %% of the area steeper than 60°, %.3g %% than 80°",
                j["slope_deg"]["max"].get<double>(), j["slope_deg"]["area_mean"].get<double>(),
                100.0 * j["steep_area_share"]["over_60_deg"].get<double>(),
                100.0 * j["steep_area_share"]["over_80_deg"].get<double>());
  out << "slopes:          " << slopes << "\n";
  const auto& c = j["constraints"];
  out << "constraints:     " << c["below_zero"].get<std::size_t>() << " vertices below z = 0";
  if (c.contains("above_case")) {
    out << ", " << c["above_case"].get<std::size_t>() << " above the case height " << formatNumber(c["case_height_mm"].get<double>()) << " mm";
  }
  // (The worst excess is the heights' outside [0, case height], so it follows them, not the border.)
  if (c["worst_excess_mm"].get<double>() > 0.0) out << " (worst by " << formatNumber(c["worst_excess_mm"].get<double>()) << " mm)";
  out << ", " << c["boundary_off_plane"].get<std::size_t>() << " boundary vertices off z = 0";
  out << "\n";
  return out.str();
}

}  // namespace reflector
