// `reflector bench` through the real binary: every figure the README quotes is there and positive.
#include <doctest/doctest.h>

#include <nlohmann/json.hpp>

#include "test_support.h"
#include "trace/light_tracer.h"

using namespace reflector::test;

TEST_CASE("bench --json reports every throughput figure, each positive") {
  // One thread for the many-thread figures: not what a machine of two or more cores (as the
  // bench counts them: defaultThreadCount, which follows the process's CPU affinity) takes by
  // default, so an ignored --threads is seen there.
  if (reflector::defaultThreadCount() < 2) MESSAGE("one core: --threads 1 is also the default here");
  CommandResult result = runReflector("bench --json --rays 10000 --repeats 1 --threads 1");
  INFO(result.output);
  REQUIRE(result.exitCode == 0);
  const nlohmann::json report = nlohmann::json::parse(result.output);
  CHECK(report["threads_all"].get<int>() == 1);
  for (const char* key : {"fast_evaluations_per_s_16x16", "fast_evaluations_per_s_16x16_1_thread",
                          "fast_evaluations_per_s_16x16_every_vertex_1_thread", "fast_evaluations_per_s_16x16_adaptive_1_cell",
                          "fast_evaluations_per_s_16x16_occlusion_rays_1_thread",
                          "fast_evaluations_per_s_16x16_bounces_4_1_thread",
                          "fast_evaluations_per_s_16x16_every_vertex_5mm_lamp_1_thread",
                          "fast_evaluations_per_s_16x16_bounces_4_5mm_lamp_1_thread",
                          "fast_evaluations_per_s_64x64_dish_bounces_4_5mm_lamp_1_thread",
                          "slope_limit_ms_64x64_circle_60_deg_within", "slope_limit_ms_64x64_circle_60_deg_hedgehog"}) {
    CAPTURE(key);
    REQUIRE(report.contains(key));
    CHECK(report[key].get<double>() > 0.0);
  }
  // Lowering a hedgehog's faces costs more than finding nothing to lower (measured 9×).
  CHECK(report["slope_limit_ms_64x64_circle_60_deg_hedgehog"].get<double>() >
        2.0 * report["slope_limit_ms_64x64_circle_60_deg_within"].get<double>());
  // 10 000 paths take about a millisecond: too short a timing to trust, and said so.
  REQUIRE(report.contains("notes"));
  REQUIRE(report["notes"].size() == 1);
  CHECK(report["notes"][0].get<std::string>().find("under 10 ms a timing is noise") != std::string::npos);
  for (const char* mesh : {"paraboloid_64x64", "start_reflector"}) {
    CAPTURE(mesh);
    REQUIRE(report.contains(mesh));
    CHECK(report[mesh]["triangles"].get<int>() > 0);
    CHECK(report[mesh]["raw_rays_per_s_1_thread"].get<double>() > 0.0);
    CHECK(report[mesh]["tracer_paths_per_s_all_threads"].get<double>() > 0.0);
    CHECK(report[mesh]["tracer_share_of_raw_1_thread"].get<double>() > 0.0);
  }
}

TEST_CASE("bench refuses a ray count out of range with exit 2") {
  CommandResult result = runReflector("bench --rays 5");
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("--rays") != std::string::npos);
  result = runReflector("bench --threads 2000");
  CHECK(result.exitCode == 2);
  CHECK(result.output.find("--threads: must be a whole number in [0, 1024], got 2000") != std::string::npos);
  // Options --calibrate has no use for are refused before its table (ignored unsaid until 2026-12-25).
  for (const char* option : {"--rays 20000", "--repeats 2", "--threads 1"}) {
    CAPTURE(option);
    result = runReflector(std::string("bench --calibrate ") + option);
    CHECK(result.exitCode == 2);
    CHECK(result.output.find("key '" + std::string(option).substr(0, std::string(option).find(' ')) + "': does not act with --calibrate") !=
          std::string::npos);
  }
}
