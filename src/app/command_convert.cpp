// `reflector convert IN OUT [--c-step DEG --gamma-step DEG]`: between .cgamma, .ies and .ldt.

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "app/design_run.h"
#include "core/error.h"
#include "core/file_io.h"
#include "photometry/eulumdat.h"
#include "photometry/ies.h"
#include "photometry/photometric_io.h"

namespace reflector {

namespace {
// Angles first, first + step, ... up to last (included; a last partial step ends exactly at last).
std::vector<double> steppedAngles(double first, double last, double step) {
  std::vector<double> angles;
  const long count = static_cast<long>(std::floor((last - first) / step + 1e-9));
  for (long k = 0; k <= count; ++k) angles.push_back(first + step * static_cast<double>(k));
  if (last - angles.back() > 1e-9) angles.push_back(last);
  return angles;
}
}  // namespace

void addConvertCommand(CLI::App& app) {
  auto* command = app.add_subcommand("convert", "Convert a photometric file to another format or grid");
  command->footer(
      "Example:\n  reflector convert lamp.ies lamp.ldt\n  reflector convert lamp.ldt lamp.cgamma --c-step 15 "
      "--gamma-step 5\n\n"
      "Formats by extension: .cgamma (the paper's text format), .ies (written as LM-63-2002), .ldt.\n"
      "--c-step resamples C over [0, 360) (the step must divide 360); --gamma-step resamples gamma over\n"
      "the input's gamma range. Resampling interpolates bilinearly (a cell holding two or more input\n"
      "angles gets their cells' values by overlap, which keeps their flux; one holding fewer is\n"
      "interpolated, which may not: convert says how far the flux moved) and corrects the poles.");
  struct Options {
    std::string input, output;
    double cStep = 0, gammaStep = 0;
  };
  auto options = std::make_shared<Options>();
  command->add_option("IN", options->input, "Input file (.cgamma, .ies, .ldt)")->required()->check(nonEmptyPath("a file (.cgamma, .ies or .ldt)"));
  command->add_option("OUT", options->output, "Output file (.cgamma, .ies, .ldt)")->required()->check(nonEmptyPath("a file (.cgamma, .ies or .ldt)"));
  command->add_option("--c-step", options->cStep, "Resample C every DEG degrees")->check(finiteRange(0.01, 360.0));
  command->add_option("--gamma-step", options->gammaStep, "Resample gamma every DEG degrees")
      ->check(finiteRange(0.01, 180.0));
  command->callback([options] {
    formatForExtension(options->output);  // refuse an unknown output format, or a place it cannot go, before reading
    checkWritable(options->output);
    // (It rewrote the input in place, its comments replaced: design, simulate and mesh refuse an
    // output that is one of their inputs.)
    if (resolvedPath(options->output) == resolvedPath(options->input)) {
      throw errorAtKey("convert", "OUT", "'" + options->output + "' is the input file: it would be overwritten; write elsewhere");
    }
    PhotometricFile file = readPhotometricFile(options->input);
    if (options->cStep > 0 || options->gammaStep > 0) {
      std::vector<double> cAngles = file.matrix.cAngles;
      std::vector<double> gammaAngles = file.matrix.gammaAngles;
      if (options->cStep > 0) {
        double count = 360.0 / options->cStep;
        if (std::abs(count - std::round(count)) > 1e-9) {
          throw errorAtKey("convert", "--c-step", "must divide 360 evenly");
        }
        cAngles = steppedAngles(0.0, 360.0 - options->cStep, options->cStep);
      }
      if (options->gammaStep > 0 && gammaAngles.size() == 1) {
        // (Ignored without a word; helper-72.)
        std::cerr << "note: --gamma-step " << options->gammaStep << ": the input has one gamma angle (" << gammaAngles.front()
                  << " deg): nothing to resample in gamma\n";
      } else if (options->gammaStep > 0) {
        const double first = gammaAngles.front(), last = gammaAngles.back();
        gammaAngles = steppedAngles(first, last, options->gammaStep);
        if (gammaAngles.size() > 1) {
          const double lastStep = gammaAngles.back() - gammaAngles[gammaAngles.size() - 2];
          if (std::abs(lastStep - options->gammaStep) > 1e-9) {
            std::cerr << "warning: --gamma-step " << options->gammaStep << " does not divide the input's gamma range " << first
                      << ".." << last << " deg: the last step is " << lastStep << " deg\n";
          }
        }
      }
      // (0.01° steps made 648 M intensities: 282 s, 13.8 GB of memory and a 4.5 GB file no reader
      // takes back; 1440 × 1441 values, 0.25° × 0.125° over the sphere, keep a .cgamma within the inputs' 64 MiB.)
      constexpr double kMaxCells = 1440.0 * 1441.0;
      const double cells = static_cast<double>(cAngles.size()) * static_cast<double>(gammaAngles.size());
      if (cells > kMaxCells) {
        char count[160];
        std::snprintf(count, sizeof count, "%zu C x %zu gamma angles = %.4g intensities; at most %.4g (e.g. 0.25 deg x 0.125 deg over the sphere)",
                      cAngles.size(), gammaAngles.size(), cells, kMaxCells);
        // (Both steps given: both named; "--c-step 1 --gamma-step 0.01" blamed the C step alone,
        // which at 360 passes; helper-77.)
        const std::string key = options->cStep > 0 && options->gammaStep > 0 ? "--c-step and --gamma-step"
                                : options->cStep > 0                          ? "--c-step"
                                                                              : "--gamma-step";
        throw errorAtKey("convert", key, std::string(key.find(" and ") != std::string::npos ? "make " : "makes ") + count);
      }
      // (A regridded file holds what the file held: its hemisphere, and on a coarser grid its flux.)
      const double fluxBefore = luminousFlux(file.matrix);
      file.matrix = resampleByCells(file.matrix, cAngles, gammaAngles, file.matrix.horizonBounded);
      // Cells holding fewer than two input angles are interpolated, which does not keep the flux
      // exactly (helper-82: --c-step 30 --gamma-step 10 on radiance_examp1.ies, -0.56 %, unsaid).
      const double fluxAfter = luminousFlux(file.matrix);
      if (fluxBefore > 0.0 && std::abs(fluxAfter / fluxBefore - 1.0) > 1e-3) {
        char moved[200];
        std::snprintf(moved, sizeof moved, "%+.2f %% (%.6g -> %.6g %s)", 100.0 * (fluxAfter / fluxBefore - 1.0), fluxBefore,
                      fluxAfter, file.matrix.unit == IntensityUnit::CandelaPerKilolumen ? "lm per klm" : "lm");
        std::cerr << "note: " << options->output << ": resampled, the flux moved by " << moved
                  << ": the cells holding fewer than two input angles are interpolated\n";
      }
    }
    // What the input's reader noticed, and what the output cannot carry.
    // (An EULUMDAT reader's warnings name the file and line already: the path was printed twice.)
    for (const auto& warning : file.warnings)
      std::cerr << "warning: " << (warning.rfind(options->input + ":", 0) == 0 ? warning : options->input + ": " + warning) << "\n";
    for (const auto& [key, value] : file.metadata) {
      if (key == "tilt" && value != "NONE") {
        std::cerr << "warning: " << options->output << ": the input's TILT=" << value
                  << " table is not converted: the output has none (TILT=NONE), its intensities as measured\n";
      }
    }
    // The grid the output holds: an IES file's γ range as type C allows it (formatIes pads it).
    std::size_t gammaWritten = file.matrix.gammaCount(), cWritten = file.matrix.cCount();
    if (formatForExtension(options->output) == PhotometricFormat::Eulumdat) {
      const CGammaMatrix written = eulumdatGrid(file.matrix, options->input);
      gammaWritten = written.gammaCount();
      cWritten = written.cCount();
    }
    if (formatForExtension(options->output) == PhotometricFormat::Ies) {
      const CGammaMatrix written = withLm63VerticalRange(file.matrix);
      gammaWritten = written.gammaCount();
      if (written.gammaAngles != file.matrix.gammaAngles) {
        auto angle = [](double value) {
          char text[32];
          std::snprintf(text, sizeof text, "%.10g", value);  // (89.9999999 is not 90)
          return std::string(text);
        };
        std::cerr << "warning: " << options->output << ": the input's vertical angles run " << angle(file.matrix.gammaAngles.front())
                  << ".." << angle(file.matrix.gammaAngles.back())
                  << " deg, where LM-63 type C allows 0-90, 90-180 or 0-180: written over " << angle(written.gammaAngles.front())
                  << ".." << angle(written.gammaAngles.back()) << " deg, its flux kept\n";
      }
    }
    // An IES or EULUMDAT file whose γ angles end at 90° holds one hemisphere: the light of the
    // input's end cell past the horizon (the tool's own 0–90° grid, a .cgamma file without a
    // "# hemisphere:" line) is not in it — 44 % of a coarse .cgamma's flux was dropped unsaid.
    if (const std::optional<std::string> flux = fluxKeptPastHorizon(file.matrix, formatForExtension(options->output))) {
      std::cerr << "warning: " << options->input
                << ": its gamma cells reach past 90 deg, where an IES or EULUMDAT file ending there holds one hemisphere: "
                << options->output << " reads back " << *flux << ", the light past the horizon dropped\n";
    }
    std::vector<std::string> written;  // (IES text transliterated, EULUMDAT fields cut or given '?')
    writePhotometricFile(options->output, file, &written);
    for (const std::string& warning : written) std::cerr << "warning: " << options->output << ": " << warning << "\n";
    std::cout << "wrote " << options->output << " (" << cWritten << " C x " << gammaWritten << " gamma)\n";
  });
}

}  // namespace reflector
