#pragma once
// `reflector info profile.csv`: what a spinning or turning shop asks of a rotational profile —
// its extent, depth and steepest segment, whether it falls monotonically from the axis to the
// rim (a spun part comes off its mandrel only then; a profile that rises again outward must be
// turned), and the case it has to fit.

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "geometry/profile_csv.h"

namespace reflector {

// A rise smaller than this (mm) counts as level (the files are written to the nanometre).
inline constexpr double kProfileLevelMm = 1e-6;

nlohmann::ordered_json profileSummaryJson(const std::string& path, const ProfileTable& profile,
                                          std::optional<double> caseHeightMm = std::nullopt);
std::string profileSummaryText(const nlohmann::ordered_json& summary);

}  // namespace reflector
