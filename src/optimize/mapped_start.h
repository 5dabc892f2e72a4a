#pragma once
// A start from the ray mapping (not in the paper): the classic direct design of a rotationally
// symmetric reflector for a point lamp and a prescribed intensity (Elmer's "tailored"
// reflector; Ries and Muschaweck's ray mapping in its rotational case), used to hand the
// lattice search a surface in the right basin where the biconic family has none.
//
// In a meridional plane, with the lamp at the origin, a ray leaving at θ from the nadir hits
// the profile at ρ(θ) and leaves it at a signed angle β from the nadir (β > 0 towards the
// ray's own side of the axis, β < 0 across it). The mirror's tangent bisects the two
// directions, which in polar coordinates is
//
//   d ln ρ / dθ = cot((β(θ) − θ) / 2),          ρ(θ₀) = the lamp's distance to the rim,
//
// integrated from the rim's angle θ₀ up to θ = π (the profile's vertex over the lamp). The
// mapping β(θ) is the one that conserves flux ring by ring: the reflected share of the lamp's
// flux between θ₀ and θ is the share of the target's reflected flux between γ = 0 and γ = |β|
// (or between |β| and the largest γ, reversed), where the target's reflected flux in a γ row is
// its flux less what the bare lamp sends straight into that row (the lamp's light below the
// border's rim). Four mappings — on the ray's side or across the axis, in γ order or reversed —
// and a few rims inside the border (the profile meeting the plane at 50–100 % of the border's
// radius, flat beyond, as reflectors clamped at 0 are) give a handful of profiles; the designer
// evaluates each with its own model and keeps the best when it beats the biconic start.
//
// What the mapping ignores — the lamp's size, light the reflector sends onto itself, light the
// flat rim sends back up, the C ripple of a non-rotational lamp — the lattice search that follows
// takes care of; the mapping only has to put the design on the right branch of focus and at the
// right depth, which the lattice search does not cross (README: Inverse design).

#include <optional>
#include <vector>

#include "geometry/lattice.h"
#include "geometry/symmetry_map.h"
#include "photometry/cgamma_matrix.h"
#include "trace/lamp.h"

namespace reflector {

struct MappedProfile {
  double rimRadiusMm = 0;   // where the profile meets z = 0 (flat beyond, out to the border)
  bool acrossAxis = false;  // the reflected rays cross the axis (β < 0)
  bool reversed = false;    // the rim's rays go to the largest γ, the vertex's to the smallest
  // The profile's points, radius ascending from 0 (the vertex, over the lamp) to the rim (mm).
  std::vector<double> radiusMm, heightMm;
};

// One mapping and rim.
struct MappingChoice {
  double rimRadiusMm = 0;
  bool acrossAxis = false, reversed = false;
};

struct MappedStartOptions {
  double borderRadiusMm = 0;  // the border's largest distance from the lamp's axis
  std::vector<double> rimFractions{1.0, 0.9, 0.8, 0.7, 0.6, 0.5};  // the rims, as fractions of borderRadiusMm
  int steps = 4000;  // integration steps from the rim to the vertex
};

// The profiles of every mapping and rim that integrate to a height field (the radius falling
// monotonically from the rim to the axis, no grazing ray: |β − θ| ≥ 1° throughout). target: the
// intensity wanted (cd; C-averaged here; negative values count as 0); lamp: its C-averaged
// intensity, positionMm its place (the profile's heights are absolute, the lamp above the
// plane z = 0 the rim lies in). Empty when the lamp is not above the plane or the target has
// no reflected flux.
std::vector<MappedProfile> mappedProfiles(const CGammaMatrix& target, const LampSampler& lamp,
                                          const MappedStartOptions& options);

// Maps one target for a lamp and a border, choice after choice: the target's reflected flux per
// γ row is read once, the lamp's cumulative flux above a rim once per rim (the four mappings of
// a rim share it). borderRadiusMm: where the lamp's direct light ends (the border's rim). The
// lamp must outlive the mapper.
class RayMapper {
 public:
  RayMapper(const CGammaMatrix& target, const LampSampler& lamp, double borderRadiusMm, int steps = 4000);
  // The profile of one mapping and rim; nullopt when it is no height field (as above), the lamp
  // is not above the plane or the target has no reflected flux.
  std::optional<MappedProfile> profile(const MappingChoice& choice);

  struct Rows {  // the target's γ rows: edges (rad) and cumulative reflected flux (lm), one more
    std::vector<double> lo, hi, cumulative;
  };

 private:
  const LampSampler& lamp_;
  double borderRadiusMm_, lampHeightMm_;
  std::size_t steps_;
  Rows rows_;
  double shareRimMm_ = -1.0;   // the rim share_ belongs to
  std::vector<double> share_;  // the lamp's share of its flux above the rim, per integration point
};

// One profile (RayMapper for a single choice).
std::optional<MappedProfile> mappedProfile(const CGammaMatrix& target, const LampSampler& lamp,
                                           double borderRadiusMm, const MappingChoice& choice,
                                           int steps = 4000);

// The profile's heights on the lattice's free points (fixed points 0): z(|p − axis|) linear
// between the profile's points, 0 beyond the rim, clamped into [0, caseHeightMm], then reduced
// to map's knots (ParameterMap::symmetrizeWithin).
std::vector<double> mappedHeights(const Lattice& lattice, const ParameterMap& map,
                                  const MappedProfile& profile, double caseHeightMm);

}  // namespace reflector
