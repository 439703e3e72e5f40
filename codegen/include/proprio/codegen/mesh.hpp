#pragma once
// Tetrahedral meshes: built-in geometries and STL import through gmsh's C++ API, .msh import,
// and validation. Node orderings are ours (below), independent of gmsh's.
#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "proprio/codegen/robot.hpp"

namespace proprio::codegen {

/// A tetrahedral mesh.
///
/// Element connectivity, one column per element (0-based node indices):
///   tet4:  vertices v0..v3, positively oriented: (v1-v0) x (v2-v0) . (v3-v0) > 0.
///   tet10: v0..v3, then edge mid-nodes 4:(0,1) 5:(1,2) 6:(0,2) 7:(0,3) 8:(1,3) 9:(2,3).
/// Boundary faces, one column per face, oriented with the outward normal by the right-hand rule:
///   tri3: v0..v2;  tri6: v0..v2, then 3:(0,1) 4:(1,2) 5:(0,2).
struct Mesh {
  ElementType element = ElementType::tet10;
  Eigen::Matrix3Xd nodes;  ///< coordinates (m), one column per node
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic> elements;  ///< 4 or 10 rows
  Eigen::Matrix<int, Eigen::Dynamic, Eigen::Dynamic> boundary;  ///< 3 or 6 rows: the whole outer and cavity boundary
  /// Named physical surface groups: name -> indices of columns of `boundary`
  /// (a PneuNet's chamber cavities are "chamber_0", "chamber_1", ...).
  std::map<std::string, std::vector<int>> surface_groups;

  int node_count() const { return static_cast<int>(nodes.cols()); }
  int element_count() const { return static_cast<int>(elements.cols()); }
  int nodes_per_element() const { return element == ElementType::tet4 ? 4 : 10; }
};

/// Quality figures reported by `proprio mesh`.
struct MeshQuality {
  double min_volume = 0.0, max_volume = 0.0, total_volume = 0.0;
  double min_edge = 0.0, max_edge = 0.0, mean_edge = 0.0;
  /// Smallest and mean normalised radius ratio 3 r_in / r_out (1 = regular tet, 0 = flat).
  double min_radius_ratio = 0.0, mean_radius_ratio = 0.0;
};

/// How make_mesh() bounds gmsh, which cannot be interrupted inside a call.
struct MeshOptions {
  /// The longest gmsh may work (s, finite, > 0) before make_mesh() ends the process with a
  /// message naming this limit and the option that sets it (`proprio ... --mesh-time-limit`): no
  /// input may hang the toolchain (docs/robot-file.md, "Limits"). The element budget keeps a
  /// valid robot's meshing to well under a minute on a laptop.
  double time_limit_s = 300.0;
};

/// Mesh the robot's geometry (gmsh), then validate. Throws MeshError (also for a time limit that
/// is not finite and > 0); ends the process (exit status 1, a message on stderr) if gmsh runs
/// past options.time_limit_s.
Mesh make_mesh(const RobotSpec& robot, const MeshOptions& options = {});

/// Throws MeshError naming the first problem: an inverted or degenerate element (index and
/// volume), a node used by no element, a mesh in more than one connected piece.
void validate_mesh(const Mesh& mesh);

MeshQuality mesh_quality(const Mesh& mesh);

/// Signed volume of element e from its four vertices (straight-sided), m^3.
double element_volume(const Mesh& mesh, int e);

/// Smallest Jacobian determinant of element e's map from the reference tet, over its nodes
/// (tet4: 6 x volume everywhere; tet10: checked at the ten nodes, since curved mid-nodes can
/// fold an element whose vertices are positively oriented). m^3.
double element_min_jacobian(const Mesh& mesh, int e);

/// Recompute mesh.boundary from the elements: every face that belongs to exactly one element,
/// oriented outward (right-hand rule), with tri6 mid-nodes for tet10. Elements must already be
/// positively oriented. Columns are sorted (by element, then local face), so the result is
/// deterministic. Clears surface_groups (they index the old boundary).
void compute_boundary(Mesh& mesh);

/// Local vertex indices of the four faces of a positively oriented tet, each ordered so that the
/// right-hand normal points out of the element (face f is opposite vertex 3, 2, 0, 1 in turn).
inline constexpr int kTetFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
/// Local index (4..9) of the tet10 mid-node on the edge between local vertices a and b.
inline constexpr int tet10_edge_node(int a, int b) {
  const int lo = a < b ? a : b, hi = a < b ? b : a;
  return lo == 0 ? (hi == 1 ? 4 : hi == 2 ? 6 : 7) : lo == 1 ? (hi == 2 ? 5 : 8) : 9;
}

/// Node indices selected by a region (sorted, unique). Throws ModelError if it selects none
/// (naming `what`, e.g. "contact 'tip'").
std::vector<int> select_nodes(const Mesh& mesh, const Region& region, const std::string& what);

/// Boundary faces (columns of mesh.boundary) selected by a region: all of a face's vertices
/// selected. Throws ModelError if none (naming `what`).
std::vector<int> select_faces(const Mesh& mesh, const Region& region, const std::string& what);

}  // namespace proprio::codegen
