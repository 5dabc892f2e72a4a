#pragma once
// A small fast-method problem for the optimizer tests: the paper's 200 × 100 mm rectangle, a
// 60 mm case, the 2 × 4 start lattice under bilateral symmetry (4 parameters), an isotropic
// lamp at (0, 0, 10) and a mirror; its target is made by simulating known parameters.

#include <string>
#include <vector>

#include "optimize/objective.h"
#include "problem/problem.h"
#include "simulation/optical_set.h"
#include "test_support.h"

namespace reflector::test {

inline Problem smallProblem(const std::string& optimizer = "", int maxNx = 2, int maxNy = 4) {
  std::string text = R"({"name": "small", "border": {"type": "rectangle", "width_mm": 200, "depth_mm": 100},
    "case_height_mm": 60, "grid": {"nx": 2, "ny": 4, "max_nx": )" + std::to_string(maxNx) + R"(, "max_ny": )" +
                     std::to_string(maxNy) + R"(}, "symmetry": "bilateral",
    "lamp": {"position_mm": [0, 0, 10]}, "material": {"type": "mirror", "reflectance": 0.9},
    "start": {"shape": "plane", "height_mm": 30},
    "target": {"shape": {"shape": "plane", "height_mm": 40}, "rays": 1000},
    "target_grid": {"c_count": 16, "gamma_count": 13, "gamma_max_deg": 90},
    "simulation": {"method": "fast", "rays": 4000, "batches": 4})";
  text += R"(, "optimizer": )" + paperUnlessNamed(optimizer);
  text += "}";
  return parseProblem(text, "small.json", ".");
}

// The fast far field of parameters on the problem's start lattice.
inline CGammaMatrix farFieldOfParameters(const Problem& problem, const std::vector<double>& parameters) {
  Lattice lattice = problem.lattice();
  ParameterMap map(lattice, problem.symmetry);
  EvaluatorOptions options;
  options.method = SimulationMethod::Fast;
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), targetGridFromProblem(problem),
                      problem.caseHeightMm, options);
  evaluator.setLattice(lattice);
  return evaluator.evaluateHeights(map.heightsFromParameters(parameters), 0, 1).farField;
}

// The paraboloid several tests design for: focus at (0, 0, 10) mm, focal length 48 mm.
inline ShapeSpec paraboloid48() {
  ShapeSpec paraboloid;
  paraboloid.kind = ShapeKind::Paraboloid;
  paraboloid.focusMm = Vec3(0, 0, 10);
  paraboloid.focalLengthMm = 48;
  return paraboloid;
}

// The paper-B target shape: a cylinder along x, radius 100 mm, its axis 40 mm below the border plane.
inline ShapeSpec paperBTrough() {
  ShapeSpec shape;
  shape.kind = ShapeKind::Trough;
  shape.axis = 'x';
  shape.radiusMm = 100;
  shape.axisHeightMm = -40;
  return shape;
}

// The fast far field of a shape sampled on a lattice of the problem: a target that the problem's
// level of that size can reach exactly (4 × 8: 16 parameters under bilateral symmetry).
inline CGammaMatrix farFieldOfShape(const Problem& problem, const ShapeSpec& shape, LatticeSize size) {
  std::vector<std::string> warnings;
  ReflectorSurface surface = surfaceFromShape(problem, shape, size, warnings);
  EvaluatorOptions options;
  options.method = SimulationMethod::Fast;
  Evaluator evaluator(lampFromProblem(problem), materialFromProblem(problem), targetGridFromProblem(problem),
                      problem.caseHeightMm, options);
  evaluator.setLattice(surface.lattice());
  return evaluator.evaluateHeights(surface.heights(), 0, 1).farField;
}

}  // namespace reflector::test
