#pragma once
// Small hand-built models for the simulator, VTU and Matrix Market tests: they do not depend on
// meshing or assembly, so those tests check the simulator and the writers alone.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <array>
#include <map>
#include <random>
#include <utility>
#include <vector>

#include "proprio/codegen/fem.hpp"

namespace proprio::codegen::test {

/// Unit cube [0, s]^3 cut into 6 positively oriented tets sharing the diagonal from corner 0 to
/// corner 7 (Kuhn triangulation); corner index = x + 2 y + 4 z. With `quadratic`, tet10 with the
/// mid-edge nodes appended in the order of mesh.hpp.
inline Mesh cube_mesh(bool quadratic, double s = 1.0) {
  Mesh mesh;
  mesh.element = quadratic ? ElementType::tet10 : ElementType::tet4;
  std::vector<Eigen::Vector3d> nodes;
  for (int i = 0; i < 8; ++i) nodes.emplace_back(s * (i & 1), s * ((i >> 1) & 1), s * ((i >> 2) & 1));
  const std::array<std::array<int, 3>, 6> axis_orders{
      {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}}};
  std::vector<std::array<int, 4>> tets;
  for (const auto& order : axis_orders) {
    const int a = 1 << order[0], b = a + (1 << order[1]);
    std::array<int, 4> t{0, a, b, 7};
    const Eigen::Vector3d e1 = nodes[t[1]] - nodes[t[0]], e2 = nodes[t[2]] - nodes[t[0]],
                          e3 = nodes[t[3]] - nodes[t[0]];
    if (e1.cross(e2).dot(e3) < 0) std::swap(t[1], t[2]);
    tets.push_back(t);
  }
  const int per = quadratic ? 10 : 4;
  mesh.elements.resize(per, static_cast<int>(tets.size()));
  std::map<std::pair<int, int>, int> mid;
  const std::array<std::pair<int, int>, 6> edges{{{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}}};
  for (std::size_t e = 0; e < tets.size(); ++e) {
    for (int a = 0; a < 4; ++a) mesh.elements(a, static_cast<int>(e)) = tets[e][static_cast<std::size_t>(a)];
    if (!quadratic) continue;
    for (int m = 0; m < 6; ++m) {
      int i = tets[e][static_cast<std::size_t>(edges[static_cast<std::size_t>(m)].first)];
      int j = tets[e][static_cast<std::size_t>(edges[static_cast<std::size_t>(m)].second)];
      const auto key = std::minmax(i, j);
      auto it = mid.find(key);
      if (it == mid.end()) {
        it = mid.emplace(key, static_cast<int>(nodes.size())).first;
        nodes.push_back(0.5 * (nodes[static_cast<std::size_t>(i)] + nodes[static_cast<std::size_t>(j)]));
      }
      mesh.elements(4 + m, static_cast<int>(e)) = it->second;
    }
  }
  mesh.nodes.resize(3, static_cast<int>(nodes.size()));
  for (std::size_t i = 0; i < nodes.size(); ++i) mesh.nodes.col(static_cast<int>(i)) = nodes[i];
  return mesh;
}

