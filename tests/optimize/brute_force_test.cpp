#include "optimize/brute_force.h"

#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <random>
#include <set>

using namespace reflector;

namespace {
// A quadratic bowl with its minimum at centre; noise adds a seeded Gaussian of standard
// deviation sigma / sqrt(rays / 1000) and reports that as the bar.
Objective bowl(std::vector<double> centre, double sigma = 0.0) {
  return [centre, sigma](const std::vector<double>& x, std::uint64_t rays, std::uint64_t seed) {
    Evaluation evaluation;
    for (std::size_t j = 0; j < x.size(); ++j) evaluation.error2 += (x[j] - centre[j]) * (x[j] - centre[j]);
    if (sigma > 0) {
      double bar = sigma / std::sqrt(static_cast<double>(rays) / 1000.0);
      std::mt19937_64 random(seed + static_cast<std::uint64_t>(std::llround(1e3 * x[0])));
      evaluation.error2 += bar * std::normal_distribution<double>(0.0, 1.0)(random);
      evaluation.bar = bar;
      evaluation.rays = rays;
    }
    evaluation.errorUsed = evaluation.error2;
    return evaluation;
  };
}
// Half-millimetre steps, 1 000 rays at first, four times more per filtering round up to raysMax.
BruteForceOptions noisyOptions(std::uint64_t raysMax) {
  BruteForceOptions options;
  options.stepMm = 0.5;
  options.raysStart = 1000;
  options.raysGrowth = 4;
  options.raysMax = raysMax;
  options.seed = 3;
  return options;
}
}  // namespace

TEST_CASE("the filter keeps candidates whose bars overlap the best's and drops a far worse one") {
  // The best (10 ± 1) is not first, so the filter has to find it: threshold 10 + 1 = 11.
  std::vector<Candidate> candidates{{{0.0}, 20.0, 1.0}, {{1.0}, 11.5, 1.0}, {{2.0}, 10.0, 1.0},
                                    {{3.0}, 12.1, 0.0}, {{4.0}, 12.0, 1.0}, {{5.0}, 12.8, 1.0}};
  std::vector<std::size_t> kept = overlappingCandidates(candidates);
  // 11.5 − 1 and 10 − 1 are kept; 12 − 1 = 11 lies on the threshold and is kept (≤); 20 − 1,
  // 12.1 − 0 and 12.8 − 1 exceed it (12.8 only by less than one bar: the candidate's own bar
  // counts once).
  CHECK(kept == std::vector<std::size_t>{1, 2, 4});
}

TEST_CASE("averaging one survivor is exact; several give their mean") {
  std::vector<Candidate> one{{{0.1, 0.7, 33.3}, 1.0, 0.0}};
  CHECK(averageParameters(one) == one[0].parameters);
  std::vector<Candidate> two{{{1.0, 2.0}, 1.0, 0.1}, {{3.0, 6.0}, 1.0, 0.1}};
  CHECK(averageParameters(two) == std::vector<double>{2.0, 4.0});
}

TEST_CASE("equal Status gives equal k_max, whatever the vertices' order") {
  CHECK(kMaxFromStatus({5.0, 3.0, 3.0, 1.0}, 2) == std::vector<int>{2, 2, 2, 1});
  CHECK(kMaxFromStatus({1.0, 5.0, 3.0, 3.0}, 2) == std::vector<int>{1, 2, 2, 2});
  CHECK(kMaxFromStatus({0.0, 0.0, 0.0, 0.0}, 2) == std::vector<int>{2, 2, 2, 2});
  CHECK(kMaxFromStatus({2.0, 1.0}, 4) == std::vector<int>{4, 2});  // the best gets ceil(4 / 2)
}

