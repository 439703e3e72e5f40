#pragma once
// Structured tetrahedral meshes of a box, for unit tests only (production meshing is gmsh, in
// mesh*.cpp). Each cell of an nx x ny x nz grid is split into the 6 Kuhn tetrahedra around its
// main diagonal (conforming across cells); tet10 mid-nodes are added per edge. Node orderings
// follow mesh.hpp; the boundary comes from compute_boundary (mesh.hpp). Boundary faces are grouped by where they lie: "x0", "x1",
// "y0", "y1", "z0", "z1" for the six sides of the box, "cavity" for the faces of removed cells.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include "proprio/codegen/mesh.hpp"

namespace proprio::test {

struct BoxMeshOptions {
  /// Cells for which this returns false are left out (e.g. to make an internal cavity).
  std::function<bool(int, int, int)> solid;
  /// Random displacement of grid vertices inside the solid, as a fraction of the cell size
  /// (0 = regular).
  double vertex_jitter = 0.0;
  /// Random displacement of interior tet10 mid-nodes off their edge's midpoint, as a fraction of
  /// the cell size: makes curved (isoparametric) elements. 0 = straight-sided.
  double mid_jitter = 0.0;
  unsigned seed = 1;
};

inline codegen::Mesh box_mesh(const Eigen::Vector3d& size, const Eigen::Vector3i& cells, codegen::ElementType type,
                              const BoxMeshOptions& options = {}) {
  using codegen::Mesh;
  Mesh mesh;
  mesh.element = type;
  const int nx = cells[0], ny = cells[1], nz = cells[2];
  const auto vertex = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  const Eigen::Vector3d h = size.cwiseQuotient(cells.cast<double>());
  std::mt19937 rng(options.seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);

  // Grid vertices; only those used by a solid cell are kept (renumbered below).
  const int grid = (nx + 1) * (ny + 1) * (nz + 1);
  Eigen::Matrix3Xd points(3, grid);
  for (int k = 0; k <= nz; ++k)
    for (int j = 0; j <= ny; ++j)
      for (int i = 0; i <= nx; ++i) {
        Eigen::Vector3d x(i * h[0], j * h[1], k * h[2]);
        // Only vertices inside the solid (all 8 cells around solid) move: the box and any cavity
        // keep their exact shape and volume.
        bool interior = i > 0 && i < nx && j > 0 && j < ny && k > 0 && k < nz;
        for (int c = 0; c < 8 && interior && options.solid; ++c)
          interior = options.solid(i - 1 + (c & 1), j - 1 + ((c >> 1) & 1), k - 1 + ((c >> 2) & 1));
        if (interior && options.vertex_jitter > 0.0)
          for (int c = 0; c < 3; ++c) x[c] += options.vertex_jitter * h[c] * uniform(rng);
        points.col(vertex(i, j, k)) = x;
      }

  std::vector<std::array<int, 4>> tets;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (options.solid && !options.solid(i, j, k)) continue;
        std::array<int, 3> axes{0, 1, 2};
        do {
          std::array<int, 3> at{i, j, k};
          std::array<int, 4> t{};
          t[0] = vertex(at[0], at[1], at[2]);
          for (int s = 0; s < 3; ++s) {
            ++at[static_cast<std::size_t>(axes[static_cast<std::size_t>(s)])];
            t[static_cast<std::size_t>(s) + 1] = vertex(at[0], at[1], at[2]);
          }
          const auto p = [&](int a) -> Eigen::Vector3d { return points.col(t[static_cast<std::size_t>(a)]); };
          if ((p(1) - p(0)).cross(p(2) - p(0)).dot(p(3) - p(0)) < 0) std::swap(t[1], t[2]);
          tets.push_back(t);
        } while (std::next_permutation(axes.begin(), axes.end()));
      }

  // Renumber used vertices compactly.
  std::vector<int> index(static_cast<std::size_t>(grid), -1);
  std::vector<Eigen::Vector3d> nodes;
  for (auto& t : tets)
    for (int& v : t) {
      auto& slot = index[static_cast<std::size_t>(v)];
      if (slot < 0) {
        slot = static_cast<int>(nodes.size());
        nodes.push_back(points.col(v));
      }
      v = slot;
    }
  const int vertices = static_cast<int>(nodes.size());

  // Mid-nodes, one per edge.
  std::map<std::pair<int, int>, int> mid;
  const auto edge_node = [&](int a, int b) {
    const auto key = std::minmax(a, b);
    auto it = mid.find(key);
    if (it != mid.end()) return it->second;
    const int id = static_cast<int>(nodes.size());
    nodes.push_back(0.5 * (nodes[static_cast<std::size_t>(a)] + nodes[static_cast<std::size_t>(b)]));
    mid.emplace(key, id);
    return id;
  };

  const bool quadratic = type == codegen::ElementType::tet10;
  mesh.elements.resize(quadratic ? 10 : 4, static_cast<Eigen::Index>(tets.size()));
  for (std::size_t e = 0; e < tets.size(); ++e) {
    const auto& t = tets[e];
    for (int a = 0; a < 4; ++a) mesh.elements(a, static_cast<Eigen::Index>(e)) = t[static_cast<std::size_t>(a)];
    if (quadratic) {
      constexpr int edges[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
      for (int m = 0; m < 6; ++m)
        mesh.elements(4 + m, static_cast<Eigen::Index>(e)) =
            edge_node(t[static_cast<std::size_t>(edges[m][0])], t[static_cast<std::size_t>(edges[m][1])]);
    }
  }

  mesh.nodes.resize(3, static_cast<Eigen::Index>(nodes.size()));
  for (std::size_t v = 0; v < nodes.size(); ++v) mesh.nodes.col(static_cast<Eigen::Index>(v)) = nodes[v];
  codegen::compute_boundary(mesh);

  // Group the boundary faces by side: all three vertices on one side plane of the box.
  const double tol = 1e-9 * size.norm();
  std::vector<bool> on_boundary(nodes.size(), false);
  for (int f = 0; f < mesh.boundary.cols(); ++f) {
    for (int a = 0; a < mesh.boundary.rows(); ++a) on_boundary[static_cast<std::size_t>(mesh.boundary(a, f))] = true;
    std::string group = "cavity";
    for (int c = 0; c < 3 && group == "cavity"; ++c)
      for (int side = 0; side < 2; ++side) {
        bool all = true;
        for (int a = 0; a < 3; ++a) all = all && std::abs(mesh.nodes(c, mesh.boundary(a, f)) - side * size[c]) < tol;
        if (all) {
          group = std::string(1, static_cast<char>('x' + c)) + static_cast<char>('0' + side);
          break;
        }
      }
    mesh.surface_groups[group].push_back(f);
  }

  // Curved interior elements: move interior mid-nodes off their edges.
  if (options.mid_jitter > 0.0)
    for (std::size_t v = static_cast<std::size_t>(vertices); v < nodes.size(); ++v)
      if (!on_boundary[v])
        for (int c = 0; c < 3; ++c) mesh.nodes(c, static_cast<Eigen::Index>(v)) += options.mid_jitter * h[c] * uniform(rng);
  return mesh;
}

}  // namespace proprio::test
