#include "problem/problem.h"

#include <algorithm>
#include <initializer_list>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <memory>
#include <set>
#include <string_view>

#include "core/error.h"
#include "core/text_encoding.h"
#include "core/text_scanner.h"
#include "core/file_io.h"
#include "photometry/photometric_io.h"

namespace reflector {

namespace {

constexpr int kMaxProblemDepth = 64;  // levels of objects and arrays a problem file may nest


using Json = nlohmann::json;

std::string typeName(const Json& value) {
  if (value.is_number()) return "a number";
  if (value.is_string()) return "a string";
  if (value.is_boolean()) return "a boolean";
  if (value.is_array()) return "an array";
  if (value.is_object()) return "an object";
  return "null";
}

std::string formatNumber(double value) {
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.6g", value);
  return buffer;
}

// A value a message says it got (core/text_scanner.h).
std::string formatGot(double value) { return formatShortest(value); }

std::string joinKeys(const std::vector<std::string>& keys) {
  std::string text;
  for (const auto& key : keys) text += (text.empty() ? "" : ", ") + key;
  return text;
}

// The lengths a problem may give (mm): from a micrometre to 10 m. The tracer (Embree) works in
// floats: a luminaire 900 m from the origin lost 16 % of its absorption to rounding (10 m from
// it, its flux moves by 0.04 %).
constexpr double kMinLengthMm = 1e-3, kMaxLengthMm = 1e4;
constexpr double kMaxFluxLm = 1e9;
constexpr double kMaxPhongExponent = 1e6;

// FNV-1a, 64 bits, and its 16 hex digits: the digests a design checkpoint names its problem by.
constexpr std::uint64_t kFnvOffset = 14695981039346656037ull;
std::uint64_t fnv1a(std::string_view bytes, std::uint64_t hash = kFnvOffset) {
  for (const char c : bytes) hash = (hash ^ static_cast<unsigned char>(c)) * 1099511628211ull;
  return hash;
}
std::string hexDigest(std::uint64_t hash) {
  char digest[17];
  std::snprintf(digest, sizeof digest, "%016llx", static_cast<unsigned long long>(hash));
  return digest;
}

// A referenced file's bytes as a digest, read in pieces (a mesh may be large). One that cannot
// be read is refused where it is used, not here (`mesh` needs no target): "unreadable" then.
std::string fileDigest(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "unreadable";
  std::uint64_t hash = kFnvOffset;
  char buffer[1 << 16];
  while (in.read(buffer, sizeof buffer) || in.gcount() > 0) {
    hash = fnv1a(std::string_view(buffer, static_cast<std::size_t>(in.gcount())), hash);
  }
  if (in.bad()) return "unreadable";
  return hexDigest(hash);
}
constexpr int kMaxTargetCells = 360 * 181;
constexpr double kMinGammaStepDeg = 0.01;

// Two keys alike enough that one is likely the other misspelt: the same word before the first
// '_' (`width` / `width_mm`, `case_height_cm` / `case_height_mm`), or at most two edits apart
// ignoring case (`foucs_mm` / `focus_mm`).
bool similarKey(const std::string& a, const std::string& b) {
  auto lower = [](std::string text) {
    for (char& c : text) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return text;
  };
  const std::string x = lower(a), y = lower(b);
  const std::string stemX = x.substr(0, x.find('_')), stemY = y.substr(0, y.find('_'));
  if (stemX.size() >= 3 && stemX == stemY) return true;
  // Levenshtein distance, two rows.
  std::vector<std::size_t> previous(y.size() + 1), current(y.size() + 1);
  for (std::size_t j = 0; j <= y.size(); ++j) previous[j] = j;
  for (std::size_t i = 1; i <= x.size(); ++i) {
    current[0] = i;
    for (std::size_t j = 1; j <= y.size(); ++j)
      current[j] = std::min({previous[j] + 1, current[j - 1] + 1, previous[j - 1] + (x[i - 1] == y[j - 1] ? 0u : 1u)});
    std::swap(previous, current);
  }
  return previous[y.size()] <= 2 && std::min(x.size(), y.size()) > 2;
}

// Reads one JSON object: every read marks its key as known; finish() refuses the rest.
class ObjectReader {
 public:
  ObjectReader(const Json& object, std::string path, const std::string& source)
      : object_(object), path_(std::move(path)), source_(source) {}

  std::string keyPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }
  InputError error(const std::string& key, const std::string& what) const { return errorAtKey(source_, keyPath(key), what); }

  bool has(const std::string& key) {
    known_.push_back(key);
    return object_.contains(key);
  }
  // The keys this object takes that are read later (a branch's whole list, given before its
  // first required key): missing() does not take them for misspellings (an ellipse without rx_mm
  // said "'border.ry_mm' is given: did you mean 'rx_mm'?").
  void expect(std::initializer_list<const char*> keys) { expected_.insert(expected_.end(), keys.begin(), keys.end()); }
  // A required key that is absent, naming a given key not read so far that looks like it (a
  // misspelling: `width` for `width_mm` was reported as width_mm missing, not as the key typed).
  InputError missing(const std::string& key, const std::string& why) const {
    std::string what = "missing" + (why.empty() ? std::string() : " (" + why + ")");
    for (const auto& item : object_.items()) {
      const std::string& given = item.key();
      if (std::find(known_.begin(), known_.end(), given) != known_.end() ||
          std::find(expected_.begin(), expected_.end(), given) != expected_.end() || !similarKey(given, key))
        continue;
      what += "; '" + keyPath(given) + "' is given: did you mean '" + key + "'?";
      break;
    }
    return error(key, what);
  }
  const Json& required(const std::string& key, const std::string& why = "") {
    if (!has(key)) throw missing(key, why);
    return object_.at(key);
  }

