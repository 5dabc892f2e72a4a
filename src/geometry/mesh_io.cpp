#include "geometry/mesh_io.h"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/file_io.h"
#include "core/text_scanner.h"
#include "geometry/open_mesh_type.h"

namespace reflector {

namespace {
constexpr std::size_t kMaxMeshFileBytes = std::size_t{1} << 30;
}  // namespace

namespace {

// OpenMesh's readers are lenient where a user's file is wrong: a PLY header without end_header
// or a binary STL whose count outruns the file loop for ever, a PLY count of -24 allocates
// without bound, an OBJ vertex line of "v nan" or a face index past the vertices is dropped
// without a word and every later index shifts. The checks below read the structure first and
// name the defect and its line; OpenMesh then reads a file that holds what it says.

std::vector<std::string> splitLines(const std::string& text) {
  std::vector<std::string> lines;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    if (end == text.size()) break;
    start = end + 1;
  }
  return lines;
}

std::vector<std::string> tokens(const std::string& line) {
  std::vector<std::string> result;
  std::istringstream in(line);
  std::string token;
  while (in >> token) result.push_back(token);
  return result;
}

bool finiteNumber(const std::string& token) {
  double value = 0;
  // (from_chars takes no leading '+', which some exporters write.)
  const char* begin = token.data() + (token.size() > 1 && token[0] == '+' ? 1 : 0);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(begin, end, value);
  return ec == std::errc() && ptr == end && std::isfinite(value);
}

// A whole number token in [0, limit].
bool count(const std::string& token, std::uint64_t limit, std::uint64_t& value) {
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, value);
  return ec == std::errc() && ptr == end && value <= limit;
}

// What a file announces, to compare with what OpenMesh read (0: unknown).
struct FileCounts {
  std::uint64_t vertices = 0, triangles = 0;
};

FileCounts checkObj(const std::string& path, const std::string& content) {
  const std::vector<std::string> lines = splitLines(content);
  std::int64_t vertices = 0;
  struct Face {
    int line;
    std::vector<std::int64_t> indices;
  };
  std::vector<Face> faces;
  for (std::size_t l = 0; l < lines.size(); ++l) {
    const int line = static_cast<int>(l) + 1;
    const std::vector<std::string> t = tokens(lines[l]);
    if (t.empty()) continue;
    if (t[0] == "v") {
      if (t.size() < 4) throw errorAtLine(path, line, "a vertex needs three coordinates");
      for (std::size_t k = 1; k < 4; ++k) {
        if (!finiteNumber(t[k])) throw errorAtLine(path, line, "vertex coordinate '" + t[k] + "' is no finite number");
      }
      ++vertices;
    } else if (t[0] == "f") {
      if (t.size() < 4) throw errorAtLine(path, line, "a face needs at least three corners");
      Face face{line, {}};
      for (std::size_t k = 1; k < t.size(); ++k) {
        const std::string index = t[k].substr(0, t[k].find('/'));
        std::int64_t value = 0;
        const char* end = index.data() + index.size();
        const auto [ptr, ec] = std::from_chars(index.data(), end, value);
        if (ec != std::errc() || ptr != end || value == 0) {
          throw errorAtLine(path, line, "face corner '" + t[k] + "' is no vertex index (1, 2, ... or -1, -2, ...)");
        }
        // Negative indices count back from the vertices read so far.
        face.indices.push_back(value < 0 ? vertices + value + 1 : value);
        if (value < 0 && face.indices.back() < 1) {
          throw errorAtLine(path, line, "face corner " + index + " reaches before the first vertex");
        }
      }
      faces.push_back(std::move(face));
    }
  }
  FileCounts counts;
  counts.vertices = static_cast<std::uint64_t>(vertices);
  for (const Face& face : faces) {
    for (std::int64_t index : face.indices) {
      if (index > vertices) {
        throw errorAtLine(path, face.line, "face corner " + std::to_string(index) + " is past the file's " +
                                               std::to_string(vertices) + " vertices");
      }
    }
    counts.triangles += face.indices.size() - 2;  // a polygon of n corners is triangulated into n − 2
  }
  return counts;
}

