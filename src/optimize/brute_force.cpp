#include "optimize/brute_force.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>

#include "optimize/status.h"

namespace reflector {

std::vector<int> kMaxFromStatus(const std::vector<double>& status, int maxSteps) {
  const std::size_t n = status.size();
  std::vector<int> kMax(n, 1);
  std::vector<std::size_t> order = rankByStatus(status);
  for (std::size_t rank = 0; rank < n; ++rank) {
    // Equal Status, equal k_max (the paper's k_max^i >= k_max^j <=> Status_i >= Status_j): a tie
    // takes its group's first, so that no vertex index decides (Status {5, 3, 3, 1} gave
    // {2, 2, 1, 1}; helper-68).
    if (rank > 0 && status[order[rank]] == status[order[rank - 1]]) {
      kMax[order[rank]] = kMax[order[rank - 1]];
      continue;
    }
    double share = static_cast<double>(n - rank) / static_cast<double>(n);
    kMax[order[rank]] = std::max(1, static_cast<int>(std::ceil(maxSteps * share - 1e-12)));
  }
  return kMax;
}

std::uint64_t familySize(const std::vector<int>& kMax) {
  std::uint64_t size = 1;
  for (int k : kMax) {
    auto factor = static_cast<std::uint64_t>(2 * k + 1);
    if (size > std::numeric_limits<std::uint64_t>::max() / factor) return std::numeric_limits<std::uint64_t>::max();
    size *= factor;
  }
  return size;
}

std::vector<std::vector<int>> familyMembers(const std::vector<int>& kMax, std::uint64_t budget, std::uint64_t seed) {
  const std::size_t n = kMax.size();
  const std::uint64_t size = familySize(kMax);
  std::vector<std::vector<int>> members;
  if (size <= budget) {
    // Every member, mixed radix; the base (all zero) first.
    members.push_back(std::vector<int>(n, 0));
    std::vector<int> steps(n);
    for (std::size_t j = 0; j < n; ++j) steps[j] = -kMax[j];
    for (std::uint64_t m = 0; m < size; ++m) {
      if (std::any_of(steps.begin(), steps.end(), [](int k) { return k != 0; })) members.push_back(steps);
      for (std::size_t j = 0; j < n; ++j) {
        if (++steps[j] <= kMax[j]) break;
        steps[j] = -kMax[j];
      }
    }
    return members;
  }
  // Too many: the base, every axis move, then a seeded random subsample.
  std::set<std::vector<int>> seen;
  auto add = [&](const std::vector<int>& steps) {
    if (seen.insert(steps).second) members.push_back(steps);
  };
  add(std::vector<int>(n, 0));
  for (std::size_t j = 0; j < n; ++j) {
    for (int k = -kMax[j]; k <= kMax[j]; ++k) {
      if (k == 0) continue;
      std::vector<int> steps(n, 0);
      steps[j] = k;
      add(steps);
    }
  }
  std::mt19937_64 random(seed);
  std::uint64_t attempts = 0;
  while (members.size() < budget && attempts < 20 * budget) {
    ++attempts;
    std::vector<int> steps(n);
    for (std::size_t j = 0; j < n; ++j) steps[j] = std::uniform_int_distribution<int>(-kMax[j], kMax[j])(random);
    add(steps);
  }
  return members;
}

std::vector<std::size_t> overlappingCandidates(const std::vector<Candidate>& candidates) {
  std::vector<std::size_t> kept;
  if (candidates.empty()) return kept;
  std::size_t best = 0;
  for (std::size_t i = 1; i < candidates.size(); ++i) {
    if (candidates[i].errorUsed < candidates[best].errorUsed) best = i;
  }
  const double threshold = candidates[best].errorUsed + candidates[best].bar;
  for (std::size_t i = 0; i < candidates.size(); ++i) {
    if (candidates[i].errorUsed - candidates[i].bar <= threshold) kept.push_back(i);
  }
  return kept;
}

std::vector<double> averageParameters(const std::vector<Candidate>& candidates) {
  if (candidates.empty()) return {};
  if (candidates.size() == 1) return candidates.front().parameters;
  std::vector<double> mean(candidates.front().parameters.size(), 0.0);
  for (const Candidate& candidate : candidates) {
    for (std::size_t j = 0; j < mean.size(); ++j) mean[j] += candidate.parameters[j];
  }
  for (double& value : mean) value /= static_cast<double>(candidates.size());
  return mean;
}

namespace {
// A seed per (pass seed, round, candidate); the candidate part is dropped with common random numbers.
std::uint64_t roundSeed(const BruteForceOptions& options, int round, std::size_t candidate) {
  std::uint64_t seed = options.seed * 0x9E3779B97F4A7C15ull + static_cast<std::uint64_t>(round) * 0xBF58476D1CE4E5B9ull;
  if (!options.commonRandomNumbers) seed += (static_cast<std::uint64_t>(candidate) + 1) * 0x94D049BB133111EBull;
  return seed >> 1;
}
}  // namespace

PassResult bruteForcePass(const Objective& objective, const std::vector<double>& base, const std::vector<int>& kMax,
                          const BruteForceOptions& options, const std::function<bool()>& stop) {
  PassResult pass;
  pass.familySize = familySize(kMax);
  auto stopRequested = [&] { return stop && stop(); };

  // Round 1: the family at raysStart.
  std::vector<std::vector<int>> members = familyMembers(kMax, options.familyBudget, options.seed);
  std::vector<Candidate> candidates;
  std::uint64_t rays = options.raysStart;
  for (std::size_t m = 0; m < members.size(); ++m) {
    if (m > 0 && stopRequested()) {
      pass.stopped = true;
      break;
    }
    Candidate candidate;
    candidate.parameters = base;
    for (std::size_t j = 0; j < base.size(); ++j) candidate.parameters[j] += members[m][j] * options.stepMm;
    candidate.evaluation = objective(candidate.parameters, rays, roundSeed(options, 0, m));
    candidate.errorUsed = candidate.evaluation.errorUsed;
    candidate.bar = candidate.evaluation.bar;
    candidate.rays = rays;
    candidates.push_back(std::move(candidate));
    ++pass.evaluated;
    ++pass.evaluations;
  }
  std::vector<Candidate> survivors;
  for (std::size_t i : overlappingCandidates(candidates)) survivors.push_back(candidates[i]);
  pass.survivors = survivors.size();
  pass.rounds = 1;

  // Filtering rounds at growing accuracy.
  while (survivors.size() > 1 && rays < options.raysMax && !pass.stopped) {
    rays = std::min(options.raysMax, rays * static_cast<std::uint64_t>(options.raysGrowth));
    for (std::size_t i = 0; i < survivors.size(); ++i) {
      if (stopRequested()) {
        pass.stopped = true;
        break;
      }
      survivors[i].evaluation = objective(survivors[i].parameters, rays, roundSeed(options, pass.rounds, i));
      survivors[i].errorUsed = survivors[i].evaluation.errorUsed;
      survivors[i].bar = survivors[i].evaluation.bar;
      survivors[i].rays = rays;
      ++pass.evaluations;
    }
    if (pass.stopped) break;
    std::vector<Candidate> kept;
    for (std::size_t i : overlappingCandidates(survivors)) kept.push_back(survivors[i]);
    survivors = std::move(kept);
    ++pass.rounds;
  }
  if (pass.stopped) {
    // The best evaluated so far, as it was evaluated (the first round's candidates when it was
    // cut there; a stopped pass is dropped, its best kept only as a cut run's design).
    const std::vector<Candidate>& pool = survivors.empty() ? candidates : survivors;
    if (pool.empty()) {
      pass.parameters = base;
      return pass;
    }
    std::size_t best = 0;
    for (std::size_t i = 1; i < pool.size(); ++i) {
      if (pool[i].errorUsed < pool[best].errorUsed) best = i;
    }
    pass.parameters = pool[best].parameters;
    pass.evaluation = pool[best].evaluation;
    pass.raysFinal = pool[best].rays;
    return pass;
  }

  // The next base: the survivors' mean, measured at the last accuracy.
  pass.parameters = averageParameters(survivors);
  pass.raysFinal = rays;
  pass.evaluation = objective(pass.parameters, rays, roundSeed(options, pass.rounds, 0));
  ++pass.evaluations;
  if (survivors.size() > 1) {
    // An average of far-apart survivors can be worse than each: then keep the best of them.
    std::size_t best = 0;
    for (std::size_t i = 1; i < survivors.size(); ++i) {
      if (survivors[i].errorUsed < survivors[best].errorUsed) best = i;
    }
    if (pass.evaluation.errorUsed - pass.evaluation.bar > survivors[best].errorUsed + survivors[best].bar) {
      pass.parameters = survivors[best].parameters;
      pass.evaluation = objective(pass.parameters, rays, roundSeed(options, pass.rounds, best));
      ++pass.evaluations;
    }
  }
  return pass;
}

}  // namespace reflector