  // The key's value when it is given (true or false); nullopt when it is absent.
  std::optional<bool> optionalBoolean(const std::string& key) {
    if (!has(key)) return std::nullopt;
    const Json& value = object_.at(key);
    if (!value.is_boolean()) throw error(key, "must be true or false, got " + typeName(value));
    return value.get<bool>();
  }
  double number(const std::string& key, std::optional<double> fallback, const std::string& why = "") {
    if (!fallback && !has(key)) throw missing(key, why);
    if (!has(key)) return *fallback;
    const Json& value = object_.at(key);
    if (!value.is_number()) throw error(key, "must be a number, got " + typeName(value));
    double number = value.get<double>();
    if (!std::isfinite(number)) throw error(key, "must be finite");
    return number;
  }
  double positive(const std::string& key, std::optional<double> fallback, const std::string& why = "") {
    double value = number(key, fallback, why);
    if (!(value > 0.0)) throw error(key, "must be > 0, got " + formatGot(value));
    return value;
  }
  // A length of the luminaire (mm): from a micrometre to 10 m, so that the lattice, its
  // mesh and the simulation stay finite (a case height of 1e300 made non-finite vertices).
  double length(const std::string& key, std::optional<double> fallback, const std::string& why = "") {
    // (One message with the range whatever side: -5 was told "> 0", 0.0001 the range; helper-72.)
    const double value = number(key, fallback, why);
    if (!(value >= kMinLengthMm && value <= kMaxLengthMm)) {
      throw error(key, "must be in [" + formatNumber(kMinLengthMm) + ", " + formatNumber(kMaxLengthMm) + "] mm, got " +
                           formatGot(value));
    }
    return value;
  }
  // A coordinate or signed offset of the luminaire (mm): within 10 m of the origin.
  double coordinate(const std::string& key, std::optional<double> fallback, const std::string& why = "") {
    const double value = number(key, fallback, why);
    if (std::abs(value) > kMaxLengthMm) {
      throw error(key, "must lie within " + formatNumber(kMaxLengthMm) + " mm of 0, got " + formatGot(value));
    }
    return value;
  }
  // A step or tolerance of the search (mm): > 0 and at most 10 m.
  double positiveLength(const std::string& key, double fallback) {
    const double value = positive(key, fallback);
    if (value > kMaxLengthMm) throw error(key, "must be at most " + formatNumber(kMaxLengthMm) + " mm, got " + formatGot(value));
    return value;
  }
  double inRange(const std::string& key, double fallback, double low, double high) {
    double value = number(key, fallback);
    if (value < low || value > high) {
      throw error(key, "must be in [" + formatNumber(low) + ", " + formatNumber(high) + "], got " + formatGot(value));
    }
    return value;
  }
  std::uint64_t integer(const std::string& key, std::uint64_t fallback, std::uint64_t low, std::uint64_t high) {
    if (!has(key)) return fallback;
    const Json& value = object_.at(key);
    if (!value.is_number()) throw error(key, "must be a whole number, got " + typeName(value));
    double number = value.get<double>();
    if (value.is_number_float() && (number != std::floor(number) || !std::isfinite(number))) {
      throw error(key, "must be a whole number, got " + formatGot(number));
    }
    if (value.is_number_integer() && !value.is_number_unsigned() && value.get<std::int64_t>() < 0) {
      throw error(key, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "], got " + std::to_string(value.get<std::int64_t>()));
    }
    if (number < 0.0 || number > 1.8e19) {
      throw error(key, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "], got " + formatGot(number));
    }
    std::uint64_t result = value.is_number_float() ? static_cast<std::uint64_t>(number) : value.get<std::uint64_t>();
    if (result < low || result > high) {
      throw error(key, "must be in [" + std::to_string(low) + ", " + std::to_string(high) + "], got " + std::to_string(result));
    }
    return result;
  }
  int smallInteger(const std::string& key, int fallback, int low, int high) {
    return static_cast<int>(integer(key, static_cast<std::uint64_t>(fallback), static_cast<std::uint64_t>(low), static_cast<std::uint64_t>(high)));
  }
  std::string string(const std::string& key, std::optional<std::string> fallback, const std::string& why = "") {
    if (!fallback && !has(key)) throw missing(key, why);
    if (!has(key)) return *fallback;
    const Json& value = object_.at(key);
    if (!value.is_string()) throw error(key, "must be a string, got " + typeName(value));
    return value.get<std::string>();
  }
  std::string choice(const std::string& key, std::optional<std::string> fallback, const std::vector<std::string>& choices) {
    std::string value = string(key, fallback, "one of " + joinKeys(choices));
    if (std::find(choices.begin(), choices.end(), value) == choices.end()) {
      throw error(key, "must be one of " + joinKeys(choices) + ", got " + quoteForMessage(value));
    }
    return value;
  }
  Vec3 vec3(const std::string& key, const std::string& why = "") {
    const Json& value = required(key, why);
    if (!value.is_array() || value.size() != 3) {
      throw error(key, "must be an array of 3 numbers [x, y, z], got " +
                           (value.is_array() ? "an array of " + std::to_string(value.size()) : typeName(value)));
    }
    Vec3 result;
    for (int c = 0; c < 3; ++c) {
      const Json& component = value.at(static_cast<std::size_t>(c));
      if (!component.is_number() || !std::isfinite(component.get<double>())) {
        throw error(key, "must be an array of 3 finite numbers [x, y, z]");
      }
      result[c] = component.get<double>();
      if (std::abs(result[c]) > kMaxLengthMm) {
        throw error(key, "must lie within " + formatNumber(kMaxLengthMm) + " mm of the origin in each coordinate");
      }
    }
    return result;
  }
  const Json& object(const std::string& key) {
    const Json& value = object_.at(key);
    if (!value.is_object()) throw error(key, "must be an object, got " + typeName(value));
    return value;
  }

  // Refuses keys nobody read.
  void finish() const {
    for (const auto& [key, value] : object_.items()) {
      if (std::find(known_.begin(), known_.end(), key) == known_.end()) {
        std::vector<std::string> known = known_;
        std::sort(known.begin(), known.end());
        known.erase(std::unique(known.begin(), known.end()), known.end());
        throw error(key, "unknown key (known here: " + joinKeys(known) + ")");
      }
    }
  }

 private:
  const Json& object_;
  std::string path_;
  const std::string& source_;
  std::vector<std::string> known_;
  std::vector<std::string> expected_;  // see expect()
};

const Json& requireObject(const Json& value, const std::string& key, const std::string& source) {
  if (!value.is_object()) throw errorAtKey(source, key, "must be an object, got " + typeName(value));
  return value;
}

class Parser {
 public:
  Parser(std::filesystem::path source, std::filesystem::path directory)
      : sourceName_(source.string()), directory_(std::move(directory)) {
    problem_.source = std::move(source);
    problem_.directory = directory_;
  }

