#pragma once
// The paper's noise-aware brute-force pass (8.3.2).
//
// Family: {η_base + Σ_j k_j·step·e_j}, k_j ∈ [−k_max_j, k_max_j], with k_max ordered by
// Status (kMaxFromStatus: the worst vertex gets maxSteps, falling with the rank to
// ⌈maxSteps / n⌉ for the best; equal Status, equal k_max). The family has Π(2 k_max_j + 1)
// members. Budget: when that is at most familyBudget, every member is evaluated; otherwise the
// base, every axis move (one k_j ≠ 0) and a seeded uniform random subsample of the rest,
// familyBudget in all — or more, when the base and the axis moves alone are more (1 + 2 Σ k_max:
// from about 81 exposed vertices at maxSteps 2), and then no member moves two vertices.
//
// Selection with noise (the paper's list): after the family is evaluated at raysStart, every
// candidate with Error_used − bar ≤ Error_used(best) + bar(best) survives. The survivors are
// re-evaluated at raysGrowth× more rays per round (each round its own seed) and filtered again,
// until one remains or raysMax is reached; the next base is the average of the survivors' η
// (exact for one survivor), evaluated at the last round's ray count — unless that average
// measures worse than the best survivor beyond both bars (far-apart survivors whose mean lies
// between two basins), when it is the best survivor (not in the paper).

#include <atomic>
#include <cstdint>
#include <functional>
#include <vector>

#include "optimize/objective.h"

namespace reflector {

struct BruteForceOptions {
  double stepMm = 2.0;
  int maxSteps = 2;                   // k_max of the worst vertex
  std::uint64_t familyBudget = 243;   // members evaluated at most (but the base and every axis move)
  std::uint64_t raysStart = 200000;
  int raysGrowth = 4;
  std::uint64_t raysMax = 3200000;
  bool commonRandomNumbers = true;    // one seed for every candidate of a round
  std::uint64_t seed = 1;             // this pass's seed (candidate choice and simulation)
};

struct Candidate {
  std::vector<double> parameters;  // η (mm)
  double errorUsed = 0, bar = 0;
  Evaluation evaluation{};         // its latest (what a stopped pass hands out without another call)
  std::uint64_t rays = 0;          // … and its rays
};

// k_max per parameter: rank r (0 = worst Status) of n gets max(1, ceil(maxSteps·(n − r)/n)).
std::vector<int> kMaxFromStatus(const std::vector<double>& status, int maxSteps);
// Π(2 k_max + 1), saturated at UINT64_MAX.
std::uint64_t familySize(const std::vector<int>& kMax);
// The step vectors (k_j per parameter) the pass evaluates, base (all zero) first.
std::vector<std::vector<int>> familyMembers(const std::vector<int>& kMax, std::uint64_t budget, std::uint64_t seed);

// Indices of the candidates whose bars overlap the best's: Error_used − bar ≤ best + bar_best.
std::vector<std::size_t> overlappingCandidates(const std::vector<Candidate>& candidates);
// The mean η of the candidates (exact for one).
std::vector<double> averageParameters(const std::vector<Candidate>& candidates);

struct PassResult {
  std::vector<double> parameters;  // the next base
  Evaluation evaluation;           // of the next base, at raysFinal
  std::uint64_t familySize = 0;    // Π(2 k_max + 1)
  std::uint64_t evaluated = 0;     // family members evaluated (<= familyBudget, or 1 + 2 Σ k_max when that is more)
  std::uint64_t evaluations = 0;   // objective calls in all (family, filtering, the new base)
  std::size_t survivors = 0;       // after the first round
  int rounds = 0;                  // filtering rounds (1 = the family's own)
  std::uint64_t raysFinal = 0;
  bool stopped = false;            // cut short by the stop predicate
};

// One pass around base. stop() is polled between evaluations; when it returns true the pass
// ends with the best evaluated so far, as it was evaluated (no further call: the new base's
// measurement at the last accuracy, up to rays.max, took a traced run 0.4–0.9 s past its clock).
PassResult bruteForcePass(const Objective& objective, const std::vector<double>& base, const std::vector<int>& kMax,
                          const BruteForceOptions& options, const std::function<bool()>& stop = {});

}  // namespace reflector
