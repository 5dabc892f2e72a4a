// `reflector info FILE [--json]`: the facts of a photometric file, a mesh or a rotational profile.

#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "app/mesh_summary.h"
#include "app/photometric_summary.h"
#include "app/profile_summary.h"
#include "geometry/profile_csv.h"
#include "geometry/mesh_io.h"
#include "core/error.h"
#include "core/file_io.h"
#include "core/text_scanner.h"
#include "photometry/ies.h"
#include "photometry/photometric_io.h"

namespace reflector {

void addInfoCommand(CLI::App& app) {
  auto* command = app.add_subcommand("info", "Print the facts of a photometric file (.ies, .ldt, .cgamma), a mesh (.obj, .ply, .stl) or a profile (.csv)");
  command->footer(
      "Example:\n  reflector info lamp.ies\n  reflector info luminaire.ldt --json\n\n"
      "Reports format and version, angle counts and ranges, symmetry, lamp lumens and multiplier\n"
      "where the file has them, maximum intensity and its (C, gamma), total flux in lm and the\n"
      "downward / upward split. Conventions: gamma 0 = nadir (-z), C 0 = +x, C 90 = +y.");
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  command->add_option("FILE", *path, "Photometric file or mesh")->required()->check(nonEmptyPath("a file"));
  command->add_flag("--json", *json, "Print JSON instead of text");
  auto caseHeight = std::make_shared<double>(0.0);
  command->add_option("--case-height", *caseHeight, "Meshes and profiles: count vertices (rows) above this height (mm)")->check(finiteRange(0.001, 1e6));
  command->footer(command->get_footer() +
                  "\n\nMeshes (.obj, .ply, .stl): vertex and face counts, bounds, area and projected area, boundary\n"
                  "loops and length, free (non-boundary) vertices, manifold / orientation checks, normals down or up,\n"
                  "slopes (the steepest face, the area-weighted mean, the area shares steeper than 60 and 80 deg), and the\n"
                  "paper's constraints: vertices below z = 0 (or above --case-height), boundary vertices off z = 0.\n"
                  "  reflector info start.obj --case-height 60\n\n"
                  "Profiles (profile.csv of a rotational design): rows, axis, radius and height ranges, the steepest\n"
                  "segment, whether the height falls monotonically from the axis to the rim (a spun part comes off its\n"
                  "mandrel only then), rows below z = 0 (or above --case-height).\n"
                  "  reflector info DIR/profile.csv --case-height 70");
  command->callback([path, json, caseHeight] {
    auto print = [&](const nlohmann::ordered_json& summary, const std::string& text) {
      if (*json) std::cout << summary.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
      else std::cout << text;
    };
    if (isMeshExtension(*path)) {
      std::vector<std::string> warnings;
      std::size_t fileVertices = 0;
      TriangleMesh mesh = readMesh(*path, &warnings, &fileVertices);
      for (const std::string& warning : warnings) std::cerr << "warning: " << warning << "\n";
      auto summary = meshSummaryJson(*path, mesh, *caseHeight > 0.0 ? std::optional<double>(*caseHeight) : std::nullopt,
                                     fileVertices);
      print(summary, meshSummaryText(summary));
      return;
    }
    const std::filesystem::path filePath(*path);
    if (lowerExtension(filePath) == ".csv") {
      const std::string csv = readFile(filePath);
      if (isProfileCsvText(csv)) {
        const ProfileTable profile = parseProfileCsv(csv, *path);
        const auto summary =
            profileSummaryJson(*path, profile, *caseHeight > 0.0 ? std::optional<double>(*caseHeight) : std::nullopt);
        print(summary, profileSummaryText(summary));
        return;
      }
      const std::string what = "info reads photometric files (.ies, .ldt, .cgamma), meshes (.obj, .ply, .stl) and profile "
                               "CSVs ('# reflector profile ...')";
      if (skipByteOrderMark(csv).rfind("# reflector heights", 0) == 0) {
        throw errorInFile(*path, "a heights CSV: " + what + "; try 'reflector simulate PROBLEM --reflector " + *path + "'");
      }
      throw errorAtLine(*path, 1, "neither a heights CSV ('# reflector heights ...') nor a profile CSV ('# reflector "
                                  "profile ...'): " + what);
    }
    if (*caseHeight > 0.0) {
      throw errorAtKey("info", "--case-height", "applies to meshes (.obj, .ply, .stl) and profile CSVs, not to '" + *path + "'");
    }
    // IES files of photometric type A or B are reported as stored: they have no C-γ matrix.
    if (lowerExtension(filePath) == ".json") {
      // Which JSON file it is, for the hint: a design's report or checkpoint, else a problem.
      nlohmann::json content;
      try {
        content = nlohmann::json::parse(readFile(filePath));
      } catch (const nlohmann::json::exception&) {
      }
      const bool object = content.is_object();
      const std::string format = object && content.contains("format") && content["format"].is_string()
                                     ? content["format"].get<std::string>()
                                     : "";
      std::string kind = "a problem file", hint = "try 'reflector mesh' or 'reflector simulate'";
      if (object && content.contains("final_error") && content.contains("initial_error")) {
        kind = "a design's report";
        hint = "its figures are the JSON itself; try 'reflector info' on the design's result.ies or reflector.obj";
      } else if (format.rfind("reflector design checkpoint", 0) == 0) {
        kind = "a design's checkpoint";
        hint = "'reflector design PROBLEM --out DIR --resume' continues from it";
      }
      throw errorInFile(*path, kind + ": info reads photometric files (.ies, .ldt, .cgamma), meshes (.obj, .ply, .stl) and profiles (.csv); " +
                                   hint);
    }
    std::string text = readPhotometricText(filePath);
    if (skipByteOrderMark(text).rfind("# reflector heights", 0) == 0) {  // (a heights CSV named otherwise)
      throw errorInFile(*path, "a heights CSV: info reads photometric files (.ies, .ldt, .cgamma), meshes (.obj, .ply, .stl) and "
                               "profile CSVs; try 'reflector simulate PROBLEM --reflector " + *path + "'");
    }
    if (detectPhotometricFormat(filePath, text) == PhotometricFormat::Ies) {
      IesFile ies = parseIes(text, *path, filePath.parent_path());
      if (ies.photometricType != 1) {
        print(iesTypeABSummaryJson(ies, *path), iesTypeABSummaryText(ies, *path));
        return;
      }
      PhotometricFile file = toPhotometricFile(ies, *path);
      print(photometricSummaryJson(file), photometricSummaryText(file));
      return;
    }
    PhotometricFile file = parsePhotometricText(text, filePath);
    print(photometricSummaryJson(file), photometricSummaryText(file));
  });
}

}  // namespace reflector