  Problem parse(const std::string& text) {
    Json root;
    // JSON keeps the last of two equal keys in an object: refused here, naming the key, as an
    // unknown key is. A problem file is a few levels deep; a value nested thousands deep is no
    // problem file, and the recursive walks after the parse (the digest's dump) would overflow
    // the stack.
    const Json::parser_callback_t callback = strictJsonCallback(
        sourceName_, kMaxProblemDepth, "not a problem file (see the README's 'The problem file')");
    // Refused as photometric files are (UTF-16 JSON said "invalid literal; last read: ..." until 2026-12-25).
    if (looksLikeUtf16(text)) throw errorInFile(sourceName_, std::string(kUtf16NotSupported));
    try {
      root = Json::parse(text, callback);
    } catch (const Json::parse_error& e) {
      // Another of the tool's files given where a problem belongs: say so, not where JSON broke.
      const std::string extension = lowerExtension(problem_.source);
      std::string kind, hint;
      if (extension == ".ies" || extension == ".ldt" || extension == ".cgamma") {
        kind = "a photometric file";
        hint = "'reflector info' reads it; a problem takes it as \"target\": {\"file\": ...} or as the lamp's \"distribution\"";
      } else if (extension == ".obj" || extension == ".ply" || extension == ".stl" ||
                 (extension == ".csv" && text.rfind("# reflector heights", 0) == 0)) {
        kind = extension == ".csv" ? "a heights CSV" : "a mesh";
        hint = "'reflector simulate PROBLEM.json --reflector " + sourceName_ + "' simulates it, and a problem's start takes it as "
               "\"start\": {\"shape\": \"" + std::string(extension == ".csv" ? "heights" : "mesh") + "\", \"file\": ...}";
      } else if (extension == ".csv") {
        kind = "a CSV file";
        hint = "a problem is a JSON object (see the README's 'The problem file')";
      }
      if (!kind.empty()) throw errorInFile(sourceName_, "is " + kind + ", not a problem file: " + hint);
      // (A NUL or binary bytes read as "invalid JSON: ... unexpected end of input"; helper-72.)
      if (looksBinary(text)) throw errorInFile(sourceName_, "binary data, not a JSON problem file");
      throw jsonParseError(e, text, sourceName_);
    } catch (const Json::out_of_range& e) {
      // A number beyond a double ("number overflow parsing '1e999'"): nlohmann names the token,
      // not its place; the line is the token's first.
      const std::string what = e.what();
      const std::size_t open = what.find('\''), close = what.rfind('\'');
      const std::string token = open != std::string::npos && close > open ? what.substr(open + 1, close - open - 1) : "";
      const std::size_t at = token.empty() ? std::string::npos : text.find(token);
      if (at == std::string::npos) throw errorInFile(sourceName_, "invalid JSON: a number out of range");
      const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(at), '\n'));
      throw errorAtLine(sourceName_, line, "invalid JSON: the number " + token + " is out of range");
    }
    if (!root.is_object()) throw errorInFile(sourceName_, "must hold a JSON object { ... }, got " + typeName(root));
    problem_.input = root;  // (as read: a report repeats it, the file may have changed or been a pipe since)
    // A design's own JSON outputs given where its problem belongs.
    if (root.contains("format") && root["format"].is_string() &&
        root["format"].get<std::string>().rfind("reflector design checkpoint", 0) == 0) {
      throw errorInFile(sourceName_, "is a design's checkpoint, not a problem file: 'reflector design PROBLEM.json --out DIR "
                                     "--resume' continues from it");
    }
    if (root.contains("initial_error") && root.contains("final_error")) {
      throw errorInFile(sourceName_, "is a design's report, not a problem file: the problem is the JSON file the design was given");
    }
    // Unknown top-level keys first: a typo there explains most other errors.
    static const std::vector<std::string> topLevel = {"name",   "border",      "case_height_mm", "max_slope_deg",
                                                      "grid",   "symmetry",    "lamp",           "material",
                                                      "start",  "target",      "target_grid",    "simulation",
                                                      "optimizer"};
    for (const auto& item : root.items()) {
      if (std::find(topLevel.begin(), topLevel.end(), item.key()) == topLevel.end()) {
        throw errorAtKey(sourceName_, item.key(), "unknown key (known here: " + joinKeys(topLevel) + ")");
      }
    }
    // What a design checkpoint is checked against: the file's content (keys sorted), the
    // optimizer's budgets left out (a resumed run may be given others).
    Json content = root;
    if (content.contains("optimizer") && content["optimizer"].is_object()) {
      for (const char* budget : {"max_seconds", "max_evaluations", "max_rays"}) content["optimizer"].erase(budget);
    }
    problem_.digest = hexDigest(fnv1a(content.dump()));
    ObjectReader reader(root, "", sourceName_);
    problem_.name = reader.string("name", problem_.source.stem().string());
    problem_.caseHeightMm = reader.length("case_height_mm", std::nullopt, "the case height in mm");
    if (reader.has("max_slope_deg")) problem_.maxSlopeDeg = reader.inRange("max_slope_deg", 0.0, 1.0, 89.0);
    parseBorder(requireObject(reader.required("border", "the border polygon"), "border", sourceName_));
    std::string symmetry = reader.choice("symmetry", "none", {"none", "bilateral", "biaxial", "rotational"});
    problem_.symmetry = symmetry == "bilateral"    ? SymmetryKind::Bilateral
                        : symmetry == "biaxial"    ? SymmetryKind::Biaxial
                        : symmetry == "rotational" ? SymmetryKind::Rotational
                                                   : SymmetryKind::None;
    if (reader.has("grid")) parseGrid(reader.object("grid"));
    else parseGrid(Json::object());
    parseLamp(requireObject(reader.required("lamp", "the lamp"), "lamp", sourceName_));
    warnOfFloatResolution();
    if (reader.has("material")) parseMaterial(reader.object("material"));
    if (reader.has("start")) {
      problem_.start = parseShape(reader.object("start"), "start");
    } else {
      problem_.start.kind = ShapeKind::Plane;
      problem_.start.heightMm = 0.5 * problem_.caseHeightMm;
    }
    parseTarget(requireObject(reader.required("target", "a distribution file or a shape to simulate"), "target", sourceName_));
    parseTargetGrid(reader.has("target_grid") ? reader.object("target_grid") : Json::object());
    parseSimulation(reader.has("simulation") ? reader.object("simulation") : Json::object());
    if (reader.has("optimizer")) problem_.optimizer = reader.object("optimizer");
    parseOptimizer(problem_.optimizer);
    reader.finish();
    // What the problem's own digest does not see: the files it names (existingFile listed them
    // as it read their keys), each by its key, its path as written and its bytes' digest.
    std::uint64_t inputs = kFnvOffset;
    for (const ProblemInput& input : problem_.inputs) {
      for (const std::string* part : {&input.key, &input.written, &input.digest}) {
        inputs = fnv1a(std::string_view(part->c_str(), part->size() + 1), inputs);  // (its NUL ends it: "ab", "c" is not "a", "bc")
      }
    }
    problem_.inputsDigest = hexDigest(inputs);
    return std::move(problem_);
  }

 private:
  void parseOptimizer(const Json& object) {
    ObjectReader reader(object, "optimizer", sourceName_);
    OptimizerSpec& spec = problem_.optimizerSpec;
    std::string algorithm =
        reader.choice("algorithm", "continuation", {"paper", "praxis", "sbplx", "bobyqa", "annealing", "cmaes", "lbfgs", "lm", "continuation"});
    parseOptimizerAlgorithm(algorithm, spec.algorithm);
    spec.epsilonMm = reader.positiveLength("epsilon_mm", 5.0);
    spec.stepMm = reader.positiveLength("step_mm", 2.0);
    spec.maxSteps = reader.smallInteger("max_steps", 2, 1, 10);
    spec.familyBudget = reader.integer("family_budget", 243, 1, 100000000);
    spec.verticesAdded = reader.smallInteger("vertices_added", 2, 1, 100000);
    spec.neighbours = reader.smallInteger("neighbours", 2, 1, 8);
    spec.toleranceRelative = reader.number("tolerance_relative", 0.02);
    if (!(spec.toleranceRelative >= 0.0 && spec.toleranceRelative < 1.0)) {
      // (Error_used at most this × the initial one: 1 or more ends the run at its start; the
      // message said [0, 1] of a value below 0 and refused 1.)
      throw reader.error("tolerance_relative", "must be in [0, 1) (the run ends when Error_used falls to this share of "
                                               "the initial one: 1 ends it at its start), got " +
                                                   formatGot(spec.toleranceRelative));
    }
    spec.toleranceAbsolute = reader.inRange("tolerance_absolute", 0.0, 0.0, 1e300);
    spec.maxEvaluations = reader.integer("max_evaluations", kDefaultEvaluations, 1, kUnlimitedEvaluations);
    spec.maxRays = reader.integer("max_rays", 0, 0, ~0ull >> 1);
    spec.maxEvaluationsGiven = reader.has("max_evaluations");
    setTimeBudget(spec, reader.inRange("max_seconds", 0.0, 0.0, 1e9));
    if (const std::optional<bool> value = reader.optionalBoolean("common_random_numbers")) spec.commonRandomNumbers = *value;
    spec.conicStart = reader.optionalBoolean("conic_start");
    spec.mappedStart = reader.optionalBoolean("mapped_start");
    if (const std::optional<bool> value = reader.optionalBoolean("two_stage")) {
      spec.twoStage = *value;
      spec.twoStageGiven = true;
    }
    spec.traceCorrections = reader.smallInteger("trace_corrections", 0, 0, 1000);
    if (spec.traceCorrections > 0) {
      // The rounds are a two-stage run's traced stage.
      if (reader.has("two_stage") && !spec.twoStage) {
        throw reader.error("trace_corrections", "needs two_stage true (or two_stage left out): the rounds are a two-stage run's traced stage");
      }
      spec.twoStage = true;
      spec.twoStageGiven = true;
    }
    chooseAlgorithm(spec, spec.algorithm);
    spec.seed = reader.integer("seed", problem_.simulation.seed, 0, ~0ull >> 1);
    spec.maxPassesPerLevel = reader.smallInteger("max_passes_per_level", 50, 1, 1000000);
    spec.smoothingDeg = reader.inRange("smoothing_deg", spec.smoothingDeg, 0.0, 90.0);
    if (spec.smoothingDeg > 0.0 && spec.smoothingDeg < 1.0) {
      // The schedule halves σ and ends below 1° (optimize/design.cpp): such a σ would be no smoothing.
      throw reader.error("smoothing_deg", "must be 0 (off; continuation: 20) or at least 1 (the schedule halves it and ends below 1 deg)");
    }
    spec.hopMm = reader.inRange("hop_mm", spec.hopMm, 0.0, 1e3);
    spec.scanMm = reader.inRange("scan_mm", spec.scanMm, 0.0, 1e3);
    spec.restartHops = reader.smallInteger("restart_hops", spec.restartHops, 0, 1000000);
    spec.fastLeastSquares = reader.choice("fast_search", "lm", {"lm", "cmaes"}) == "lm";
    const Json empty = Json::object();
    const Json& rays = reader.has("rays") ? reader.object("rays") : empty;
    ObjectReader raysReader(rays, "optimizer.rays", sourceName_);
    spec.raysStart = raysReader.integer("start", problem_.simulation.rays, 2, 1000000000000ull);
    spec.raysGrowth = raysReader.smallInteger("growth", 4, 2, 64);
    spec.raysMax = raysReader.integer("max", 16 * spec.raysStart, 2, 1000000000000000ull);
    if (spec.raysMax < spec.raysStart) {
      throw raysReader.error("max", "must be >= optimizer.rays.start = " + std::to_string(spec.raysStart));
    }
    raysReader.finish();
    reader.finish();
  }

  // What the photometric file's reader noticed (a TILT table not applied, a header step that
  // disagrees with the listed angles, a non-standard first line), as the problem's warnings:
  // `info` and `convert` said so, the commands that use the file as a lamp or a target did not.
  // (A file that cannot be read is refused where it is used, not here: `mesh` needs no target.)
  void noteFileWarnings(const std::filesystem::path& path) {
    const std::string name = path.string();
    try {
      for (const std::string& warning : readPhotometricFile(path).warnings)
        problem_.warnings.push_back(warning.rfind(name, 0) == 0 ? warning : name + ": " + warning);
    } catch (const InputError&) {
    }
  }

  std::filesystem::path existingFile(ObjectReader& reader, const std::string& key, const std::vector<std::string>& extensions,
                                     const std::string& what) {
    std::string text = reader.string(key, std::nullopt, what);
    if (text.empty()) throw reader.error(key, "must name a file");
    std::filesystem::path path = text;
    if (path.is_relative()) path = directory_ / path;
    std::string extension = lowerExtension(path);
    if (!extensions.empty() && std::find(extensions.begin(), extensions.end(), extension) == extensions.end()) {
      throw reader.error(key, "must be a " + joinKeys(extensions) + " file, got " + quoteForMessage(text));
    }
    std::error_code ec;
    const std::filesystem::file_status status = std::filesystem::status(path, ec);
    if (std::filesystem::is_directory(status)) throw reader.error(key, "is a directory, not a file: " + path.string());
    if (!std::filesystem::exists(status)) throw reader.error(key, "no such file: " + path.string());
    if (!std::filesystem::is_regular_file(status)) {
      // (A pipe said "no such file": the files a problem names are read more than once.)
      throw reader.error(key, "is not a regular file (a pipe, a socket or a device): the files a problem names are read more "
                              "than once, name a regular file: " + path.string());
    }
    // (Every file a problem refers to is named here: a design checkpoint records their digests.)
    problem_.inputs.push_back({reader.keyPath(key), text, path, fileDigest(path)});
    return path;
  }

  // The tracer and the meshes hold float32 coordinates: far from the origin for its size a
  // border's finest lattice cells are not resolved (a 0.001 mm square at (1000, 1000) let half
  // the lamp's light through its reflector, with no word; helper-77). Said when a float's step at
  // the farthest coordinate exceeds a thousandth of the finest cell.
  void warnOfFloatResolution() {
    const Bounds2& box = problem_.border->bounds();
    double farthest = std::max({std::abs(box.min.x), std::abs(box.max.x), std::abs(box.min.y), std::abs(box.max.y)});
    farthest = std::max({farthest, std::abs(problem_.lamp.positionMm.x), std::abs(problem_.lamp.positionMm.y),
                         problem_.caseHeightMm});
    const double floatStep = farthest * std::numeric_limits<float>::epsilon();
    const double cell = std::min(box.width() / problem_.grid.maxNx, box.depth() / problem_.grid.maxNy);
    if (!(floatStep > 1e-3 * cell)) return;
    char text[320];
    std::snprintf(text, sizeof text,
                  "the luminaire lies %.6g mm from the origin, where the tracer's float coordinates step by %.3g mm: %.3g of "
                  "the %d x %d lattice's %.3g mm cells; results lose accuracy (centre it nearer the origin)",
                  farthest, floatStep, floatStep / cell, problem_.grid.maxNx, problem_.grid.maxNy, cell);
    problem_.warnings.push_back(errorAtKey(sourceName_, "border", text).what());
  }

  void parseBorder(const Json& object) {
    ObjectReader reader(object, "border", sourceName_);
    std::string type = reader.choice("type", std::nullopt, {"rectangle", "circle", "ellipse", "polygon"});
    BorderSpec& spec = problem_.borderSpec;
    std::string failedKey;
    try {
      if (type == "rectangle") {
        reader.expect({"width_mm", "depth_mm"});
        spec.kind = BorderKind::Rectangle;
        spec.widthMm = reader.length("width_mm", std::nullopt, "width along x");
        spec.depthMm = reader.length("depth_mm", std::nullopt, "depth along y");
        problem_.border = Border::rectangle(spec.widthMm, spec.depthMm);
      } else if (type == "circle" || type == "ellipse") {
        if (type == "circle") reader.expect({"radius_mm", "segments"});
        else reader.expect({"rx_mm", "ry_mm", "segments"});
        if (type == "circle") {
          spec.kind = BorderKind::Circle;
          spec.radiusMm = reader.length("radius_mm", std::nullopt);
        } else {
          spec.kind = BorderKind::Ellipse;
          spec.rxMm = reader.length("rx_mm", std::nullopt, "semi-axis along x");
          spec.ryMm = reader.length("ry_mm", std::nullopt, "semi-axis along y");
        }
        spec.segments = reader.smallInteger("segments", 64, 3, 4096);
        problem_.border = type == "circle" ? Border::circle(spec.radiusMm, spec.segments)
                                           : Border::ellipse(spec.rxMm, spec.ryMm, spec.segments);
      } else {
        spec.kind = BorderKind::Polygon;
        const Json& points = reader.required("points_mm", "[[x, y], ...]");
        if (!points.is_array()) throw reader.error("points_mm", "must be an array of [x, y] pairs, got " + typeName(points));
        if (points.size() > 100000) throw reader.error("points_mm", "has more than 100000 points");
        for (std::size_t n = 0; n < points.size(); ++n) {
          const Json& point = points[n];
          if (!point.is_array() || point.size() != 2 || !point[0].is_number() || !point[1].is_number()) {
            throw reader.error("points_mm", "point " + std::to_string(n) + " must be [x, y] with two numbers");
          }
          if (!(std::abs(point[0].get<double>()) <= kMaxLengthMm && std::abs(point[1].get<double>()) <= kMaxLengthMm)) {
            throw reader.error("points_mm", "point " + std::to_string(n) + " must lie within " + formatNumber(kMaxLengthMm) +
                                                " mm of the origin in each coordinate");
          }
          spec.pointsMm.push_back({point[0].get<double>(), point[1].get<double>()});
        }
        failedKey = "points_mm";
        problem_.border = Border::polygon(spec.pointsMm);
        // Points flat to a ten-millionth of the border's size are dropped (the cell pieces of a
        // 100 000-point ellipse could not be triangulated: "internal error"); said, as it moves
        // nothing more than that.
        const Bounds2& box = problem_.border->bounds();
        const double tolerance = 1e-7 * std::max(box.width(), box.depth());
        const std::vector<Vec2> kept = dropNearlyCollinear(problem_.border->points(), tolerance);
        if (kept.size() < problem_.border->size()) {
          // (Dropped by their neighbours alone, the points kept may make a border that touches
          // itself where the given one did not: then the given one stays; helper-73.)
          std::optional<Border> shorter;
          try {
            shorter = Border::polygon(kept);
          } catch (const InputError&) {
          }
          if (shorter) {
            const std::size_t dropped = problem_.border->size() - kept.size();
            problem_.warnings.push_back(sourceName_ + ": key 'border.points_mm': " + std::to_string(dropped) + " of its " +
                                        std::to_string(problem_.border->size()) + " points " + (dropped == 1 ? "lies" : "lie") +
                                        " within " + formatNumber(tolerance) +
                                        " mm of the line through their neighbours: dropped (the border is the same to that)");
            problem_.border = std::move(*shorter);
          }
        }
      }
    } catch (const InputError& e) {
      if (failedKey.empty()) throw;
      throw reader.error(failedKey, std::string("the polygon ") + e.what());
    }
    reader.finish();
    problem_.border->setOrigin(sourceName_ + ": key '" + reader.keyPath(type == "polygon" ? "points_mm" : "type") + "'");
  }

  void parseGrid(const Json& object) {
    ObjectReader reader(object, "grid", sourceName_);
    GridSpec& grid = problem_.grid;
    grid.nx = reader.smallInteger("nx", 2, 1, 1024);
    grid.ny = reader.smallInteger("ny", 4, 1, 1024);
    // The finest lattice is the start doubled k times on both axes at once (resolution
    // doubling), so both maxima are the start's sizes times one power of two: by default 16
    // (k = 4, less where that passes 1024); one maximum given sets k for the other.
    auto doublingsTo = [&](const char* key, int from, const char* fromKey) {
      const int to = reader.smallInteger(key, from, 1, 1024);
      if (to < from) throw reader.error(key, std::string("must be >= ") + fromKey + " = " + std::to_string(from));
      int k = 0;
      while ((from << k) < to) ++k;
      if ((from << k) != to) {
        throw reader.error(key, std::string("must be ") + fromKey + " = " + std::to_string(from) +
                                    " doubled a whole number of times (the lattice doubles on both axes), got " +
                                    std::to_string(to));
      }
      return k;
    };
    int k = 4;
    while (k > 0 && (grid.nx << k > 1024 || grid.ny << k > 1024)) --k;
    const bool givenX = reader.has("max_nx"), givenY = reader.has("max_ny");
    if (givenX || givenY) {
      const int kx = givenX ? doublingsTo("max_nx", grid.nx, "nx") : -1;
      const int ky = givenY ? doublingsTo("max_ny", grid.ny, "ny") : -1;
      if (givenX && givenY && kx != ky) {
        throw reader.error("max_ny", "max_nx / nx = " + std::to_string(1 << kx) + " and max_ny / ny = " + std::to_string(1 << ky) +
                                         " must be equal: the lattice doubles on both axes together");
      }
      k = givenX ? kx : ky;
      const char* given = givenX ? "max_nx" : "max_ny";
      if (grid.nx << k > 1024 || grid.ny << k > 1024) {
        throw reader.error(given, "doubles the lattice " + std::to_string(k) + " times, which takes " +
                                      (givenX ? "ny = " + std::to_string(grid.ny) : "nx = " + std::to_string(grid.nx)) +
                                      " past 1024");
      }
    }
    grid.maxNx = grid.nx << k;
    grid.maxNy = grid.ny << k;
    // The paper's split by default: mirrored cells made coarse paper-A's unseen targets harder to
    // find (README "grid and symmetry").
    grid.mirroredCells = reader.choice("tessellation", "paper", {"paper", "mirrored"}) == "mirrored";
    if (grid.mirroredCells && problem_.symmetry != SymmetryKind::Bilateral && problem_.symmetry != SymmetryKind::Biaxial) {
      throw reader.error("tessellation", std::string("\"mirrored\" mirrors the cells about the symmetry's axes, so it needs symmetry "
                                                     "\"bilateral\" or \"biaxial\", not \"") +
                                             symmetryKindName(problem_.symmetry) + "\"");
    }
    reader.finish();
  }

  void parseLamp(const Json& object) {
    ObjectReader reader(object, "lamp", sourceName_);
    LampSpec& lamp = problem_.lamp;
    lamp.positionMm = reader.vec3("position_mm", "[x, y, z] in mm");
    // Absent: 1000 lm for an isotropic lamp, a measured distribution's own flux (0 here; see
    // lampFromProblem) — a file's candela as measured, not scaled to 1000 lm.
    const bool measured = reader.has("distribution") &&
                          !(object.at("distribution").is_string() && object.at("distribution").get<std::string>() == "isotropic");
    lamp.fluxLm = measured && !reader.has("flux_lm") ? 0.0 : reader.positive("flux_lm", 1000.0);
    // (A stadium floodlight emits a few 1e5 lm; 1e300 overflowed the intensities.)
    if (lamp.fluxLm > kMaxFluxLm) {
      throw reader.error("flux_lm", "must be at most " + formatNumber(kMaxFluxLm) + " lm, got " + formatGot(lamp.fluxLm));
    }
    lamp.radiusMm = reader.number("radius_mm", 0.0);
    if (lamp.radiusMm < 0.0) throw reader.error("radius_mm", "must be >= 0, got " + formatGot(lamp.radiusMm));
    if (lamp.radiusMm > kMaxLengthMm) {
      throw reader.error("radius_mm", "must be at most " + formatNumber(kMaxLengthMm) + " mm, got " + formatGot(lamp.radiusMm));
    }
    if (reader.has("distribution")) {
      const Json& value = object.at("distribution");
      if (value.is_string() && value.get<std::string>() == "isotropic") {
        lamp.isotropic = true;
      } else {
        lamp.isotropic = false;
        lamp.distributionFile = existingFile(reader, "distribution", {".cgamma", ".ies", ".ldt"}, "isotropic or a file");
        noteFileWarnings(lamp.distributionFile);
      }
    }
    // Inside the case box: the border's bounding box × [0, case height], sphere included.
    const Bounds2& box = problem_.border->bounds();
    Vec3 p = lamp.positionMm;
    double r = lamp.radiusMm;
    if (p.x - r < box.min.x || p.x + r > box.max.x || p.y - r < box.min.y || p.y + r > box.max.y || p.z - r < 0.0 ||
        p.z + r > problem_.caseHeightMm) {
      char buffer[240];
      std::snprintf(buffer, sizeof buffer, "the lamp (radius %.6g mm) must lie inside the case box x %.6g..%.6g, y %.6g..%.6g, z 0..%.6g mm",
                    r, box.min.x, box.max.x, box.min.y, box.max.y, problem_.caseHeightMm);
      // (A centre inside the box and a sphere that is not: the radius is what to change; the
      // message named the position; helper-77.)
      const bool centreInside = p.x >= box.min.x && p.x <= box.max.x && p.y >= box.min.y && p.y <= box.max.y && p.z >= 0.0 &&
                                p.z <= problem_.caseHeightMm;
      throw reader.error(centreInside && r > 0.0 ? "radius_mm" : "position_mm",
                         std::string(buffer) + (centreInside && r > 0.0 ? ", its sphere included" : ""));
    }
    if (!problem_.border->contains(Vec2(p))) {
      problem_.warnings.push_back(errorAtKey(sourceName_, "lamp.position_mm", "the lamp is outside the border polygon (seen from above)").what());
    }
    reader.finish();
  }

  void parseMaterial(const Json& object) {
    ObjectReader reader(object, "material", sourceName_);
    MaterialSpec& material = problem_.material;
    std::string type = reader.choice("type", std::nullopt, {"mirror", "phong"});
    if (type == "mirror") {
      material.kind = MaterialKind::Mirror;
      material.reflectance = reader.inRange("reflectance", 0.95, 0.0, 1.0);
    } else {
      material.kind = MaterialKind::Phong;
      material.diffuse = reader.inRange("diffuse", 0.0, 0.0, 1.0);
      material.specular = reader.inRange("specular", 0.95, 0.0, 1.0);
      material.exponent = reader.positive("exponent", 500.0);
      // Past about 1e17 the lobe's sampling rounds to the mirror direction and its weight to 0 / 0.
      if (material.exponent > kMaxPhongExponent) {
        throw reader.error("exponent", "must be at most " + formatNumber(kMaxPhongExponent) +
                                           " (a lobe that narrow is a mirror: use type mirror), got " + formatGot(material.exponent));
      }
      if (material.diffuse + material.specular > 1.0 + 1e-12) {
        throw reader.error("specular", "diffuse + specular must be <= 1 (the rest is absorbed), got " +
                                           formatNumber(material.diffuse + material.specular));
      }
    }
    reader.finish();
  }

  ShapeSpec parseShape(const Json& object, const std::string& path) {
    ObjectReader reader(object, path, sourceName_);
    ShapeSpec shape;
    std::string kind = reader.choice("shape", std::nullopt, {"plane", "paraboloid", "ellipsoid", "sphere", "trough", "heights", "mesh"});
    if (kind == "plane") {
      reader.expect({"height_mm"});
      shape.kind = ShapeKind::Plane;
      shape.heightMm = reader.coordinate("height_mm", std::nullopt, "the plane's height in mm");
    } else if (kind == "paraboloid") {
      reader.expect({"focus_mm", "focal_length_mm"});
      shape.kind = ShapeKind::Paraboloid;
      shape.focusMm = reader.vec3("focus_mm", "[x, y, z] in mm");
      shape.focalLengthMm = reader.length("focal_length_mm", std::nullopt);
    } else if (kind == "sphere") {
      reader.expect({"centre_mm", "radius_mm"});
      shape.kind = ShapeKind::Sphere;
      shape.centreMm = reader.vec3("centre_mm", "[x, y, z] in mm");
      shape.radiusMm = reader.length("radius_mm", std::nullopt);
    } else if (kind == "ellipsoid") {
      reader.expect({"centre_mm", "semi_axes_mm"});
      shape.kind = ShapeKind::Ellipsoid;
      shape.centreMm = reader.vec3("centre_mm", "[x, y, z] in mm");
      shape.semiAxesMm = reader.vec3("semi_axes_mm", "[a, b, c] in mm");
      // Lengths, in the range every length keeps (0.0001 mm was taken).
      for (int c = 0; c < 3; ++c) {
        if (!(shape.semiAxesMm[c] >= kMinLengthMm && shape.semiAxesMm[c] <= kMaxLengthMm)) {
          throw reader.error("semi_axes_mm", "each semi-axis must be in [" + formatNumber(kMinLengthMm) + ", " +
                                                 formatNumber(kMaxLengthMm) + "] mm, got " + formatGot(shape.semiAxesMm[c]));
        }
      }
    } else if (kind == "trough") {
      reader.expect({"axis", "radius_mm", "axis_height_mm", "offset_mm"});
      shape.kind = ShapeKind::Trough;
      shape.axis = reader.choice("axis", std::nullopt, {"x", "y"})[0];
      shape.radiusMm = reader.length("radius_mm", std::nullopt);
      shape.axisHeightMm = reader.coordinate("axis_height_mm", std::nullopt, "z of the cylinder's axis in mm");
      shape.offsetMm = reader.coordinate("offset_mm", 0.0);
    } else if (kind == "heights") {
      shape.kind = ShapeKind::Heights;
      shape.file = existingFile(reader, "file", {".csv"}, "a heights CSV");
    } else {
      shape.kind = ShapeKind::Mesh;
      shape.file = existingFile(reader, "file", {".obj", ".ply", ".stl"}, "an OBJ, PLY or STL mesh");
    }
    reader.finish();
    return shape;
  }

  void parseTarget(const Json& object) {
    ObjectReader reader(object, "target", sourceName_);
    TargetSpec& target = problem_.target;
    bool hasFile = reader.has("file"), hasShape = reader.has("shape");
    if (hasFile == hasShape) {
      throw errorAtKey(sourceName_, "target", hasFile ? "give either 'file' or 'shape', not both" : "needs 'file' (a distribution) or 'shape' (a reflector to simulate)");
    }
    if (hasFile) {
      target.fromFile = true;
      target.file = existingFile(reader, "file", {".cgamma", ".ies", ".ldt"}, "a distribution file");
      noteFileWarnings(target.file);
    } else {
      target.fromFile = false;
      target.shape = parseShape(reader.object("shape"), "target.shape");
      target.rays = reader.integer("rays", 1000000, 1, 1000000000000ull);
      target.seed = reader.integer("seed", 1, 0, ~0ull >> 1);
    }
    reader.finish();
  }

  void parseTargetGrid(const Json& object) {
    ObjectReader reader(object, "target_grid", sourceName_);
    TargetGridSpec& grid = problem_.targetGrid;
    grid.cCount = reader.smallInteger("c_count", 34, 1, 3600);
    grid.gammaCount = reader.smallInteger("gamma_count", 25, 2, 1801);
    // Every evaluator and simulator of a design holds several arrays per cell (about 4.6 KB a
    // cell in all): a 3600 × 1801 grid grew past 24 GB.
    if (grid.cCount * grid.gammaCount > kMaxTargetCells) {
      throw reader.error(reader.has("gamma_count") ? "gamma_count" : "c_count",
                         "c_count x gamma_count = " + std::to_string(grid.cCount) + " x " + std::to_string(grid.gammaCount) +
                             " cells; at most " + std::to_string(kMaxTargetCells) + " (a 1 degree grid, 360 x 181)");
    }
    grid.gammaMaxDeg = reader.number("gamma_max_deg", 90.0);
    if (!(grid.gammaMaxDeg > 0.0 && grid.gammaMaxDeg <= 180.0)) {
      throw reader.error("gamma_max_deg", "must be in (0, 180], got " + formatGot(grid.gammaMaxDeg));
    }
    // (1e-5 gave cells of no solid angle: NaN far fields, a NaN file written with exit 0; the
    // finest grid the counts allow elsewhere has 0.1 deg steps.)
    const double minimumMaxDeg = kMinGammaStepDeg * static_cast<double>(grid.gammaCount - 1);
    if (grid.gammaMaxDeg < minimumMaxDeg) {
      throw reader.error("gamma_max_deg", "must be at least " + formatGot(minimumMaxDeg) + " with gamma_count " +
                                              std::to_string(grid.gammaCount) + " (gamma steps of at least " +
                                              formatGot(kMinGammaStepDeg) + " deg), got " + formatGot(grid.gammaMaxDeg));
    }
    reader.finish();
  }

  void parseSimulation(const Json& object) {
    ObjectReader reader(object, "simulation", sourceName_);
    SimulationSpec& simulation = problem_.simulation;
    simulation.method = reader.choice("method", "trace", {"trace", "fast"}) == "fast" ? SimulationMethod::Fast : SimulationMethod::Trace;
    simulation.rays = reader.integer("rays", 200000, 1, 1000000000000ull);
    simulation.maxBounces = reader.smallInteger("max_bounces", 50, 1, 10000);
    simulation.fastBounces = reader.smallInteger("fast_bounces", 0, 0, 1000);
    if (const std::optional<bool> value = reader.optionalBoolean("fast_pole_disc")) simulation.fastPoleDisc = *value;
    // (At most 64 sub-triangles a side whatever the value: FastOptions::kMaxSplit.)
    if (reader.has("fast_subtriangle_deg")) simulation.fastSubtriangleDeg = reader.inRange("fast_subtriangle_deg", 0.0, 0.1, 90.0);
    if (const std::optional<bool> value = reader.optionalBoolean("fast_rotational_average")) {
      simulation.fastRotationalAverage = *value;
      if (simulation.fastRotationalAverage && !roundAboutLamp(problem_)) {
        throw reader.error("fast_rotational_average",
                           "needs a round luminaire: symmetry \"rotational\", a circle border (or an ellipse with equal "
                           "radii) and the lamp on its axis");
      }
    }
    simulation.seed = reader.integer("seed", 1, 0, ~0ull >> 1);
    simulation.batches = reader.smallInteger("batches", 10, 2, 100000);  // (the bars need two)
    if (static_cast<std::uint64_t>(simulation.batches) > simulation.rays) {
      throw reader.error("batches", "must be <= rays = " + std::to_string(simulation.rays));
    }
    // Each batch keeps a far field of its own in every trace (100 000 batches on a 1 degree grid
    // asked for tens of GB and ended in "internal error: std::bad_alloc").
    const std::uint64_t cells = static_cast<std::uint64_t>(problem_.targetGrid.cCount) * problem_.targetGrid.gammaCount;
    if (static_cast<std::uint64_t>(simulation.batches) * cells > kMaxBatchCells) {
      throw reader.error("batches", std::to_string(simulation.batches) + " batches x " + std::to_string(cells) +
                                        " target_grid cells: at most " + std::to_string(kMaxBatchCells) +
                                        " (each batch keeps a far field of its own): fewer batches or a coarser grid");
    }
    reader.finish();
  }

  std::string sourceName_;
  std::filesystem::path directory_;
  Problem problem_;
};

}  // namespace

