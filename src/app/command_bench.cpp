// `reflector bench [--json] [--rays N] [--calibrate]`: how fast the forward problem runs.
//
// On meshes it builds itself — a 64 × 64 lattice paraboloid with the lamp at its focus and
// the paper-style start reflector (a 200 × 100 mm rectangle, flat at 30 mm, lamp at
// (0, 0, 10)) — it measures bare Embree rtcIntersect1 on the tracer's own rays, the full light
// tracer (paths/s, ray casts/s) on 1 thread and on all threads, the tracer's share of raw
// Embree and its thread scaling, and fast-method evaluations per second on a 16 × 16
// lattice closing at z = 0 on its border (also with the direct light by occlusion rays), and the
// slope limit's cost on the 64 × 64 circle. --calibrate prints the paper's table instead: the
// standard deviation of Error_2 over independent seeds against the ray count, next to the
// mean of Error_2's bar.

#include <CLI/CLI.hpp>
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <vector>

#include "app/cli.h"
#include "app/cli_validators.h"
#include "core/rng.h"
#include "geometry/reflector_surface.h"
#include "geometry/slope_limit.h"
#include "problem/problem.h"
#include "trace/fast_method.h"
#include "trace/light_tracer.h"
#include "trace/raw_throughput.h"

namespace reflector {

namespace {

// n × n lattice over [xMin, xMax] × [yMin, yMax] at height(x, y), fronts facing down.
template <class Height>
TriangleMeshView lattice(int n, double xMin, double xMax, double yMin, double yMax, Height height) {
  TriangleMeshView mesh;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      double x = xMin + (xMax - xMin) * i / (n - 1), y = yMin + (yMax - yMin) * j / (n - 1);
      mesh.positions.insert(mesh.positions.end(),
                            {static_cast<float>(x), static_cast<float>(y), static_cast<float>(height(x, y))});
    }
  auto index = [n](int i, int j) { return static_cast<unsigned>(j * n + i); };
  for (int j = 0; j + 1 < n; ++j)
    for (int i = 0; i + 1 < n; ++i) {
      mesh.indices.insert(mesh.indices.end(), {index(i, j), index(i, j + 1), index(i + 1, j + 1)});
      mesh.indices.insert(mesh.indices.end(), {index(i, j), index(i + 1, j + 1), index(i + 1, j)});
    }
  return mesh;
}

TriangleMeshView paraboloid() {  // focus at the origin
  return lattice(64, -100.0, 100.0, -100.0, 100.0, [](double x, double y) { return 50.0 - (x * x + y * y) / 200.0; });
}
TriangleMeshView startReflector(int n) {
  return lattice(n, -100.0, 100.0, -50.0, 50.0, [](double, double) { return 30.0; });
}

struct TracerFigures {
  double pathsPerSecond = 0, castsPerSecond = 0, rawPerSecond = 0;
  std::uint64_t raysCast = 0;
  double shortestSeconds = 0;  // the shorter of the best tracer and raw Embree timings
};

// The tracer and raw Embree on the same rays: castRays() gives every ray the trace casts, in
// its order, and raw rtcIntersect1 is timed on exactly those in that order, on the same
// threads (in chunks of LightTracer::chunkRays rays, where the trace's chunks hold as many
// paths). The two
// are measured alternately `repeats` times after a warm-up and the best time of each kept,
// so that load from other processes on a shared machine penalizes both alike.
constexpr double kShortestTrustedSeconds = 0.01;

TracerFigures measureTracer(const Scene& scene, const LampSampler& sampler, std::uint64_t rays, int threads,
                            int repeats) {
  Material mirror;
  mirror.reflectance = 0.9;
  LightTracer tracer(scene, sampler, mirror);
  TraceOptions options;
  options.rays = rays;
  options.threads = threads;
  const std::vector<LightTracer::CastRay> cast = tracer.castRays(options, static_cast<std::size_t>(-1));
  tracer.trace(options);               // warm-up
  measureRawIntersect(scene, cast, threads);  // warm-up
  double bestTrace = 0, bestRaw = 0;
  TracerFigures figures;
  for (int repeat = 0; repeat < repeats; ++repeat) {
    TraceResult result = tracer.trace(options);
    if (result.raysCast != cast.size()) throw std::runtime_error("bench: the tracer cast other rays than castRays()");
    figures.raysCast = result.raysCast;
    if (repeat == 0 || result.wallSeconds < bestTrace) bestTrace = result.wallSeconds;
    RawThroughput raw = measureRawIntersect(scene, cast, threads);
    if (repeat == 0 || raw.seconds < bestRaw) bestRaw = raw.seconds;
  }
  figures.pathsPerSecond = static_cast<double>(rays) / bestTrace;
  figures.castsPerSecond = static_cast<double>(figures.raysCast) / bestTrace;
  figures.rawPerSecond = static_cast<double>(figures.raysCast) / bestRaw;
  figures.shortestSeconds = std::min(bestTrace, bestRaw);
  return figures;
}

// limitSlopes (the problem's max_slope_deg) at 60° on the 64 × 64 circle's lattice (radius 80 mm,
// 96 border segments, as assets/problems/circle.json): milliseconds per call, the best of
// `repeats` means over `seconds`, on a cone of 16.7° (nothing to lower: the check alone) and on
// heights drawn uniformly in [0, 70] mm (a hedgehog, almost every face steep).
struct SlopeLimitFigures {
  double withinMs = 0, hedgehogMs = 0;
};
SlopeLimitFigures measureSlopeLimit(double seconds, int repeats) {
  const Problem problem = parseProblem(
      R"({"name": "bench-circle", "border": {"type": "circle", "radius_mm": 80, "segments": 96}, "case_height_mm": 70,
          "grid": {"nx": 64, "ny": 64}, "lamp": {"position_mm": [0, 0, 15]}, "start": {"shape": "plane", "height_mm": 0},
          "target": {"shape": {"shape": "paraboloid", "focus_mm": [0, 0, 15], "focal_length_mm": 25}}})",
      "bench", ".");
  const ReflectorSurface surface(problem.lattice(64, 64));
  const Lattice& lattice = surface.lattice();
  std::vector<double> cone(lattice.pointCount(), 0.0), hedgehog(lattice.pointCount(), 0.0);
  Rng random(1, 0);
  for (std::size_t i = 0; i < lattice.pointCount(); ++i) {
    if (!lattice.isFree(i)) continue;
    const Vec2 p = lattice.point(i);
    cone[i] = 0.3 * std::max(0.0, 80.0 - std::hypot(p.x, p.y));
    hedgehog[i] = 70.0 * random.uniform();
  }
  double checksum = 0;
  auto time = [&](const std::vector<double>& heights) {
    double best = 0;
    for (int repeat = 0; repeat < std::max(1, repeats); ++repeat) {
      std::size_t calls = 0;
      const auto start = std::chrono::steady_clock::now();
      double elapsed = 0;
      while (elapsed < seconds / (2.0 * std::max(1, repeats))) {
        checksum += limitSlopes(surface, heights, 60.0)[lattice.pointCount() / 2];
        ++calls;
        elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      }
      const double ms = 1e3 * elapsed / static_cast<double>(calls);
      if (repeat == 0 || ms < best) best = ms;
    }
    return best;
  };
  SlopeLimitFigures figures;
  figures.withinMs = time(cone);
  figures.hedgehogMs = time(hedgehog);
  if (!std::isfinite(checksum)) throw std::runtime_error("bench: the slope limit returned a non-finite height");
  return figures;
}