TEST_CASE("k_max follows Status, the family size is the product, and the budget bounds the members") {
  std::vector<int> kMax = kMaxFromStatus({0.1, 5.0, 2.0, 0.0}, 3);
  CHECK(kMax == std::vector<int>{2, 3, 3, 1});  // ranks 2, 0, 1, 3 of 4
  CHECK(familySize(kMax) == 5 * 7 * 7 * 3);
  std::vector<std::vector<int>> all = familyMembers({1, 1}, 9, 1);
  CHECK(all.size() == 9);
  CHECK(all.front() == std::vector<int>{0, 0});
  CHECK(std::set<std::vector<int>>(all.begin(), all.end()).size() == 9);
  std::vector<std::vector<int>> some = familyMembers(kMax, 40, 7);
  CHECK(some.size() == 40);
  CHECK(some.front() == std::vector<int>(4, 0));
  std::set<std::vector<int>> members(some.begin(), some.end());
  CHECK(members.size() == 40);
  CHECK(members.count({0, -3, 0, 0}) == 1);  // every axis move is in
  CHECK(members.count({0, 0, 0, 1}) == 1);
  CHECK(familyMembers(kMax, 40, 7) == some);  // seeded
  // Past the budget the base and the axis moves still come whole: 1 + 2 Σ k_max members.
  const std::vector<int> many(100, 1);
  CHECK(familyMembers(many, 40, 7).size() == 201);
}

TEST_CASE("a pass moves the base to the bowl's minimum on the step lattice") {
  BruteForceOptions options;
  options.stepMm = 1.0;
  options.maxSteps = 2;
  PassResult pass = bruteForcePass(bowl({2.0, -1.0, 0.0}), {0.0, 0.0, 0.0}, {2, 2, 2}, options);
  CHECK(pass.familySize == 125);
  CHECK(pass.evaluated == 125);
  CHECK(pass.parameters == std::vector<double>{2.0, -1.0, 0.0});
  CHECK(pass.evaluation.errorUsed == 0.0);
  CHECK(pass.survivors == 1);
}

TEST_CASE("with noise the survivors are filtered at growing ray counts and their mean lies near the minimum") {
  BruteForceOptions options = noisyOptions(256000);
  options.commonRandomNumbers = false;
  PassResult pass = bruteForcePass(bowl({1.0, -0.5}, 0.5), {0.0, 0.0}, {3, 3}, options);
  CHECK(pass.familySize == 49);
  CHECK(pass.survivors > 1);  // noise 0.5 at the first accuracy: several overlap the best
  CHECK(pass.rounds > 1);
  CHECK(pass.raysFinal > options.raysStart);
  // The filtered mean is within a step of the minimum on each axis.
  CHECK(std::abs(pass.parameters[0] - 1.0) <= 0.5 + 1e-9);
  CHECK(std::abs(pass.parameters[1] + 0.5) <= 0.5 + 1e-9);
  // The rounds filtered down to one survivor before the cap (measured: 64 000 rays of the
  // 256 000), and that survivor is the minimum itself.
  CHECK(pass.raysFinal < options.raysMax);
  CHECK(pass.parameters == std::vector<double>{1.0, -0.5});
}

TEST_CASE("the filtering rounds, not the average of the first survivors, find an off-centre bowl's lattice point") {
  // The minimum at (1.2, −0.5) on 0.5 mm steps: the lattice's best is (1.0, −0.5) (error 0.04)
  // against (1.5, −0.5) (0.09). At noise 0.5 many overlap at first, and their mean is off the
  // best; only filtering at growing ray counts leaves (1.0, −0.5) alone before the cap.
  const std::vector<double> centre{1.2, -0.5};
  const double sigma = 0.5;
  Objective offCentre = [&](const std::vector<double>& x, std::uint64_t rays, std::uint64_t seed) {
    Evaluation evaluation;
    for (std::size_t j = 0; j < x.size(); ++j) evaluation.error2 += (x[j] - centre[j]) * (x[j] - centre[j]);
    const double bar = sigma / std::sqrt(static_cast<double>(rays) / 1000.0);
    std::mt19937_64 random(seed + static_cast<std::uint64_t>(std::llround(1e3 * x[0]) * 7 + std::llround(1e3 * x[1])));
    evaluation.error2 += bar * std::normal_distribution<double>(0.0, 1.0)(random);
    evaluation.bar = bar;
    evaluation.rays = rays;
    evaluation.errorUsed = evaluation.error2;
    return evaluation;
  };
  BruteForceOptions options = noisyOptions(4096000);
  options.commonRandomNumbers = false;
  PassResult pass = bruteForcePass(offCentre, {0.0, 0.0}, {3, 3}, options);
  CAPTURE(pass.rounds);
  CAPTURE(pass.raysFinal);
  CHECK(pass.survivors > 2);
  CHECK(pass.parameters == std::vector<double>{1.0, -0.5});
  CHECK(pass.raysFinal < options.raysMax);  // one survivor was left before the cap
}