FileCounts checkPly(const std::string& path, const std::string& content) {
  const std::size_t headerEnd = content.find("end_header");
  if (content.rfind("ply", 0) != 0) throw errorAtLine(path, 1, "a PLY file starts with 'ply'");
  if (headerEnd == std::string::npos) throw errorInFile(path, "the PLY header has no 'end_header'");
  const std::vector<std::string> header = splitLines(content.substr(0, headerEnd));
  bool ascii = false;
  // Elements with their counts, the bytes of their scalar properties and their list properties'
  // (count size, index size), for the least size a binary body can have.
  struct Element {
    std::string name;
    std::uint64_t count = 0;
    std::uint64_t minimumBytes = 0;
  };
  std::vector<Element> elements;
  auto typeBytes = [](const std::string& type) -> std::uint64_t {
    if (type == "char" || type == "uchar" || type == "int8" || type == "uint8") return 1;
    if (type == "short" || type == "ushort" || type == "int16" || type == "uint16") return 2;
    if (type == "int" || type == "uint" || type == "float" || type == "int32" || type == "uint32" || type == "float32") return 4;
    if (type == "double" || type == "float64") return 8;
    return 0;
  };
  constexpr std::uint64_t kMaxCount = std::uint64_t{1} << 31;
  for (std::size_t l = 0; l < header.size(); ++l) {
    const int line = static_cast<int>(l) + 1;
    const std::vector<std::string> t = tokens(header[l]);
    if (t.empty()) continue;
    if (t[0] == "format") {
      if (t.size() < 2) throw errorAtLine(path, line, "'format' needs ascii, binary_little_endian or binary_big_endian");
      ascii = t[1] == "ascii";
      if (!ascii && t[1] != "binary_little_endian" && t[1] != "binary_big_endian") {
        throw errorAtLine(path, line, "unknown PLY format '" + t[1] + "'");
      }
    } else if (t[0] == "element") {
      std::uint64_t n = 0;
      if (t.size() != 3 || !count(t[2], kMaxCount, n)) {
        throw errorAtLine(path, line, "'element' needs a name and a count in [0, 2^31]");
      }
      elements.push_back({t[1], n, 0});
    } else if (t[0] == "property") {
      if (elements.empty()) throw errorAtLine(path, line, "a property before any element");
      std::uint64_t bytes = 0;
      if (t.size() >= 5 && t[1] == "list") {
        // A face's list: its count and at least three indices.
        bytes = typeBytes(t[2]) + 3 * typeBytes(t[3]);
        if (typeBytes(t[2]) == 0 || typeBytes(t[3]) == 0) throw errorAtLine(path, line, "unknown PLY property type");
      } else if (t.size() == 3) {
        bytes = typeBytes(t[1]);
        if (bytes == 0) throw errorAtLine(path, line, "unknown PLY property type '" + t[1] + "'");
      } else {
        throw errorAtLine(path, line, "a property needs a type and a name");
      }
      elements.back().minimumBytes += bytes;
    }
  }
  std::size_t bodyStart = content.find('\n', headerEnd);
  bodyStart = bodyStart == std::string::npos ? content.size() : bodyStart + 1;
  const std::uint64_t bodyBytes = content.size() - bodyStart;
  if (ascii) {
    // One element a line: the body must hold at least as many non-empty lines as the counts say.
    std::uint64_t needed = 0, present = 0;
    for (const Element& element : elements) needed += element.count;
    for (const std::string& line : splitLines(content.substr(bodyStart))) present += !tokens(line).empty();
    if (present < needed) {
      throw errorInFile(path, "the PLY header announces " + std::to_string(needed) + " element lines, the file holds " +
                                  std::to_string(present) + " (truncated?)");
    }
  } else {
    std::uint64_t needed = 0;
    for (const Element& element : elements) needed += element.count * element.minimumBytes;
    if (needed > bodyBytes) {
      throw errorInFile(path, "the PLY header announces at least " + std::to_string(needed) + " bytes of elements, the file holds " +
                                  std::to_string(bodyBytes) + " (truncated?)");
    }
  }
  FileCounts counts;
  for (const Element& element : elements) {
    if (element.name == "vertex") counts.vertices = element.count;
  }
  return counts;
}

void checkStl(const std::string& path, const std::string& content, bool ascii) {
  if (ascii) {
    const std::vector<std::string> lines = splitLines(content);
    std::uint64_t facets = 0, vertices = 0;
    bool ended = false;
    for (std::size_t l = 0; l < lines.size(); ++l) {
      const int line = static_cast<int>(l) + 1;
      const std::vector<std::string> t = tokens(lines[l]);
      if (t.empty()) continue;
      if (t[0] == "facet") {
        ++facets;
      } else if (t[0] == "vertex") {
        if (t.size() != 4 || !finiteNumber(t[1]) || !finiteNumber(t[2]) || !finiteNumber(t[3])) {
          throw errorAtLine(path, line, "a vertex needs three finite coordinates");
        }
        ++vertices;
      } else if (t[0] == "endsolid") {
        ended = true;
      }
    }
    if (!ended) throw errorInFile(path, "the ASCII STL has no 'endsolid' (truncated?)");
    if (vertices != 3 * facets) {
      throw errorInFile(path, "the ASCII STL has " + std::to_string(facets) + " facets but " + std::to_string(vertices) +
                                  " vertices (three a facet)");
    }
    return;
  }
  // Binary: an 80-byte header, a 32-bit count, 50 bytes a triangle.
  if (content.size() < 84) throw errorInFile(path, "is neither an ASCII STL ('solid' ... 'facet') nor a binary one (84 bytes at least)");
  std::uint32_t triangles = 0;
  std::memcpy(&triangles, content.data() + 80, 4);  // little-endian, as the machines this runs on
  const std::uint64_t needed = 84 + 50 * std::uint64_t{triangles};
  if (needed > content.size()) {
    throw errorInFile(path, "the binary STL announces " + std::to_string(triangles) + " triangles (" + std::to_string(needed) +
                                " bytes), the file holds " + std::to_string(content.size()) + " bytes");
  }
}

}  // namespace