// everyVertex: every interior vertex moves at every evaluation (no triangle is replayed from
// the fast method's per-triangle cache), as in a conic start; else one, as in a scan.
double measureFastEvaluations(double seconds, const FastOptions& fastOptions, bool everyVertex = false,
                              double lampRadiusMm = 0.0, bool dish = false) {
  // The optimizer's kind of surface: the border at z = 0, the inside at 30 mm (a height field,
  // so the direct light's visibility is exact unless fastOptions turns that off); or (dish) the
  // 64 × 64 paraboloid about a lamp at its focus.
  const std::size_t n = dish ? 64 : 16;
  TriangleMeshView mesh = dish ? paraboloid() : lattice(16, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    return std::abs(x) > 99.9 || std::abs(y) > 49.9 ? 0.0 : 30.0;
  });
  Lamp lamp;
  lamp.positionMm = {0, 0, dish ? 0.0 : 10.0};
  lamp.radiusMm = lampRadiusMm;
  FastSimulator simulator(mesh, lamp, 0.9, makeGridMatrix(36, 37), fastOptions);
  const std::vector<float> original = mesh.positions;
  std::vector<float> positions = mesh.positions;
  std::size_t evaluations = 0;
  double checksum = 0.0;
  auto start = std::chrono::steady_clock::now();
  double elapsed = 0.0;
  while (elapsed < seconds) {
    // Move one interior vertex, as the optimizer does, then evaluate.
    if (everyVertex) {
      for (std::size_t row = 1; row + 1 < n; ++row) {
        for (std::size_t column = 1; column + 1 < n; ++column) {
          const std::size_t z = 3 * (row * n + column) + 2;
          positions[z] = original[z] + static_cast<float>((evaluations + row + column) % 5);
        }
      }
    } else {
      const std::size_t interior = n - 2;
      const std::size_t vertex = (1 + (evaluations / interior) % interior) * n + 1 + evaluations % interior;
      positions[3 * vertex + 2] = original[3 * vertex + 2] + static_cast<float>(evaluations % 5);
    }
    simulator.updatePositions(positions);
    checksum += simulator.evaluate().reflectedFlux;
    ++evaluations;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  }
  if (!(checksum > 0.0)) throw std::runtime_error("bench: the fast method reflected nothing");
  return static_cast<double>(evaluations) / elapsed;
}