// Continuation traces from a fast stage's design unless told otherwise: its traced passes alone
// (CMA-ES) gain far less in the same time (README, Inverse design).
void chooseAlgorithm(OptimizerSpec& spec, OptimizerAlgorithm algorithm) {
  spec.algorithm = algorithm;
  if (!spec.twoStageGiven) spec.twoStage = algorithm == OptimizerAlgorithm::Continuation;
}

const char* optimizerAlgorithmName(OptimizerAlgorithm algorithm) {
  switch (algorithm) {
    case OptimizerAlgorithm::Paper: return "paper";
    case OptimizerAlgorithm::Praxis: return "praxis";
    case OptimizerAlgorithm::Sbplx: return "sbplx";
    case OptimizerAlgorithm::Bobyqa: return "bobyqa";
    case OptimizerAlgorithm::Annealing: return "annealing";
    case OptimizerAlgorithm::Cmaes: return "cmaes";
    case OptimizerAlgorithm::Lbfgs: return "lbfgs";
    case OptimizerAlgorithm::Lm: return "lm";
    case OptimizerAlgorithm::Continuation: return "continuation";
  }
  return "paper";
}

void setTimeBudget(OptimizerSpec& spec, double seconds) {
  spec.maxSeconds = seconds;
  if (!spec.maxEvaluationsGiven) spec.maxEvaluations = seconds > 0.0 ? kUnlimitedEvaluations : kDefaultEvaluations;
}