bool isMeshExtension(const std::filesystem::path& path) {
  std::string extension = lowerExtension(path);
  return extension == ".obj" || extension == ".ply" || extension == ".stl";
}

void writeMesh(const std::filesystem::path& path, const TriangleMesh& mesh) {
  if (!isMeshExtension(path)) {
    throw errorInFile(path.string(), "unknown mesh format " + quoteForMessage(lowerExtension(path)) + " (use .obj, .ply or .stl)");
  }
  silenceOpenMeshErrors();
  std::ostringstream out;
  std::string extension = lowerExtension(path);
  // STL binary: a fifth of the ASCII's size (525 MB for a 1024 × 1024 lattice), the same float32
  // vertices, and what CAM and slicers read first.
  OpenMesh::IO::Options options = OpenMesh::IO::Options::Default;
  if (extension == ".stl") options += OpenMesh::IO::Options::Binary;
  // The files hold float32 vertices: each height rounded toward 0, so that a surface inside the
  // case [0, H] stays inside it as written (to nearest, a height clamped at 59.7 mm was written
  // 59.70000076 and `info --case-height 59.7` found it above the case).
  OpenMeshType written = mesh.impl().mesh;
  for (auto vertex : written.vertices()) {
    auto point = written.point(vertex);
    float z = static_cast<float>(point[2]);
    if (std::abs(static_cast<double>(z)) > std::abs(point[2])) z = std::nextafter(z, 0.0f);
    point[2] = static_cast<double>(z);
    written.set_point(vertex, point);
  }
  if (!OpenMesh::IO::write_mesh(written, out, extension, options, 17)) {
    throw errorInFile(path.string(), "OpenMesh could not write the mesh");
  }
  // The units, in each format's own place for a note (a shop reading the file cannot guess them:
  // OBJ, PLY and STL carry none). Readers skip them.
  std::string text = out.str();
  constexpr const char* kUnits = "reflector: millimetres, z up, the border at z = 0";
  if (extension == ".obj") {
    text = std::string("# ") + kUnits + "\n" + text;
  } else if (extension == ".ply") {
    const std::size_t format = text.find("\nformat ");
    const std::size_t after = format == std::string::npos ? std::string::npos : text.find('\n', format + 1);
    if (after != std::string::npos) text.insert(after + 1, std::string("comment ") + kUnits + "\n");
  } else if (text.size() >= 80) {
    // Binary STL: the 80-byte header (it must not begin with "solid", which says ASCII).
    std::string header(kUnits);
    header.resize(80, ' ');
    text.replace(0, 80, header);
  }
  writeFileAtomic(path, text);
}