/// A mass-spring network on `mesh`: a spring of stiffness k along each element edge (in all
/// three directions, a graph Laplacian per component), lumped masses m per node, the nodes with
/// z = 0 clamped. M, K are SPD after clamping (every free node is connected to a clamped one).
/// Contact case "top" loads the z = max nodes evenly (resultant = f); chamber "c0" loads every
/// free dof with a fixed pseudo-random pattern.
inline FemModel spring_model(Mesh mesh, double k = 100.0, double m = 0.01, double alpha = 0.0,
                             double beta = 0.0) {
  FemModel model;
  model.mesh = std::move(mesh);
  model.material.youngs_modulus = 1e5;
  model.material.poisson_ratio = 0.3;
  model.material.density = 1000;
  model.material.rayleigh_mass = alpha;
  model.material.rayleigh_stiffness = beta;
  model.dt = 1e-3;
  const int N = model.mesh.node_count();
  const double zmax = model.mesh.nodes.row(2).maxCoeff();
  model.free_of_global.assign(static_cast<std::size_t>(3 * N), -1);
  for (int i = 0; i < N; ++i) {
    if (model.mesh.nodes(2, i) == 0.0) {
      model.clamped_nodes.push_back(i);
      continue;
    }
    for (int c = 0; c < 3; ++c) {
      model.free_of_global[static_cast<std::size_t>(3 * i + c)] = static_cast<int>(model.global_of_free.size());
      model.global_of_free.push_back(3 * i + c);
    }
  }
  const int n = model.n();
  std::vector<Eigen::Triplet<double>> kt, mt;
  auto add = [&](int gi, int gj, double value) {
    const int fi = model.free_of_global[static_cast<std::size_t>(gi)];
    const int fj = model.free_of_global[static_cast<std::size_t>(gj)];
    if (fi >= 0 && fj >= 0) kt.emplace_back(fi, fj, value);
  };
  const int corners = 4;
  for (int e = 0; e < model.mesh.element_count(); ++e)
    for (int a = 0; a < corners; ++a)
      for (int b = a + 1; b < corners; ++b) {
        const int i = model.mesh.elements(a, e), j = model.mesh.elements(b, e);
        for (int c = 0; c < 3; ++c) {
          add(3 * i + c, 3 * i + c, k);
          add(3 * j + c, 3 * j + c, k);
          add(3 * i + c, 3 * j + c, -k);
          add(3 * j + c, 3 * i + c, -k);
        }
      }
  // Mid-edge nodes (tet10) have no edge spring above: tie each to its edge's ends.
  if (model.mesh.element == ElementType::tet10) {
    const int ends[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
    for (int e = 0; e < model.mesh.element_count(); ++e)
      for (int mnode = 0; mnode < 6; ++mnode)
        for (int end = 0; end < 2; ++end) {
          const int i = model.mesh.elements(4 + mnode, e), j = model.mesh.elements(ends[mnode][end], e);
          for (int c = 0; c < 3; ++c) {
            add(3 * i + c, 3 * i + c, k);
            add(3 * j + c, 3 * j + c, k);
            add(3 * i + c, 3 * j + c, -k);
            add(3 * j + c, 3 * i + c, -k);
          }
        }
  }
  for (int i = 0; i < n; ++i) mt.emplace_back(i, i, m);
  model.K.resize(n, n);
  model.K.setFromTriplets(kt.begin(), kt.end());
  model.M.resize(n, n);
  model.M.setFromTriplets(mt.begin(), mt.end());

  ContactGroup top;
  top.name = "top";
  for (int i = 0; i < N; ++i)
    if (model.mesh.nodes(2, i) == zmax) top.nodes.push_back(i);
  std::vector<Eigen::Triplet<double>> at;
  for (int node : top.nodes)
    for (int c = 0; c < 3; ++c)
      at.emplace_back(model.free_of_global[static_cast<std::size_t>(3 * node + c)], c,
                      1.0 / static_cast<double>(top.nodes.size()));
  top.A_e.resize(n, 3);
  top.A_e.setFromTriplets(at.begin(), at.end());
  model.contacts.push_back(top);
  ContactGroup side = top;  // a second case: the same nodes pushed twice as hard
  side.name = "double";
  side.A_e = 2.0 * top.A_e;
  model.contacts.push_back(side);

  model.chambers.push_back(Chamber{"c0", {}});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uniform(-1e-4, 1e-4);
  std::vector<Eigen::Triplet<double>> bt;
  for (int i = 0; i < n; ++i) bt.emplace_back(i, 0, uniform(rng));
  model.B_p.resize(n, 1);
  model.B_p.setFromTriplets(bt.begin(), bt.end());
  return model;
}

}  // namespace proprio::codegen::test