bool parseOptimizerAlgorithm(const std::string& name, OptimizerAlgorithm& algorithm) {
  for (OptimizerAlgorithm candidate : {OptimizerAlgorithm::Paper, OptimizerAlgorithm::Praxis, OptimizerAlgorithm::Sbplx,
                                       OptimizerAlgorithm::Bobyqa, OptimizerAlgorithm::Annealing, OptimizerAlgorithm::Cmaes,
                                       OptimizerAlgorithm::Lbfgs, OptimizerAlgorithm::Lm, OptimizerAlgorithm::Continuation}) {
    if (name == optimizerAlgorithmName(candidate)) {
      algorithm = candidate;
      return true;
    }
  }
  return false;
}

Json::parser_callback_t strictJsonCallback(const std::string& source, int maxDepth, const std::string& tooDeep) {
  // The open objects and arrays, each with its name (the key that opened it; an array's for what
  // lies inside an array) and, for an object, its keys so far. Shared: the parser copies its
  // callback.
  struct Open {
    bool array = false;
    std::string name;
    std::vector<std::string> keys;
  };
  struct State {
    std::vector<Open> open;
    std::string lastKey;
  };
  auto state = std::make_shared<State>();
  return [state, source, maxDepth, tooDeep](int depth, Json::parse_event_t event, Json& parsed) {
    if (depth > maxDepth) {
      throw errorInFile(source, "is nested deeper than " + std::to_string(maxDepth) + " levels of objects and arrays: " + tooDeep);
    }
    State& s = *state;
    if (event == Json::parse_event_t::object_start || event == Json::parse_event_t::array_start) {
      std::string name = s.open.empty() ? std::string() : s.open.back().array ? s.open.back().name : s.lastKey;
      s.open.push_back({event == Json::parse_event_t::array_start, std::move(name), {}});
    } else if (event == Json::parse_event_t::object_end || event == Json::parse_event_t::array_end) {
      if (!s.open.empty()) s.open.pop_back();
    } else if (event == Json::parse_event_t::key && !s.open.empty()) {
      s.lastKey = parsed.get<std::string>();
      std::vector<std::string>& keys = s.open.back().keys;
      if (std::find(keys.begin(), keys.end(), s.lastKey) != keys.end()) {
        std::string path;
        for (std::size_t k = 1; k < s.open.size(); ++k) {
          if (!s.open[k].array && !s.open[k].name.empty()) path += s.open[k].name + ".";
        }
        throw errorAtKey(source, path + s.lastKey, "appears twice in one object (JSON would keep the last silently)");
      }
      keys.push_back(s.lastKey);
    }
    return true;
  };
}