TriangleMesh readMesh(const std::filesystem::path& path, std::vector<std::string>* warnings, std::size_t* fileVertexCount) {
  if (!isMeshExtension(path)) {
    throw errorInFile(path.string(), "unknown mesh format " + quoteForMessage(lowerExtension(path)) + " (use .obj, .ply or .stl)");
  }
  // Up to 1 GiB: an ASCII STL of a 1024 × 1024 lattice (another tool's, or this one's before it
  // wrote binary) is about 525 MB (2 M facets), and the 64 MiB every other input has refused
  // ASCII STLs from 430 × 430 on.
  std::string content = readFile(path, kMaxMeshFileBytes);
  silenceOpenMeshErrors();
  TriangleMesh result;
  std::string extension = lowerExtension(path);
  std::istringstream in(content);
  OpenMesh::IO::Options options = OpenMesh::IO::Options::Default;
  // STL: ASCII when it starts with "solid" and has "facet", otherwise binary.
  const bool asciiStl = content.rfind("solid", 0) == 0 && content.find("facet") != std::string::npos;
  if (extension == ".stl" && !asciiStl) options += OpenMesh::IO::Options::Binary;
  if (extension == ".ply" && content.find("format binary") != std::string::npos) options += OpenMesh::IO::Options::Binary;
  // Text formats that are not text, and an STL that is text but no ASCII STL (an OBJ renamed
  // ".stl" was "the binary STL announces 858595376 triangles"; a binary file as ".obj" "has no
  // faces"; helper-72).
  if ((extension == ".obj" || (extension == ".ply" && content.rfind("ply", 0) != 0)) && looksBinary(content)) {
    throw errorInFile(path.string(), "binary data, not an " + std::string(extension == ".obj" ? "OBJ" : "ASCII PLY") + " text file");
  }
  if (extension == ".stl" && !asciiStl && content.rfind("solid", 0) != 0 && !looksBinary(content.substr(0, 4096)) &&
      (content.find("\nv ") != std::string::npos || content.rfind("v ", 0) == 0)) {
    throw errorInFile(path.string(), "is text with OBJ vertex lines ('v x y z'), not an STL: name it .obj");
  }
  FileCounts announced;
  if (extension == ".obj") announced = checkObj(path.string(), content);
  if (extension == ".ply") announced = checkPly(path.string(), content);
  if (extension == ".stl") checkStl(path.string(), content, asciiStl);
  OpenMeshType& mesh = result.impl().mesh;
  if (!OpenMesh::IO::read_mesh(mesh, in, extension, options)) throw errorInFile(path.string(), "not a readable mesh");
  // (OpenMesh drops a face with a repeated vertex, "f 1 1 1": said as "has no faces".)
  if (mesh.n_faces() == 0) throw errorInFile(path.string(), "has no faces (none with three distinct vertices)");
  for (auto v : mesh.vertices()) {
    const auto& p = mesh.point(v);
    if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
      throw errorInFile(path.string(), "has a non-finite vertex coordinate (vertex " + std::to_string(v.idx()) + ")");
    }
  }
  if (warnings) {
    if (announced.vertices > 0 && mesh.n_vertices() > announced.vertices) {
      warnings->push_back(path.string() + ": some faces meet along an edge of three or more faces, or run an edge the way its "
                          "neighbour does; OpenMesh kept them by splitting " +
                          std::to_string(mesh.n_vertices() - announced.vertices) +
                          " vertices");
    }
    if (announced.triangles > 0 && mesh.n_faces() < announced.triangles) {
      warnings->push_back(path.string() + ": " + std::to_string(announced.triangles - mesh.n_faces()) + " of its " +
                          std::to_string(announced.triangles) + " triangles were dropped (a corner repeated: no area)");
    }
  }
  if (fileVertexCount) *fileVertexCount = static_cast<std::size_t>(std::min<std::uint64_t>(announced.vertices, mesh.n_vertices()));
  // Read meshes carry no lattice.
  for (auto v : mesh.vertices()) mesh.property(result.impl().latticeIndex, v) = -1;
  mesh.update_face_normals();
  return result;
}

FileMesh fileMesh(const TriangleMesh& mesh, std::size_t fileVertexCount) {
  const std::vector<Vec3> positions = mesh.positions();
  const std::size_t kept = std::min(fileVertexCount, positions.size());
  // The file vertex each mesh vertex stands for: itself below `kept`, else the first vertex at
  // its exact position that stands for itself (a copy with no original keeps its own).
  auto key = [](const Vec3& p) { return std::array<double, 3>{p.x, p.y, p.z}; };
  std::map<std::array<double, 3>, unsigned> first;
  std::vector<unsigned> standsFor(positions.size());
  for (std::size_t v = 0; v < kept; ++v) {
    standsFor[v] = static_cast<unsigned>(v);
    first.emplace(key(positions[v]), static_cast<unsigned>(v));
  }
  for (std::size_t v = kept; v < positions.size(); ++v) {
    auto [it, inserted] = first.emplace(key(positions[v]), static_cast<unsigned>(v));
    standsFor[v] = inserted ? static_cast<unsigned>(v) : it->second;
  }
  // Renumber the vertices that stand for themselves, in order.
  FileMesh result;
  std::vector<unsigned> index(positions.size(), 0);
  for (std::size_t v = 0; v < positions.size(); ++v) {
    if (standsFor[v] != v) continue;
    index[v] = static_cast<unsigned>(result.positions.size());
    result.positions.push_back(positions[v]);
  }
  for (auto triangle : mesh.triangles()) {
    for (unsigned& corner : triangle) corner = index[standsFor[corner]];
    result.triangles.push_back(triangle);
  }
  return result;
}

}  // namespace reflector
