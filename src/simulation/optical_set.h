#pragma once
// From a problem file to light simulation: the lamp, the material, the output grid, the
// reflector surfaces its shapes describe, and the target distribution. The `simulate` command
// uses it now; the optimizer evaluates its candidates through the same functions.

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/reflector_surface.h"
#include "problem/problem.h"
#include "trace/fast_method.h"
#include "trace/lamp.h"
#include "trace/light_tracer.h"
#include "trace/material.h"
#include "trace/scene.h"

namespace reflector {

// The lamp at lamp.position_mm. A measured distribution (.cgamma/.ies/.ldt, candela) is scaled
// so its total flux is lamp.flux_lm; an isotropic lamp emits flux_lm. Throws InputError naming
// the distribution file when it cannot be read or is no candela distribution.
Lamp lampFromProblem(const Problem& problem);

Material materialFromProblem(const Problem& problem);

// target_grid: c_count C angles evenly over [0°, 360°), gamma_count γ angles evenly over
// [0°, gamma_max_deg]; values 0.
CGammaMatrix targetGridFromProblem(const Problem& problem);

// The problem's simulation block as tracer options on grid (threads: 0 = all cores).
TraceOptions traceOptionsFromProblem(const Problem& problem, const CGammaMatrix& grid, int threads = 0);

// A warning when the lamp is not under the reflector: a ray straight up from the lamp's centre
// meets no triangle of mesh (its light above then escapes upward, where a luminaire's reflector
// sends none, and the fast method's hypotheses — a lamp under a height field — do not hold);
// nothing otherwise; also when an extended lamp's sphere reaches through the reflector (a
// surface nearer its centre than its radius, in any of 256 directions). what names the
// reflector ("the start shape", a file).
std::optional<std::string> lampAboveReflectorWarning(const TriangleMeshView& mesh, const Lamp& lamp, const std::string& what);

// The luminaire a problem describes, as photometric header facts (PhotometricFile::metadata) for
// the files `design` and `simulate` write: the border's bounding box as the luminous opening and
// the luminaire's length (x, along C0–C180) and width (y), a circle as its diameter (IES: width =
// length = −diameter; EULUMDAT: width 0); the luminaire as high as the case, its opening flat
// (luminous heights 0); EULUMDAT's date/user today (UTC) and who computed it. (Written as zeros
// before: a point-size luminaire to DIALux or Relux, no luminance, no UGR.)
std::vector<std::pair<std::string, std::string>> luminaireMetadata(const Problem& problem);
// The same for a far field the fast method computed: its measurement report / [TEST] says so
// (a lab comparing a built fast design with result.ies met the fast model's simplifications as
// a 36 % miss of its peak, with nothing in the file to say the candela were not traced).
std::vector<std::pair<std::string, std::string>> luminaireMetadata(const Problem& problem, bool fastMethod);
inline constexpr const char* kFastMethodReport = "computed by reflector's fast method (one bounce, no shadows), not traced";

// The problem's fast-method options: FastOptions' defaults but for bounces
// (simulation.fast_bounces).
FastOptions fastOptionsFromProblem(const Problem& problem);

// Whether every surface an optimizer searches for the problem, with this lamp, is symmetric
// under rotations about the lamp's vertical (FastOptions::rotationalSymmetry may be set):
// roundAboutLamp (problem.h), and a lamp that is isotropic or has the same intensity in every
// C plane (to 1e-9 of its peak).
bool rotationallySymmetric(const Problem& problem, const Lamp& lamp);

// The lattice resolution a shape is built at when none is asked for: the start at grid.nx ×
// grid.ny (where the optimizer starts), a target shape at max_nx × max_ny (the finest surface
// the optimizer can reach, so the target is reachable).
struct LatticeSize {
  int nx, ny;
};
LatticeSize startLatticeSize(const Problem& problem);
LatticeSize targetLatticeSize(const Problem& problem);

// The shape sampled on an nx × ny lattice of the problem's border, clamped into the case;
// clamping warnings are appended to warnings.
ReflectorSurface surfaceFromShape(const Problem& problem, const ShapeSpec& shape, LatticeSize size,
                                  std::vector<std::string>& warnings);

// A target shape (surfaceFromShape at targetLatticeSize) with faces steeper than the problem's
// max_slope_deg, which binds the start and every design but not the target: no design can
// reproduce it exactly (mesh and simulate built such a target without a word). nullopt
// without a limit or when the target keeps it (to 1e-4°).
std::optional<std::string> targetSteeperWarning(const Problem& problem, const ReflectorSurface& target);

// With grid.tessellation mirrored, the lattices from size up to the finest (doubling) whose
// region is not symmetric about the symmetry's axes, so their cells keep the paper's split
// (Tessellation::mirrored), named in one warning; nullopt when every one is mirrored or the
// problem asks for the paper's split.
std::optional<std::string> cellSplitWarning(const Problem& problem, LatticeSize size);

// Flat arrays of a mesh for the tracer.
TriangleMeshView meshView(const TriangleMesh& mesh);

// The reflectance the fast method (perfect specular) uses: the mirror's reflectance, or the
// Phong specular weight (the diffuse part is outside the fast method's hypotheses).
double fastReflectance(const Material& material);

// The target distribution on grid: a distribution file resampled onto grid (poles corrected),
// or the far field of the target shape (at targetLatticeSize) with the problem's lamp and
// material, simulated by `method`: traced with the target's own rays and seed and the
// problem's max_bounces, or with the fast method — so a fast-method design is compared with a
// target its own simulation can reach (the paper's FnD experiments), a traced design with a
// traced target. Throws InputError when the problem's target is a file that cannot be read.
// warnings, when given, receives what sampling a target shape noticed (a heights CSV on other
// bounds than the border's, mesh points it does not cover). stopRequested, when given, is the
// trace's (TraceOptions::stopRequested: true ends it with Interrupted).
CGammaMatrix targetDistribution(const Problem& problem, const CGammaMatrix& grid, int threads = 0,
                                SimulationMethod method = SimulationMethod::Trace,
                                std::vector<std::string>* warnings = nullptr,
                                const std::function<bool()>& stopRequested = {});

// What targetDistribution's warnings receive about the problem's target shape (sampling it at
// targetLatticeSize, and a target steeper than max_slope_deg), without simulating it: for a
// caller that has its far field already. None for a target file.
std::vector<std::string> targetShapeWarnings(const Problem& problem);

// What a target file resampled onto target_grid (onGrid, from the file's own matrix) says about
// the problem, each naming the file: more than kTargetFluxOutsideShare of its flux outside the
// grid's γ range (an uplight's target on a 0–90° grid: cut away unseen), and a target sending
// more than (1 + kTargetFluxOverLamp) × the lamp's flux (no reflector reaches it). Candela only.
constexpr double kTargetFluxOutsideShare = 0.05, kTargetFluxOverLamp = 0.02;
std::vector<std::string> targetFileWarnings(const Problem& problem, const CGammaMatrix& file, const CGammaMatrix& onGrid);

// The wrap error as a far-field difference (the paper's Table 3, measured with its fast method):
// Error_2 of the wrapped surface's far field against the unwrapped surface's on grid, and its
// relative form. Both height vectors are over the same lattice (pointCount() values, mm).
struct FarFieldWrapError {
  double error2 = 0;    // cd·sr^½
  double relative = 0;  // error2 / ‖unwrapped far field‖
};
FarFieldWrapError farFieldWrapError(const Problem& problem, const Lattice& lattice,
                                    const std::vector<double>& unwrappedHeights,
                                    const std::vector<double>& wrappedHeights, const CGammaMatrix& grid);

}  // namespace reflector