TEST_CASE("a stop request ends the pass with the best so far") {
  BruteForceOptions options;
  int calls = 0;
  Objective counted = [&](const std::vector<double>& x, std::uint64_t rays, std::uint64_t seed) {
    ++calls;
    return bowl({1.0})(x, rays, seed);
  };
  PassResult pass = bruteForcePass(counted, {0.0}, {2}, options, [&] { return calls >= 3; });
  CHECK(pass.stopped);
  CHECK(pass.evaluated == 3);
  // No call after the stop: the best candidate comes with its own evaluation (the new base was
  // measured again at the last accuracy, which took a traced run up to 9 % past its clock).
  CHECK(calls == 3);
  double lowest = 1e300;
  std::vector<double> at;
  for (double k : {0.0, -2.0, -1.0}) {  // the first three members of k ∈ [−2, 2]: the base first
    const double x = k * options.stepMm;
    const double e = bowl({1.0})({x}, 0, 0).errorUsed;
    if (e < lowest) lowest = e, at = {x};
  }
  CHECK(pass.evaluation.errorUsed == doctest::Approx(lowest));
  CHECK(pass.parameters == at);
  CHECK(pass.raysFinal == options.raysStart);
}

// Common random numbers (the default): every candidate of a round is simulated with one seed, so
// their errors differ by the surfaces rather than by the noise; without them each candidate has
// its own. Each round has its own seed either way. A spy records the seed of every call: the
// family's 25 at raysStart come first, then the survivors' re-evaluation at raysMax (one
// filtering round: raysMax = raysGrowth · raysStart), then the new base.
TEST_CASE("with common random numbers a round's candidates share one seed; without, each has its own") {
  std::vector<std::uint64_t> seeds;
  Objective spy = [&](const std::vector<double>& x, std::uint64_t rays, std::uint64_t seed) {
    seeds.push_back(seed);
    return bowl({0.6, -0.3}, 0.5)(x, rays, seed);
  };
  BruteForceOptions options = noisyOptions(4000);
  auto seedsOf = [&](std::size_t first, std::size_t count) {
    return std::set<std::uint64_t>(seeds.begin() + static_cast<std::ptrdiff_t>(first),
                                   seeds.begin() + static_cast<std::ptrdiff_t>(first + count));
  };
  for (const bool common : {true, false}) {
    CAPTURE(common);
    seeds.clear();
    options.commonRandomNumbers = common;
    PassResult pass = bruteForcePass(spy, {0.0, 0.0}, {2, 2}, options);
    REQUIRE(pass.evaluated == 25);
    REQUIRE(pass.rounds == 2);  // noise 0.5 at 1000 rays: several survivors, filtered once more
    REQUIRE(pass.survivors > 1);
    REQUIRE(seeds.size() > 25 + pass.survivors);
    const std::set<std::uint64_t> family = seedsOf(0, 25), second = seedsOf(25, pass.survivors);
    CHECK(family.size() == (common ? 1 : 25));
    CHECK(second.size() == (common ? 1 : pass.survivors));
    for (std::uint64_t seed : second) CHECK(family.count(seed) == 0);  // the second round draws afresh
  }
}