// The fast method on `threads` threads as the designer runs it: one arena of that many threads
// for the whole measurement, the simulator spreading its triangle blocks over the caller's arena
// (FastOptions::threads 0). (Asked for threads = N itself, the simulator builds an arena of N at
// every evaluation: 6 400 evaluations/s on two threads where one thread does 33 000.)
double measureFastEvaluationsOn(int threads, double seconds, FastOptions fastOptions, bool everyVertex = false) {
  if (threads <= 1) {
    fastOptions.threads = 1;
    return measureFastEvaluations(seconds, fastOptions, everyVertex);
  }
  fastOptions.threads = 0;
  double figure = 0.0;
  runInThreadArena(threads, [&] { figure = measureFastEvaluations(seconds, fastOptions, everyVertex); });
  return figure;
}

void runCalibration(bool json) {
  // The start reflector against a fixed target (the fast method's view of a gently domed
  // reflector), so Error_2 is of a typical optimizer size; 64 seeds per ray count (the spread
  // to ±9 %; 8 gave it to ±25 %).
  TriangleMeshView start = startReflector(17);
  TriangleMeshView dome = lattice(17, -100.0, 100.0, -50.0, 50.0, [](double x, double y) {
    return 30.0 + 15.0 * (1.0 - (x / 100.0) * (x / 100.0)) * (1.0 - (y / 50.0) * (y / 50.0));
  });
  Lamp lamp;
  lamp.positionMm = {0, 0, 10};
  CGammaMatrix target = fastFarField(dome, lamp, 0.9, makeGridMatrix(36, 37)).farField;
  Scene scene(start, SceneOptions{.dynamic = false});
  LampSampler sampler(lamp);
  Material mirror;
  mirror.reflectance = 0.9;
  LightTracer tracer(scene, sampler, mirror);
  nlohmann::json rows = nlohmann::json::array();
  if (!json) std::printf("%10s %14s %14s %14s %12s\n", "rays", "mean Error_2", "std (seeds)", "mean bar", "relative std");
  for (std::uint64_t rays : {10000ull, 30000ull, 100000ull, 300000ull, 1000000ull}) {
    constexpr int seeds = 64;
    double sum = 0, barSum = 0, relativeSum = 0;
    std::vector<double> errors;
    for (int seed = 1; seed <= seeds; ++seed) {
      TraceOptions options;
      options.rays = rays;
      options.seed = static_cast<std::uint64_t>(seed);
      Error2WithBar e = error2Estimate(tracer.trace(options), target);
      sum += e.error2;
      errors.push_back(e.error2);
      barSum += e.error2Bar;
      relativeSum += e.relative;
    }
    double mean = sum / seeds;
    double squares = 0.0;
    for (double e : errors) squares += (e - mean) * (e - mean);
    double deviation = std::sqrt(squares / (seeds - 1));
    if (json) {
      rows.push_back({{"rays", rays}, {"mean_error2", mean}, {"std_error2", deviation}, {"batch_bar", barSum / seeds},
                      {"mean_relative", relativeSum / seeds}});
    } else {
      std::printf("%10llu %14.4f %14.4f %14.4f %12.5f\n", static_cast<unsigned long long>(rays), mean, deviation,
                  barSum / seeds, deviation / mean * relativeSum / seeds);
    }
  }
  if (json) std::cout << nlohmann::json{{"calibration", rows}}.dump(2) << "\n";
}

}  // namespace

