#include "geometry/mesh_io.h"

#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <fstream>

#include "core/error.h"
#include "core/file_io.h"
#include "geometry/reflector_surface.h"
#include "test_support.h"

using namespace reflector;

TEST_CASE("OBJ -> mesh -> OBJ round trip gives the same file; PLY and STL reload with the same geometry") {
  auto dir = test::freshTempDir("mesh-io");
  Lattice lattice(Border::circle(100, 40), 6, 6);
  ReflectorSurface surface(lattice);
  std::vector<double> heights(lattice.pointCount());
  for (std::size_t i = 0; i < heights.size(); ++i) heights[i] = 30.0 + 0.123456789 * lattice.point(i).x;
  surface.setHeights(heights);

  writeMesh(dir / "a.obj", surface.mesh());
  TriangleMesh read = readMesh(dir / "a.obj");
  CHECK(read.vertexCount() == surface.mesh().vertexCount());
  CHECK(read.faceCount() == surface.mesh().faceCount());
  // OpenMesh's writers store single precision: positions agree to float rounding.
  double worst = 0.0;
  for (std::size_t v = 0; v < read.vertexCount(); ++v) worst = std::max(worst, glm::length(read.position(v) - surface.mesh().position(v)));
  CHECK(worst < 1e-5);
  CHECK(read.triangles() == surface.mesh().triangles());
  writeMesh(dir / "b.obj", read);
  CHECK(readFile(dir / "a.obj") == readFile(dir / "b.obj"));

  for (const char* name : {"a.ply", "a.stl", "A.STL"}) {
    writeMesh(dir / name, surface.mesh());
    TriangleMesh other = readMesh(dir / name);
    CAPTURE(name);
    CHECK(other.faceCount() == surface.mesh().faceCount());
    CHECK(other.area() == doctest::Approx(surface.mesh().area()).epsilon(1e-6));
    CHECK(other.topology().boundaryLoops.size() == 1);
  }
  // STL is written binary: 80 header bytes, the count, 50 bytes a facet (ASCII was 5x larger).
  const std::string stl = readFile(dir / "a.stl");
  CHECK(stl.size() == 84 + 50 * surface.mesh().faceCount());
  std::uint32_t count = 0;
  std::memcpy(&count, stl.data() + 80, 4);
  CHECK(count == surface.mesh().faceCount());
  CHECK(stl.find("facet") == std::string::npos);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the written float32 heights are rounded toward 0: a surface inside the case stays inside it as written") {
  // 59.7 is 59.70000076 to the nearest float: a design clamped at a 59.7 mm case read back above it.
  auto dir = test::freshTempDir("mesh-io");
  Lattice lattice(Border::rectangle(200, 100), 4, 8);
  ReflectorSurface surface(lattice);
  std::vector<double> heights(lattice.pointCount(), 0.0);
  for (std::size_t i : lattice.freeIndices()) heights[i] = i % 2 ? 59.7 : 0.1 * static_cast<double>(i);
  surface.setHeights(heights);
  REQUIRE(static_cast<double>(static_cast<float>(59.7)) > 59.7);
  for (const char* name : {"c.obj", "c.ply", "c.stl"}) {
    CAPTURE(name);
    writeMesh(dir / name, surface.mesh());
    const TriangleMesh read = readMesh(dir / name);
    double highest = 0.0, lowest = 1e9, worst = 0.0;
    for (std::size_t v = 0; v < read.vertexCount(); ++v) {
      highest = std::max(highest, read.position(v).z);
      lowest = std::min(lowest, read.position(v).z);
    }
    for (std::size_t v = 0; v < surface.mesh().vertexCount(); ++v) {
      // (The same vertex order for OBJ and PLY; STL welds: compare the heights' range only there.)
      if (std::string(name) != "c.stl") {
        CHECK(read.position(v).z <= surface.mesh().position(v).z);
        worst = std::max(worst, surface.mesh().position(v).z - read.position(v).z);
      }
    }
    CHECK(highest <= 59.7);
    CHECK(highest > 59.7 - 1e-5);
    CHECK(lowest == 0.0);
    CHECK(worst < 1e-5);
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("every mesh file says its units in its own place for a note, and reads back the same") {
  auto dir = test::freshTempDir("mesh-io");
  Lattice lattice(Border::rectangle(200, 100), 2, 4);
  ReflectorSurface surface(lattice);
  surface.setHeights(std::vector<double>(lattice.pointCount(), 30.0));
  const std::string units = "reflector: millimetres, z up, the border at z = 0";
  for (const char* name : {"u.obj", "u.ply", "u.stl"}) {
    CAPTURE(name);
    writeMesh(dir / name, surface.mesh());
    const std::string text = readFile(dir / name);
    const std::string extension = std::filesystem::path(name).extension().string();
    if (extension == ".obj") CHECK(text.rfind("# " + units + "\n", 0) == 0);
    if (extension == ".ply") CHECK(text.rfind("ply\nformat ascii 1.0\ncomment " + units + "\n", 0) == 0);
    if (extension == ".stl") {
      CHECK(text.rfind(units, 0) == 0);  // the binary header (not "solid": that says ASCII)
      CHECK(text.size() == 84 + 50 * surface.mesh().faceCount());
    }
    const TriangleMesh read = readMesh(dir / name);
    CHECK(read.faceCount() == surface.mesh().faceCount());
  }
  std::filesystem::remove_all(dir);
}

TEST_CASE("bad mesh files are InputErrors naming the file") {
  auto dir = test::freshTempDir("mesh-io-bad");
  CHECK_THROWS_AS(readMesh(dir / "missing.obj"), InputError);
  writeFileAtomic(dir / "empty.obj", "# nothing\n");
  CHECK_THROWS_WITH_AS(readMesh(dir / "empty.obj"), doctest::Contains("empty.obj"), InputError);
  CHECK_THROWS_AS(readMesh(dir / "mesh.xyz"), InputError);
  TriangleMesh square = TriangleMesh::fromArrays({{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, {{0, 1, 2}});
  CHECK_THROWS_AS(writeMesh(dir / "no-such-dir" / "a.obj", square), InputError);
  CHECK_THROWS_AS(writeMesh(dir / "a.off", square), InputError);
  std::filesystem::remove_all(dir);
}

TEST_CASE("malformed OBJ, PLY and STL files are refused naming the defect, not dropped or looped on") {
  // Each of these OpenMesh alone read silently wrong (a vertex or face dropped), looped on for
  // ever (no end_header, a binary count past the file) or allocated without bound (count -24).
  auto dir = test::freshTempDir("mesh-io-malformed");
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n";
  const std::string plyHeader = "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\n"
                                "property float z\nelement face 2\nproperty list uchar int vertex_indices\nend_header\n";
  const std::string plyBody = "0 0 0\n1 0 0\n1 1 0\n0 1 0\n3 0 1 2\n3 0 2 3\n";
  const std::string facet = "facet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 1 1 0\nendloop\nendfacet\n";
  struct Case {
    std::string name, text, message;
  };
  std::string countNegative = plyHeader;
  countNegative.replace(countNegative.find("vertex 4"), 8, "vertex -24");
  std::string binaryStl(84, '\0');
  binaryStl[80] = '\x10';  // 16 triangles announced, none there
  std::string binaryPly = plyHeader;
  binaryPly.replace(binaryPly.find("ascii"), 5, "binary_little_endian");
  const std::vector<Case> cases = {
      {"nan.obj", "v 0 0 0\nv nan 0 0\nv 1 1 0\nf 1 2 3\n", "nan.obj:2: vertex coordinate 'nan' is no finite number"},
      {"short.obj", "v 0 0\n", "short.obj:1: a vertex needs three coordinates"},
      {"past.obj", vertices + "f 1 2 9\n", "past.obj:5: face corner 9 is past the file's 4 vertices"},
      {"zero.obj", vertices + "f 0 1 2\n", "zero.obj:5: face corner '0' is no vertex index"},
      {"before.obj", vertices + "f -1 -2 -5\n", "before.obj:5: face corner -5 reaches before the first vertex"},
      {"noend.ply", plyHeader.substr(0, plyHeader.find("end_header")), "noend.ply: the PLY header has no 'end_header'"},
      {"negative.ply", countNegative + plyBody, "negative.ply:3: 'element' needs a name and a count"},
      {"cut.ply", plyHeader + plyBody.substr(0, 20), "cut.ply: the PLY header announces 6 element lines, the file holds 4"},
      {"binary.ply", binaryPly + "xx", "binary.ply: the PLY header announces at least 74 bytes of elements, the file holds 2"},
      {"notply.ply", "solid\n", "notply.ply:1: a PLY file starts with 'ply'"},
      {"noend.stl", "solid s\n" + facet, "noend.stl: the ASCII STL has no 'endsolid'"},
      {"twovertices.stl", "solid s\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nendloop\nendfacet\nendsolid s\n",
       "twovertices.stl: the ASCII STL has 1 facets but 2 vertices"},
      {"count.stl", binaryStl, "count.stl: the binary STL announces 16 triangles (884 bytes), the file holds 84 bytes"},
      {"tiny.stl", "abc", "tiny.stl: is neither an ASCII STL"},
      // Another kind of file under a mesh's name (helper-72: "has no faces", "the binary STL
      // announces 858595376 triangles").
      {"binary.obj", std::string("v 0 0 0\n\0\x01\x02\xff garbage", 20), "binary.obj: binary data, not an OBJ text file"},
      {"obj.stl", vertices + "f 1 2 3\n", "obj.stl: is text with OBJ vertex lines ('v x y z'), not an STL: name it .obj"},
      {"same.obj", vertices + "f 1 1 1\n", "same.obj: has no faces (none with three distinct vertices)"},
  };
  for (const Case& c : cases) {
    CAPTURE(c.name);
    writeFileAtomic(dir / c.name, c.text);
    CHECK_THROWS_WITH_AS(readMesh(dir / c.name), doctest::Contains(c.message.c_str()), InputError);
  }
  // The well-formed versions read.
  writeFileAtomic(dir / "good.obj", vertices + "v +1e1 -0.5 +2.\nf 1 2 3\nf -5 -3 -2\n");
  CHECK(readMesh(dir / "good.obj").faceCount() == 2);
  writeFileAtomic(dir / "good.ply", plyHeader + plyBody);
  CHECK(readMesh(dir / "good.ply").faceCount() == 2);
  writeFileAtomic(dir / "good.stl", "solid s\n" + facet + "endsolid s\n");
  CHECK(readMesh(dir / "good.stl").faceCount() == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("faces a half-edge mesh cannot hold as they are are kept split, and said so; degenerate faces dropped, and said so") {
  auto dir = test::freshTempDir("mesh-io-topology");
  const std::string corners = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n";
  // Three faces on the edge 1–2: OpenMesh adds the third with its own copies of the vertices.
  writeFileAtomic(dir / "fin.obj", corners + "f 1 2 3\nf 2 1 4\nf 1 2 5\n");
  std::vector<std::string> warnings;
  TriangleMesh fin = readMesh(dir / "fin.obj", &warnings);
  CHECK(fin.faceCount() == 3);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0].find("fin.obj: some faces meet along an edge of three or more faces") != std::string::npos);
  CHECK(warnings[0].find("splitting " + std::to_string(fin.vertexCount() - 5) + " vertices") != std::string::npos);
  // A manifold, consistently oriented file reads without a word; a repeated corner is dropped.
  warnings.clear();
  writeFileAtomic(dir / "pair.obj", corners + "f 1 2 3\nf 2 1 4\nf 1 1 5\n");
  TriangleMesh pair = readMesh(dir / "pair.obj", &warnings);
  CHECK(pair.faceCount() == 2);
  REQUIRE(warnings.size() == 1);
  CHECK(warnings[0] == (dir / "pair.obj").string() + ": 1 of its 3 triangles were dropped (a corner repeated: no area)");
  warnings.clear();
  writeFileAtomic(dir / "ok.obj", corners + "f 1 2 3\nf 2 1 4\n");
  CHECK(readMesh(dir / "ok.obj", &warnings).faceCount() == 2);
  CHECK(warnings.empty());
  std::filesystem::remove_all(dir);
}

TEST_CASE("fileMesh gives the file's topology behind OpenMesh's split copies: a flipped face, a fin, an STL") {
  auto dir = test::freshTempDir("mesh-io-file-topology");
  // A 2 × 2 grid of quads (9 vertices, 8 triangles), its boundary one loop of 8 edges.
  const std::string corners = "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nv 1 1 1\nv 2 1 0\nv 0 2 0\nv 1 2 0\nv 2 2 0\n";
  const std::string faces = "f 1 2 5\nf 1 5 4\nf 2 3 6\nf 2 6 5\nf 4 5 8\nf 4 8 7\nf 5 6 9\nf 5 9 8\n";
  // The first face flipped: OpenMesh splits its vertices, and its topology (9 + 3 vertices,
  // boundary loops around the split face) is not the file's.
  std::string flipped = faces;
  flipped.replace(0, 8, "f 1 5 2\n");
  writeFileAtomic(dir / "flipped.obj", corners + flipped);
  std::size_t fileVertices = 0;
  std::vector<std::string> warnings;
  const TriangleMesh mesh = readMesh(dir / "flipped.obj", &warnings, &fileVertices);
  CHECK(fileVertices == 9);
  REQUIRE(mesh.vertexCount() > 9);
  CHECK(warnings.size() == 1);
  const FileMesh file = fileMesh(mesh, fileVertices);
  CHECK(file.positions.size() == 9);
  const MeshTopology topology = file.topology();
  CHECK(topology.misorientedEdgeCount == 2);  // its third edge is on the border, run backwards
  CHECK(topology.nonManifoldEdgeCount == 0);
  CHECK(topology.nonManifoldVertexCount == 0);
  CHECK(topology.boundaryEdgeCount == 8);
  REQUIRE(topology.boundaryLoops.size() == 1);
  CHECK(topology.boundaryLoops[0].size() == 8);
  CHECK(topology.boundaryChains.empty());
  CHECK(topology.manifold());
  CHECK_FALSE(topology.oriented());
  // The same mesh unflipped: nothing split, fileMesh is the mesh itself.
  writeFileAtomic(dir / "grid.obj", corners + faces);
  const TriangleMesh grid = readMesh(dir / "grid.obj", nullptr, &fileVertices);
  CHECK(grid.vertexCount() == 9);
  CHECK(fileMesh(grid, fileVertices).triangles == grid.triangles());
  CHECK(fileMesh(grid, fileVertices).topology().oriented());

  // A fin (three faces on one edge) is not manifold; its other edges form an open chain.
  writeFileAtomic(dir / "fin.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n");
  const TriangleMesh fin = readMesh(dir / "fin.obj", nullptr, &fileVertices);
  const MeshTopology finTopology = fileMesh(fin, fileVertices).topology();
  CHECK(finTopology.vertexCount == 5);
  CHECK(finTopology.nonManifoldEdgeCount == 1);
  CHECK_FALSE(finTopology.manifold());
  CHECK(finTopology.boundaryEdgeCount == 6);

  // STL corners carry no index: welded by position, the flipped grid's topology is the file's too.
  std::string stlText = "solid flipped\n";
  for (const auto& triangle : file.triangles) {
    stlText += "facet normal 0 0 1\nouter loop\n";
    for (unsigned corner : triangle) {
      const Vec3 p = file.positions[corner];
      stlText += "vertex " + std::to_string(p.x) + " " + std::to_string(p.y) + " " + std::to_string(p.z) + "\n";
    }
    stlText += "endloop\nendfacet\n";
  }
  writeFileAtomic(dir / "flipped.stl", stlText + "endsolid flipped\n");
  const TriangleMesh stl = readMesh(dir / "flipped.stl", nullptr, &fileVertices);
  CHECK(fileVertices == 0);
  const MeshTopology stlTopology = fileMesh(stl, fileVertices).topology();
  CHECK(stlTopology.vertexCount == 9);
  CHECK(stlTopology.misorientedEdgeCount == 2);
  CHECK(stlTopology.boundaryLoops.size() == 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("a binary STL whose 80-byte header starts with 'solid' is read as binary") {
  // Many exporters write such headers; with no "facet" text the file is binary. Expected: the one
  // hand-built triangle with legs 2 and 3, area 3.
  auto dir = test::freshTempDir("mesh-io-solid-header");
  std::string stl(84 + 50, '\0');
  const std::string header = "solid exported by some CAD tool";
  std::copy(header.begin(), header.end(), stl.begin());
  const std::uint32_t one = 1;
  std::memcpy(stl.data() + 80, &one, 4);
  const float triangle[12] = {0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 3, 0};  // normal, then (0,0,0), (2,0,0), (0,3,0)
  std::memcpy(stl.data() + 84, triangle, sizeof triangle);
  writeFileAtomic(dir / "solid-header.stl", stl);
  TriangleMesh mesh = readMesh(dir / "solid-header.stl");
  CHECK(mesh.faceCount() == 1);
  CHECK(mesh.area() == doctest::Approx(3.0));
  std::filesystem::remove_all(dir);
}
