#pragma once
// STL surfaces read and checked by proprio itself before gmsh sees them: gmsh's surface
// classification spins without end on a NaN vertex or a zero-area triangle, so every such
// problem is refused here, with the file, the triangle and (ASCII) the line.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

namespace proprio::codegen {

/// The triangles of an STL file as written (before `scale`).
struct StlSurface {
  Eigen::Matrix3Xd corners;  ///< 3 x 3T: triangle t's corners are columns 3t, 3t + 1, 3t + 2
  std::vector<int> lines;    ///< ASCII: the line of each triangle's `facet`; binary: empty
  int triangles() const { return static_cast<int>(corners.cols() / 3); }
  /// "triangle 5 (line 31)" (1-based, as a text editor counts).
  std::string describe(int t) const;
};

/// Most triangles an STL may hold: a surface remeshed at `mesh.size` needs far fewer, and a
/// binary header's count beyond this is a corrupt file.
inline constexpr long kMaxStlTriangles = 5'000'000;

/// Parse an ASCII (`solid` ... `vertex x y z` ... `endsolid`) or binary (80-byte header, uint32
/// count, 50 bytes per triangle) STL from its bytes. `name` is the file named in errors. Throws
/// MeshError: neither format, a binary count that does not match the size, a vertex that is not
/// three numbers, a coordinate that is not finite, no triangles, more than kMaxStlTriangles.
StlSurface parse_stl(const std::string& bytes, const std::string& name);

/// Read `file` and parse_stl() it. Throws MeshError if it cannot be read.
StlSurface read_stl(const std::filesystem::path& file);

/// Throws MeshError naming the first problem, before meshing: a zero-area triangle (area below
/// 1e-12 of the squared bounding-box diagonal), a surface that is not watertight (an edge not
/// shared by exactly two triangles, corners matched exactly), one in more than one connected
/// piece, or an extent after `scale` outside [limits::length_min, limits::length_max] (a file in
/// millimetres without `scale: 0.001`).
void check_stl_surface(const StlSurface& s, double scale, const std::string& name);

}  // namespace proprio::codegen