void addBenchCommand(CLI::App& app) {
  auto* command = app.add_subcommand("bench", "Measure the light tracer, raw Embree and the fast method");
  command->footer(
      "Example:\n  reflector bench\n  reflector bench --json --rays 2000000\n  reflector bench --threads 4\n"
      "  reflector bench --calibrate\n\n"
      "Figures: raw Embree rtcIntersect1 rays/s on exactly the rays the tracer casts, tracer paths/s and ray\n"
      "casts/s on 1 and on --threads threads (all cores by default; best of --repeats alternating runs; --rays at most 10^7, as the cast rays\n"
      "are stored), the tracer's casts/s as a share of raw Embree, thread scaling, fast evaluations/s on a\n"
      "16x16 lattice and on the 64x64 dish (fast_bounces 4), and the slope limit's cost per call at 60\n"
      "degrees on the 64x64 circle's lattice. --calibrate prints the standard deviation of Error_2 against\n"
      "the ray count.");
  struct Options {
    bool json = false, calibrate = false;
    std::uint64_t rays = 1000000;
    int repeats = 3;
    int threads = 0;
  };
  auto options = std::make_shared<Options>();
  command->add_flag("--json", options->json, "Print the figures as JSON");
  command->add_flag("--calibrate", options->calibrate, "Print the Error_2 standard deviation table instead");
  command->add_option("--rays", options->rays, "Paths per tracer measurement (default 1000000)")
      ->transform(wholeNumber(10000, 10000000));
  command->add_option("--repeats", options->repeats, "Alternating tracer / raw measurements, best kept (default 3)")
      ->transform(wholeNumber(1, 100));
  command->add_option("--threads", options->threads, "Threads of the many-thread figures (default: all cores)")
      ->transform(wholeNumber(0, 1024));
  command->callback([command, options] {
    if (options->calibrate) {
      // Its table has its own ray counts, seeds and threads: an option that would not act is
      // refused, not ignored (they were ignored unsaid).
      for (const char* option : {"--rays", "--repeats", "--threads"}) {
        if (command->count(option) > 0) {
          throw errorAtKey("bench", option, "does not act with --calibrate (its table has its own ray counts, 10 000 to 1 000 000, and seeds)");
        }
      }
      runCalibration(options->json);
      return;
    }
    // The many-thread figures' threads (the keys keep the name "all threads").
    const int allThreads = options->threads > 0 ? options->threads : defaultThreadCount();
    Lamp focusLamp;  // at the paraboloid's focus, the origin
    Lamp startLamp;
    startLamp.positionMm = {0, 0, 10};
    nlohmann::json report;
    report["threads_all"] = allThreads;
    report["rays"] = options->rays;
    report["repeats"] = options->repeats;
    struct Case {
      const char* name;
      TriangleMeshView mesh;
      Lamp lamp;
    };
    double shortest = std::numeric_limits<double>::infinity();
    for (const Case& c : {Case{"paraboloid_64x64", paraboloid(), focusLamp}, Case{"start_reflector", startReflector(17), startLamp}}) {
      Scene scene(c.mesh, SceneOptions{.dynamic = false});
      LampSampler sampler(c.lamp);
      TracerFigures one = measureTracer(scene, sampler, options->rays, 1, options->repeats);
      TracerFigures all = measureTracer(scene, sampler, options->rays, allThreads, options->repeats);
      shortest = std::min({shortest, one.shortestSeconds, all.shortestSeconds});
      report[c.name] = {
          {"triangles", c.mesh.triangleCount()},
          {"rays_cast", one.raysCast},
          {"raw_rays_per_s_1_thread", one.rawPerSecond},
          {"raw_rays_per_s_all_threads", all.rawPerSecond},
          {"tracer_paths_per_s_1_thread", one.pathsPerSecond},
          {"tracer_casts_per_s_1_thread", one.castsPerSecond},
          {"tracer_paths_per_s_all_threads", all.pathsPerSecond},
          {"tracer_casts_per_s_all_threads", all.castsPerSecond},
          {"tracer_share_of_raw_1_thread", one.castsPerSecond / one.rawPerSecond},
          {"tracer_share_of_raw_all_threads", all.castsPerSecond / all.rawPerSecond},
          {"tracer_scaling", all.pathsPerSecond / one.pathsPerSecond},
          {"raw_scaling", all.rawPerSecond / one.rawPerSecond},
      };
    }
    report["fast_evaluations_per_s_16x16_1_thread"] = measureFastEvaluations(1.0, FastOptions{.threads = 1});
    report["fast_evaluations_per_s_16x16"] = measureFastEvaluationsOn(allThreads, 1.0, FastOptions{});
    report["fast_evaluations_per_s_16x16_every_vertex_1_thread"] =
        measureFastEvaluations(1.0, FastOptions{.threads = 1}, true);
    // The adaptive split trades accuracy for speed; its accuracy is not what the tests check.
    report["fast_evaluations_per_s_16x16_adaptive_1_cell"] = measureFastEvaluationsOn(allThreads, 1.0, FastOptions{.footprintCells = 1.0});
    report["fast_evaluations_per_s_16x16_occlusion_rays_1_thread"] =
        measureFastEvaluations(1.0, FastOptions{.exactVisibility = false, .threads = 1});
    report["fast_evaluations_per_s_16x16_bounces_4_1_thread"] =
        measureFastEvaluations(1.0, FastOptions{.bounces = 4, .threads = 1});
    // A 5 mm spherical lamp: wider footprints, and the split follows their blur.
    report["fast_evaluations_per_s_16x16_every_vertex_5mm_lamp_1_thread"] =
        measureFastEvaluations(1.0, FastOptions{.threads = 1}, true, 5.0);
    // With bounces as well: the split stays the geometric one; rays at a coarser split's points stand for the samples'.
    report["fast_evaluations_per_s_16x16_bounces_4_5mm_lamp_1_thread"] =
        measureFastEvaluations(1.0, FastOptions{.bounces = 4, .threads = 1}, false, 5.0);
    // The designer's finest lattice: the 64 × 64 dish, one vertex moved per evaluation.
    report["fast_evaluations_per_s_64x64_dish_bounces_4_5mm_lamp_1_thread"] =
        measureFastEvaluations(2.0, FastOptions{.bounces = 4, .threads = 1}, false, 5.0, true);
    const SlopeLimitFigures slopes = measureSlopeLimit(1.0, options->repeats);
    report["slope_limit_ms_64x64_circle_60_deg_within"] = slopes.withinMs;
    report["slope_limit_ms_64x64_circle_60_deg_hedgehog"] = slopes.hedgehogMs;
    // A timing of a few milliseconds on a shared machine is noise (--rays 10000: the tracer at 176 %
    // of raw Embree, raw Embree scaling 0.25 x on 2 threads, without a word).
    nlohmann::json notes = nlohmann::json::array();
    if (shortest < kShortestTrustedSeconds) {
      char text[320];
      std::snprintf(text, sizeof text,
                    "the shortest tracer or raw Embree timing lasted %.2g ms: under %g ms a timing is noise (shares of raw "
                    "Embree above 100 %%, scaling below 1); --rays 1000000 (the default) or more measures them",
                    1e3 * shortest, 1e3 * kShortestTrustedSeconds);
      notes.push_back(text);
    }
    report["notes"] = notes;
    if (options->json) {
      std::cout << report.dump(2) << "\n";
      return;
    }
    for (const auto& note : notes) std::cerr << "note: " << note.get<std::string>() << "\n";
    std::printf("reflector bench: %llu paths per measurement, best of %d, 1 and %d threads (%d cores)\n",
                static_cast<unsigned long long>(options->rays), options->repeats, allThreads, defaultThreadCount());
    for (const char* name : {"paraboloid_64x64", "start_reflector"}) {
      const auto& r = report[name];
      std::printf("\n%s (%d triangles, %llu ray casts; raw Embree is timed on the same rays)\n", name,
                  r["triangles"].get<int>(), static_cast<unsigned long long>(r["rays_cast"].get<std::uint64_t>()));
      std::printf("  raw Embree rtcIntersect1   %12.0f rays/s (1 thread)  %12.0f rays/s (%d threads)\n",
                  r["raw_rays_per_s_1_thread"].get<double>(), r["raw_rays_per_s_all_threads"].get<double>(), allThreads);
      std::printf("  tracer paths               %12.0f /s     (1 thread)  %12.0f /s     (%d threads)\n",
                  r["tracer_paths_per_s_1_thread"].get<double>(), r["tracer_paths_per_s_all_threads"].get<double>(),
                  allThreads);
      std::printf("  tracer ray casts           %12.0f /s     (1 thread)  %12.0f /s     (%d threads)\n",
                  r["tracer_casts_per_s_1_thread"].get<double>(), r["tracer_casts_per_s_all_threads"].get<double>(),
                  allThreads);
      std::printf("  tracer / raw Embree        %11.0f %%      (1 thread)  %11.0f %%      (%d threads)  [target >= 70 %%]\n",
                  100.0 * r["tracer_share_of_raw_1_thread"].get<double>(),
                  100.0 * r["tracer_share_of_raw_all_threads"].get<double>(), allThreads);
      std::printf("  thread scaling             %12.2f x tracer, %.2f x raw Embree, on %d threads\n",
                  r["tracer_scaling"].get<double>(), r["raw_scaling"].get<double>(), allThreads);
    }
    std::printf("\nfast method, 16x16 lattice: %.0f evaluations/s (1 thread), %.0f (%d threads) [target >= 10000] "
                "(3 x 3 sub-triangles)\n",
                report["fast_evaluations_per_s_16x16_1_thread"].get<double>(),
                report["fast_evaluations_per_s_16x16"].get<double>(), allThreads);
    std::printf("                             %.0f evaluations/s (1 thread, every interior vertex moved at every "
                "evaluation: no triangle replayed)\n",
                report["fast_evaluations_per_s_16x16_every_vertex_1_thread"].get<double>());
    std::printf("                             %.0f evaluations/s (%d threads, one vertex moved, adaptive split: footprints "
                "<= 1 cell; less accurate)\n",
                report["fast_evaluations_per_s_16x16_adaptive_1_cell"].get<double>(), allThreads);
    std::printf("                             %.0f evaluations/s (1 thread, the direct light by occlusion rays instead of "
                "the exact height-field horizon)\n",
                report["fast_evaluations_per_s_16x16_occlusion_rays_1_thread"].get<double>());
    std::printf("                             %.0f evaluations/s (1 thread, simulation.fast_bounces 4: the reflected "
                "light traced against the reflector, no replay)\n",
                report["fast_evaluations_per_s_16x16_bounces_4_1_thread"].get<double>());
    std::printf("                             %.0f evaluations/s (1 thread, every interior vertex moved, a 5 mm "
                "spherical lamp: footprints widened by its image, the split following that blur)\n",
                report["fast_evaluations_per_s_16x16_every_vertex_5mm_lamp_1_thread"].get<double>());
    std::printf("                             %.0f evaluations/s (1 thread, simulation.fast_bounces 4 and the 5 mm "
                "lamp: the geometric split, rays at the points of a coarser one where it is fine enough)\n",
                report["fast_evaluations_per_s_16x16_bounces_4_5mm_lamp_1_thread"].get<double>());
    std::printf("                             %.0f evaluations/s (1 thread, the same on the 64 x 64 paraboloid "
                "dish, 7 938 triangles, the lamp at its focus)\n",
                report["fast_evaluations_per_s_64x64_dish_bounces_4_5mm_lamp_1_thread"].get<double>());
    std::printf("\nslope limit (max_slope_deg 60), 64 x 64 circle lattice: %.3f ms a call where nothing is steeper, "
                "%.3f ms on random heights in the case\n",
                report["slope_limit_ms_64x64_circle_60_deg_within"].get<double>(),
                report["slope_limit_ms_64x64_circle_60_deg_hedgehog"].get<double>());
  });
}

}  // namespace reflector
