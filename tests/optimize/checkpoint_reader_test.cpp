#include "optimize/checkpoint_reader.h"

#include <doctest/doctest.h>

namespace reflector {

TEST_CASE("CheckpointReader reads values at dotted keys and names the key of a bad one") {
  const nlohmann::json j = nlohmann::json::parse(R"({"stage": "fast", "corrections": {"done": 2, "rays": 8000, "seconds": 1.5,
    "kept": true, "heights": [1, 2.5], "rounds": [{"evaluations": 7}], "minus": -3, "huge": 18446744073709551615}})");
  const CheckpointReader read("cp.json");
  const nlohmann::json& c = read.at(j, "corrections");
  CHECK(read.text(j, "stage") == "fast");
  CHECK(read.integer(c, "corrections.done", 0, 4) == 2);
  CHECK(read.count(c, "corrections.rays") == 8000);
  CHECK(read.number(c, "corrections.seconds", 0.0) == 1.5);
  CHECK(read.flag(c, "corrections.kept"));
  CHECK(read.numbers(c, "corrections.heights") == std::vector<double>{1, 2.5});
  CHECK(read.integer(read.at(c, "corrections.rounds")[0], "corrections.rounds[0].evaluations", 0, 10) == 7);
  CHECK_THROWS_WITH(read.at(c, "corrections.best"), "cp.json: key 'corrections.best': is missing");
  CHECK_THROWS_WITH(read.integer(c, "corrections.done", 0, 1), "cp.json: key 'corrections.done': must be in [0, 1]");
  CHECK_THROWS_WITH(read.count(c, "corrections.minus"), "cp.json: key 'corrections.minus': must be a whole number >= 0");
  // (A parsed 2^64 − 1 is unsigned: a long long bound applies to it all the same.)
  CHECK_THROWS_WITH(read.integer(c, "corrections.huge", 0, 1LL << 53), doctest::Contains("key 'corrections.huge': must be in [0, "));
  CHECK_THROWS_WITH(read.number(c, "corrections.seconds", 2.0), doctest::Contains("key 'corrections.seconds': must be at least 2"));
  CHECK_THROWS_WITH(read.text(c, "corrections.kept"), "cp.json: key 'corrections.kept': must be a string");
  CHECK_THROWS_WITH(read.at(read.at(c, "corrections.heights"), "corrections.heights.x"),
                    "cp.json: key 'corrections.heights': must be an object");
  CHECK(read.has(c, "done"));
  CHECK_FALSE(read.has(c, "best"));
}

TEST_CASE("CheckpointReader refuses a duration no run lasts and heights far outside the case") {
  const nlohmann::json j = nlohmann::json::parse(R"({"seconds": 1e12, "wall": 99999999, "heights": [-0.2, 30, 60.3, 119],
    "far": [0, 1e9], "under": [-61]})");
  const CheckpointReader read("cp.json");
  CHECK(read.seconds(j, "wall") == 99999999.0);
  CHECK_THROWS_WITH(read.seconds(j, "seconds"),
                    "cp.json: key 'seconds': must be at most 1e+08 s (three years: no run takes longer), got 1e+12");
  // (A search held in the case by the penalty strays a little past it.)
  CHECK(read.heights(j, "heights", 60.0) == std::vector<double>{-0.2, 30, 60.3, 119});
  CHECK_THROWS_WITH(read.heights(j, "far", 60.0), doctest::Contains("cp.json: key 'far[1]': is 1e+09 mm, more than the case height "
                                                                    "outside the case [0, 60] mm"));
  CHECK_THROWS_WITH(read.heights(j, "under", 60.0), doctest::Contains("key 'under[0]': is -61 mm"));
}

}  // namespace reflector