InputError jsonParseError(const nlohmann::json::parse_error& error, const std::string& text, const std::string& source) {
  // nlohmann reports a byte offset; name the line.
  const std::size_t offset = std::min<std::size_t>(error.byte, text.size());
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(offset), '\n'));
  const std::string what = error.what();
  const auto colon = what.find("syntax error");
  return errorAtLine(source, line, "invalid JSON: " + (colon == std::string::npos ? what : what.substr(colon)));
}

Problem parseProblem(const std::string& text, const std::filesystem::path& source, const std::filesystem::path& directory) {
  return Parser(source, directory).parse(text);
}

bool roundAboutLamp(const Problem& problem) {
  if (problem.symmetry != SymmetryKind::Rotational || !problem.border) return false;
  const BorderSpec& spec = problem.borderSpec;
  const bool round = spec.kind == BorderKind::Circle || (spec.kind == BorderKind::Ellipse && spec.rxMm == spec.ryMm);
  if (!round) return false;
  const Vec2 axis(problem.lamp.positionMm.x, problem.lamp.positionMm.y);
  const std::vector<Vec2>& points = problem.border->points();
  if (points.empty()) return false;
  const double radius = glm::length(points.front() - axis);
  if (!(radius > 0.0)) return false;
  for (const Vec2& point : points) {
    if (std::abs(glm::length(point - axis) - radius) > 1e-6 * radius) return false;
  }
  return true;
}

Problem loadProblem(const std::filesystem::path& path) {
  std::string text = readFile(path, 16u << 20);
  std::filesystem::path directory = path.parent_path();
  if (directory.empty()) directory = ".";
  return parseProblem(text, path, directory);
}

}  // namespace reflector
