#pragma once
// Reading and writing triangle meshes through OpenMesh's IO: OBJ, PLY (ASCII) and STL (ASCII),
// chosen by extension. Coordinates are mm. Writes are atomic (core's writeFileAtomic): a failure
// never leaves a half-written file.

#include <filesystem>
#include <string>
#include <vector>

#include "geometry/triangle_mesh.h"

namespace reflector {

// True for .obj, .ply, .stl (any case).
bool isMeshExtension(const std::filesystem::path& path);

// Writes the mesh. OpenMesh's writers store single-precision coordinates (about 1e-5 mm at
// 100 mm); reading a written file and writing it again gives the same file. Throws InputError
// for an unknown extension or an unwritable path.
void writeMesh(const std::filesystem::path& path, const TriangleMesh& mesh);

// Reads a mesh; polygons are triangulated by OpenMesh and STL's repeated corners are merged.
// Throws InputError naming the file when it is missing, unreadable, not a mesh, has no faces,
// or has non-finite coordinates; and, checked before OpenMesh reads it (whose readers drop such
// lines silently or loop on them), naming the line where there is one: an OBJ vertex that is no
// three finite numbers or a face corner that is no vertex, a PLY header without end_header or a
// count that is no whole number in [0, 2^31] or more than the body holds, an ASCII STL without
// endsolid or with other than three vertices a facet, a binary STL shorter than its count says.
// warnings (when given) gets what the read changed without refusing the file, each naming it:
// OBJ and PLY faces OpenMesh's half-edge mesh cannot hold as they are (an edge of three or
// more faces, two faces running an edge the same way), which it keeps by splitting their
// vertices (so the topology read is the split mesh's), and faces it dropped (a repeated
// corner: no area).
TriangleMesh readMesh(const std::filesystem::path& path, std::vector<std::string>* warnings = nullptr);

}  // namespace reflector
