// Meshing (gmsh), conversion to our ordering, validation and selection. Coarse sizes keep it fast.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/mesh.hpp"
#include "proprio/codegen/robot.hpp"
#include "support/scratch_files.hpp"

using namespace proprio::codegen;

namespace {

RobotSpec cylinder(double length, double radius, double size, ElementType element) {
  RobotSpec r;
  r.name = "cyl";
  r.geometry.kind = Geometry::Kind::cylinder;
  r.geometry.length = length;
  r.geometry.radius = radius;
  r.mesh.element = element;
  r.mesh.size = size;
  return r;
}

RobotSpec box(const Eigen::Vector3d& size, double h, ElementType element) {
  RobotSpec r;
  r.name = "box";
  r.geometry.kind = Geometry::Kind::box;
  r.geometry.size = size;
  r.mesh.element = element;
  r.mesh.size = h;
  return r;
}

RobotSpec from_file(Geometry::Kind kind, const std::string& file, ElementType element, double size) {
  RobotSpec r;
  r.name = "imported";
  r.geometry.kind = kind;
  r.geometry.path = std::string(PROPRIO_TEST_DATA_DIR) + "/" + file;
  r.mesh.element = element;
  r.mesh.size = size;
  return r;
}

/// Surface integral of the outward normal over the given boundary faces (straight-sided: each
/// triangle's vertex normal * area). Zero for a closed surface.
Eigen::Vector3d normal_area_sum(const Mesh& m, const std::vector<int>& faces) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (int f : faces) {
    const Eigen::Vector3d a = m.nodes.col(m.boundary(0, f)), b = m.nodes.col(m.boundary(1, f)),
                          c = m.nodes.col(m.boundary(2, f));
    s += 0.5 * (b - a).cross(c - a);
  }
  return s;
}

std::vector<int> all_faces(const Mesh& m) {
  std::vector<int> f(static_cast<std::size_t>(m.boundary.cols()));
  for (int i = 0; i < m.boundary.cols(); ++i) f[i] = i;
  return f;
}

/// Volume from the boundary by the divergence theorem: (1/3) sum x . n dA. It checks that the
/// boundary is outward (a flipped face changes the sum).
double boundary_volume(const Mesh& m) {
  double v = 0.0;
  for (int f = 0; f < m.boundary.cols(); ++f) {
    const Eigen::Vector3d a = m.nodes.col(m.boundary(0, f)), b = m.nodes.col(m.boundary(1, f)),
                          c = m.nodes.col(m.boundary(2, f));
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

/// Each boundary edge shared by exactly two boundary faces, traversed in opposite directions
/// (consistent orientation of a closed surface).
void expect_closed_oriented(const Mesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (int f = 0; f < m.boundary.cols(); ++f)
    for (int k = 0; k < 3; ++k) ++directed[{m.boundary(k, f), m.boundary((k + 1) % 3, f)}];
  int bad = 0;
  for (const auto& [e, count] : directed) {
    const auto back = directed.find({e.second, e.first});
    if (count != 1 || back == directed.end() || back->second != 1) ++bad;
  }
  EXPECT_EQ(bad, 0) << "boundary edges not shared by exactly two oppositely oriented faces";
}

/// Area fraction of a circle of radius r covered by an inscribed polygon with edges <= h.
double inscribed_fraction(double r, double h) {
  const double n = std::floor(2.0 * M_PI * r / h);
  return n / (2.0 * M_PI) * std::sin(2.0 * M_PI / n);
}

double total_volume(const Mesh& m) {
  double v = 0.0;
  for (int e = 0; e < m.element_count(); ++e) v += element_volume(m, e);
  return v;
}

/// A hand-made mesh: two tets sharing the face (0, 1, 2).
Mesh two_tets() {
  Mesh m;
  m.element = ElementType::tet4;
  m.nodes.resize(3, 5);
  m.nodes << 0, 1, 0, 0, 0.3,  //
      0, 0, 1, 0, 0.3,         //
      0, 0, 0, 1, -1;
  m.elements.resize(4, 2);
  m.elements << 0, 0,  //
      1, 2,            //
      2, 1,            //
      3, 4;
  return m;
}

std::string mesh_error(const Mesh& m) {
  try {
    validate_mesh(m);
  } catch (const MeshError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(MeshTest, CylinderVolumeOrientationBoundary) {
  const double L = 0.05, r = 0.005;
  const Mesh m = make_mesh(cylinder(L, r, 0.003, ElementType::tet4));
  ASSERT_GT(m.element_count(), 50);
  EXPECT_EQ(m.elements.rows(), 4);
  EXPECT_EQ(m.boundary.rows(), 3);
  for (int e = 0; e < m.element_count(); ++e) ASSERT_GT(element_volume(m, e), 0.0) << "element " << e;
  // The cross-section of the mesh is a polygon inscribed in the circle, with edges no longer than
  // the mesh size h, so at least n = floor(2 pi r / h) sides: pi r^2 (n / 2 pi) sin(2 pi / n) <= A.
  const double exact = M_PI * r * r * L;
  EXPECT_LT(total_volume(m), exact);
  EXPECT_GT(total_volume(m), exact * inscribed_fraction(r, 0.003));
  EXPECT_NEAR(boundary_volume(m), total_volume(m), 1e-12 * exact);
  expect_closed_oriented(m);
  EXPECT_LT(normal_area_sum(m, all_faces(m)).norm(), 1e-12);
  // Along +z from z = 0.
  EXPECT_NEAR(m.nodes.row(2).minCoeff(), 0.0, 1e-12);
  EXPECT_NEAR(m.nodes.row(2).maxCoeff(), L, 1e-12);
  EXPECT_NEAR(m.nodes.topRows(2).colwise().norm().maxCoeff(), r, 1e-9);
  EXPECT_NO_THROW(validate_mesh(m));
}

TEST(MeshTest, Tet10MidNodesAtEdgeMidpoints) {
  // A box has straight edges only: every mid-node is exactly at its edge's midpoint. This pins the
  // gmsh -> our tet10 reordering (gmsh's nodes 8 and 9 are on edges (2,3) and (1,3)).
  const Mesh m = make_mesh(box({0.02, 0.01, 0.01}, 0.005, ElementType::tet10));
  ASSERT_EQ(m.elements.rows(), 10);
  ASSERT_EQ(m.boundary.rows(), 6);
  const int edges[6][2] = {{0, 1}, {1, 2}, {0, 2}, {0, 3}, {1, 3}, {2, 3}};
  for (int e = 0; e < m.element_count(); ++e) {
    ASSERT_GT(element_volume(m, e), 0.0);
    for (int k = 0; k < 6; ++k) {
      const Eigen::Vector3d mid =
          0.5 * (m.nodes.col(m.elements(edges[k][0], e)) + m.nodes.col(m.elements(edges[k][1], e)));
      ASSERT_LT((m.nodes.col(m.elements(4 + k, e)) - mid).norm(), 1e-12) << "element " << e << " node " << 4 + k;
    }
  }
  const int fedges[3][2] = {{0, 1}, {1, 2}, {0, 2}};
  for (int f = 0; f < m.boundary.cols(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d mid =
          0.5 * (m.nodes.col(m.boundary(fedges[k][0], f)) + m.nodes.col(m.boundary(fedges[k][1], f)));
      ASSERT_LT((m.nodes.col(m.boundary(3 + k, f)) - mid).norm(), 1e-12) << "face " << f;
    }
  EXPECT_NEAR(total_volume(m), 0.02 * 0.01 * 0.01, 1e-15);
  expect_closed_oriented(m);
  EXPECT_NEAR(boundary_volume(m), 2e-6, 1e-15);
}

TEST(MeshTest, Tet10CylinderMidNodesOnSurface) {
  // Curved boundary: gmsh puts the mid-nodes on the cylinder, so every node is within the radius
  // and boundary mid-nodes on the lateral surface lie on it.
  const double r = 0.005;
  const Mesh m = make_mesh(cylinder(0.03, r, 0.003, ElementType::tet10));
  int on_side = 0;
  for (int f = 0; f < m.boundary.cols(); ++f) {
    bool side = true;
    for (int k = 0; k < 3; ++k) side = side && std::abs(m.nodes.col(m.boundary(k, f)).head<2>().norm() - r) < 1e-9;
    if (!side) continue;
    for (int k = 3; k < 6; ++k) EXPECT_NEAR(m.nodes.col(m.boundary(k, f)).head<2>().norm(), r, 1e-7);
    ++on_side;
  }
  EXPECT_GT(on_side, 20);
  EXPECT_NO_THROW(validate_mesh(m));
}

TEST(MeshTest, CoarseCurvedTet10IsUnfolded) {
  // Mesh size above the radius: gmsh's curved mid-nodes fold some tet10s (their Jacobian changes
  // sign); make_mesh straightens those elements instead of failing or returning them.
  for (double h : {0.0058, 0.0071, 0.0093}) {
    const Mesh m = make_mesh(cylinder(0.15, 0.005, h, ElementType::tet10));
    for (int e = 0; e < m.element_count(); ++e) ASSERT_GT(element_min_jacobian(m, e), 0.0) << "h " << h << " element " << e;
  }
}

TEST(MeshTest, ValidateRejectsFoldedTet10) {
  Mesh m;
  m.element = ElementType::tet10;
  m.nodes.resize(3, 10);
  m.nodes.leftCols(4) << 0, 1, 0, 0,  //
      0, 0, 1, 0,                     //
      0, 0, 0, 1;
  m.elements.resize(10, 1);
  for (int k = 0; k < 10; ++k) m.elements(k, 0) = k;
  for (int a = 0; a < 4; ++a)
    for (int b = a + 1; b < 4; ++b) m.nodes.col(tet10_edge_node(a, b)) = 0.5 * (m.nodes.col(a) + m.nodes.col(b));
  EXPECT_EQ(mesh_error(m), "");
  EXPECT_NEAR(element_min_jacobian(m, 0), 1.0, 1e-14);  // 6 x volume for a straight tet
  m.nodes.col(4) << 0.5, 0.0, 0.9;  // mid-node of edge (0,1) pulled past the opposite face
  EXPECT_GT(element_volume(m, 0), 0.0);  // the vertices are still fine
  const std::string e = mesh_error(m);
  EXPECT_NE(e.find("element 0 is inverted inside"), std::string::npos) << e;
}

TEST(MeshTest, Deterministic) {
  const RobotSpec spec = cylinder(0.04, 0.005, 0.003, ElementType::tet10);
  const Mesh a = make_mesh(spec), b = make_mesh(spec);
  ASSERT_EQ(a.node_count(), b.node_count());
  ASSERT_EQ(a.element_count(), b.element_count());
  EXPECT_TRUE((a.nodes.array() == b.nodes.array()).all());
  EXPECT_TRUE((a.elements.array() == b.elements.array()).all());
  EXPECT_TRUE((a.boundary.array() == b.boundary.array()).all());
}

TEST(MeshTest, NodesContiguousAndUsed) {
  const Mesh m = make_mesh(box({0.01, 0.01, 0.01}, 0.005, ElementType::tet10));
  std::vector<int> uses(static_cast<std::size_t>(m.node_count()), 0);
  for (int e = 0; e < m.element_count(); ++e)
    for (int k = 0; k < 10; ++k) ++uses[m.elements(k, e)];
  for (int i = 0; i < m.node_count(); ++i) EXPECT_GT(uses[i], 0) << "node " << i;
}

TEST(MeshTest, ValidateRejectsInvertedElement) {
  Mesh m = two_tets();
  EXPECT_EQ(mesh_error(m), "");
  std::swap(m.elements(1, 1), m.elements(2, 1));
  const std::string e = mesh_error(m);
  EXPECT_NE(e.find("element 1 is inverted"), std::string::npos) << e;
}

TEST(MeshTest, ValidateRejectsDegenerateElement) {
  Mesh m = two_tets();
  m.nodes.col(4) << 0.3, 0.3, 0.0;  // in the plane of face (0, 1, 2): zero volume
  const std::string e = mesh_error(m);
  EXPECT_NE(e.find("element 1 is degenerate"), std::string::npos) << e;
}

TEST(MeshTest, ValidateRejectsUnusedNodeAndDisconnected) {
  Mesh m = two_tets();
  m.nodes.conservativeResize(3, 6);
  m.nodes.col(5) << 5, 5, 5;
  std::string e = mesh_error(m);
  EXPECT_NE(e.find("node 5 is used by no element"), std::string::npos) << e;

  // A third tet far away, sharing no node: two pieces.
  Mesh d = two_tets();
  d.nodes.conservativeResize(3, 9);
  d.nodes.rightCols(4) << 5, 6, 5, 5,  //
      5, 5, 6, 5,                      //
      5, 5, 5, 6;
  d.elements.conservativeResize(4, 3);
  d.elements.col(2) << 5, 6, 7, 8;
  e = mesh_error(d);
  EXPECT_NE(e.find("disconnected, 2 pieces"), std::string::npos) << e;
  EXPECT_NE(e.find("element 2"), std::string::npos) << e;

  Mesh o = two_tets();
  o.elements(3, 1) = 17;
  EXPECT_NE(mesh_error(o).find("references node 17"), std::string::npos);
}

TEST(MeshTest, ComputeBoundaryOfHandMadeMesh) {
  Mesh m = two_tets();
  compute_boundary(m);
  EXPECT_EQ(m.boundary.cols(), 6);  // 8 faces, the shared one is interior
  expect_closed_oriented(m);
  EXPECT_NEAR(boundary_volume(m), total_volume(m), 1e-15);
}

TEST(MeshTest, Quality) {
  const Mesh m = make_mesh(box({0.01, 0.01, 0.01}, 0.004, ElementType::tet4));
  const MeshQuality q = mesh_quality(m);
  EXPECT_NEAR(q.total_volume, 1e-6, 1e-15);
  EXPECT_GT(q.min_volume, 0.0);
  EXPECT_LE(q.min_volume, q.max_volume);
  EXPECT_GT(q.min_edge, 0.0);
  EXPECT_LE(q.min_edge, q.mean_edge);
  EXPECT_LE(q.mean_edge, q.max_edge);
  EXPECT_LE(q.max_edge, 0.01 * std::sqrt(3.0) + 1e-12);
  EXPECT_GT(q.min_radius_ratio, 0.05);
  EXPECT_LE(q.min_radius_ratio, q.mean_radius_ratio);
  EXPECT_LE(q.mean_radius_ratio, 1.0);
  // A regular tetrahedron has ratio 1.
  Mesh t;
  t.element = ElementType::tet4;
  t.nodes.resize(3, 4);
  t.nodes << 1, -1, 1, -1,  //
      1, 1, -1, -1,         //
      1, -1, -1, 1;
  t.elements.resize(4, 1);
  t.elements << 0, 1, 2, 3;
  if (element_volume(t, 0) < 0) std::swap(t.elements(1, 0), t.elements(2, 0));
  EXPECT_NEAR(mesh_quality(t).min_radius_ratio, 1.0, 1e-12);
}

TEST(MeshTest, SelectPlaneBoxBand) {
  const Mesh m = make_mesh(cylinder(0.05, 0.005, 0.003, ElementType::tet10));
  Region plane;
  plane.kind = Region::Kind::plane;
  plane.point = {0, 0, 0.05};
  const auto tip = select_nodes(m, plane, "contact 'tip'");
  ASSERT_FALSE(tip.empty());
  for (int i : tip) EXPECT_NEAR(m.nodes(2, i), 0.05, 1e-9);
  int on_tip = 0;
  for (int i = 0; i < m.node_count(); ++i) on_tip += std::abs(m.nodes(2, i) - 0.05) < 1e-9;
  EXPECT_EQ(static_cast<int>(tip.size()), on_tip);
  // The tip faces close off the cylinder: their area is the disc's (polygon inscribed).
  const auto tip_faces = select_faces(m, plane, "contact 'tip'");
  const Eigen::Vector3d n = normal_area_sum(m, tip_faces);
  EXPECT_LT(n.z(), M_PI * 25e-6);
  EXPECT_GT(n.z(), M_PI * 25e-6 * inscribed_fraction(0.005, 0.003));
  EXPECT_NEAR(n.head<2>().norm(), 0.0, 1e-12);

  Region band;
  band.kind = Region::Kind::band;
  band.axis = 2;
  band.from = 0.02;
  band.to = 0.03;
  const auto b = select_nodes(m, band, "contact 'seg'");
  std::set<int> boundary_nodes;
  for (int f = 0; f < m.boundary.cols(); ++f)
    for (int k = 0; k < 6; ++k) boundary_nodes.insert(m.boundary(k, f));
  for (int i : b) {
    EXPECT_TRUE(boundary_nodes.count(i)) << "band selected interior node " << i;
    EXPECT_GE(m.nodes(2, i), 0.02 - 1e-9);
    EXPECT_LE(m.nodes(2, i), 0.03 + 1e-9);
  }
  EXPECT_GT(b.size(), 10u);

  Region bx;
  bx.kind = Region::Kind::box;
  bx.min = {-1, -1, -1};
  bx.max = {1, 1, 0.01};
  const auto inside = select_nodes(m, bx, "fixed");
  for (int i : inside) EXPECT_LE(m.nodes(2, i), 0.01 + 1e-9);
  EXPECT_TRUE(std::is_sorted(inside.begin(), inside.end()));
}

static void check_pneunet(const PneuNetParams& p, double size) {
  RobotSpec r;
  r.name = "pn";
  r.geometry.kind = Geometry::Kind::pneunet;
  r.geometry.pneunet = p;
  r.mesh.element = ElementType::tet10;
  r.mesh.size = size;
  const Mesh m = make_mesh(r);
  ASSERT_EQ(static_cast<int>(m.surface_groups.size()), p.chambers);
  const int R = p.chambers * p.ribs;
  const double rib = (p.length - (R - 1) * p.gap) / R;
  const double rib_cavity = (p.width - 2 * p.wall) * (p.height - p.wall - p.base_thickness) * (rib - 2 * p.wall);
  // Each channel outside the two cavities it joins: through two walls and the slot.
  const double channel = p.channel_width * p.channel_height * (p.gap + 2 * p.wall);
  const double cavity = p.ribs * rib_cavity + (p.ribs - 1) * channel;
  for (int c = 0; c < p.chambers; ++c) {
    const std::string name = "chamber_" + std::to_string(c);
    ASSERT_TRUE(m.surface_groups.count(name)) << name;
    const auto& faces = m.surface_groups.at(name);
    ASSERT_GT(faces.size(), 12u);
    // Closed: the outward normals (here pointing into the cavity) integrate to zero, and by the
    // divergence theorem the group encloses exactly the cavity's volume (negative: normals inward).
    EXPECT_LT(normal_area_sum(m, faces).norm(), 1e-12 * p.width * p.width);
    double v = 0.0;
    const double z0 = c * p.ribs * (rib + p.gap) + p.wall;
    const double z1 = ((c + 1) * p.ribs - 1) * (rib + p.gap) + rib - p.wall;
    for (int f : faces) {
      const Eigen::Vector3d a = m.nodes.col(m.boundary(0, f)), b = m.nodes.col(m.boundary(1, f)),
                            cc = m.nodes.col(m.boundary(2, f));
      v += a.dot(b.cross(cc)) / 6.0;
      // Every face of chamber c lies inside its ribs' span.
      for (int k = 0; k < 6; ++k) {
        const Eigen::Vector3d x = m.nodes.col(m.boundary(k, f));
        EXPECT_GE(x.z(), z0 - 1e-9);
        EXPECT_LE(x.z(), z1 + 1e-9);
        EXPECT_GE(x.y(), p.base_thickness - 1e-9);
      }
    }
    EXPECT_NEAR(v, -cavity, 1e-9 * cavity) << name;
  }
  // The solid: box minus the slots between the ribs (shallow within a chamber, down to the base
  // between chambers) minus the cavities; one connected piece (validate_mesh checked it) with a
  // closed, outward boundary.
  const double shallow = p.width * (p.height - p.base_thickness - p.channel_height - p.wall) * p.gap;
  const double deep = p.width * (p.height - p.base_thickness) * p.gap;
  const double slots = p.chambers * (p.ribs - 1) * shallow + (p.chambers - 1) * deep;
  // The solid: box minus the slot between the blocks minus the cavities; one connected piece with
  // a closed, outward boundary (validate_mesh checked connectivity).
  const double solid = p.width * p.height * p.length - slots - p.chambers * cavity;
  EXPECT_NEAR(total_volume(m), solid, 1e-9 * solid);
  EXPECT_NEAR(boundary_volume(m), solid, 1e-9 * solid);
  expect_closed_oriented(m);
  // Chamber faces are not on the outside: the outer boundary (all faces minus chambers) is closed
  // by itself too, which fails if a cavity touched the outer surface.
  std::vector<int> outer;
  std::set<int> chamber_faces;
  for (const auto& [name, faces] : m.surface_groups) chamber_faces.insert(faces.begin(), faces.end());
  for (int f = 0; f < m.boundary.cols(); ++f)
    if (!chamber_faces.count(f)) outer.push_back(f);
  EXPECT_LT(normal_area_sum(m, outer).norm(), 1e-12 * p.width * p.width);
  // The clamped base and the tip are full cross-sections.
  Region tip;
  tip.kind = Region::Kind::plane;
  tip.point = {0, 0, p.length};
  EXPECT_NEAR(normal_area_sum(m, select_faces(m, tip, "tip")).z(), p.width * p.height, 1e-12);
  Region group;
  group.kind = Region::Kind::group;
  group.group = "chamber_0";
  EXPECT_EQ(select_faces(m, group, "chamber 0"), m.surface_groups.at("chamber_0"));
}

TEST(MeshTest, PneuNetChambersAreClosedCavities) {
  const PneuNetParams defaults;  // 2 chambers of 3 ribs joined by channels
  ASSERT_GT(defaults.ribs, 1);
  check_pneunet(defaults, 0.01);
  PneuNetParams blocks;  // one rib per chamber: no channels, every slot down to the base
  blocks.chambers = 3;
  blocks.ribs = 1;
  check_pneunet(blocks, 0.01);
  PneuNetParams one;  // a single chamber of 4 ribs
  one.chambers = 1;
  one.ribs = 4;
  check_pneunet(one, 0.01);
}

TEST(MeshTest, StlCubeImport) {
  RobotSpec r = from_file(Geometry::Kind::stl, "cube_10mm.stl", ElementType::tet10, 0.004);
  r.geometry.scale = 1e-3;  // the file is in mm
  const Mesh m = make_mesh(r);
  EXPECT_NEAR(total_volume(m), 1e-6, 1e-15);
  EXPECT_NEAR(m.nodes.maxCoeff(), 0.01, 1e-12);
  EXPECT_NEAR(m.nodes.minCoeff(), 0.0, 1e-12);
  EXPECT_GT(m.element_count(), 12);  // remeshed at the requested size, not just the 12 facets
  expect_closed_oriented(m);
  EXPECT_NEAR(boundary_volume(m), 1e-6, 1e-15);
}

TEST(MeshTest, StlCurvedSurfaceTet10) {
  // cylinder_r5_l30_mm.stl: a binary STL of a cylinder r = 5 mm, L = 30 mm faceted by gmsh at 3 mm.
  // Its tet10 mid-nodes stay straight (a faceted surface has nothing to curve onto) and no element
  // may fold.
  RobotSpec r = from_file(Geometry::Kind::stl, "cylinder_r5_l30_mm.stl", ElementType::tet10, 0.004);
  r.geometry.scale = 1e-3;
  const Mesh m = make_mesh(r);
  const double exact = M_PI * 25e-6 * 0.03;
  EXPECT_LT(total_volume(m), exact);
  EXPECT_GT(total_volume(m), exact * inscribed_fraction(0.005, 0.004));
  for (int e = 0; e < m.element_count(); ++e) {
    ASSERT_GT(element_min_jacobian(m, e), 0.0) << e;
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        const Eigen::Vector3d mid = 0.5 * (m.nodes.col(m.elements(a, e)) + m.nodes.col(m.elements(b, e)));
        ASSERT_LT((m.nodes.col(m.elements(tet10_edge_node(a, b), e)) - mid).norm(), 1e-12) << e;
      }
  }
  expect_closed_oriented(m);
}

TEST(MeshTest, StlErrors) {
  const auto error_of = [](const std::string& file) {
    try {
      make_mesh(from_file(Geometry::Kind::stl, file, ElementType::tet4, 2.0));
    } catch (const MeshError& e) {
      return std::string(e.what());
    }
    return std::string("no MeshError");
  };
  const std::string open = error_of("cube_open.stl");
  EXPECT_NE(open.find("is not watertight: 3 open edge(s)"), std::string::npos) << open;
  const std::string garbage = error_of("not_an_stl.stl");
  EXPECT_NE(garbage.find("not_an_stl.stl' is neither an ASCII STL"), std::string::npos) << garbage;
  const std::string missing = error_of("no_such.stl");
  EXPECT_NE(missing.find("does not exist"), std::string::npos) << missing;
}

// A .msh file's nodes are used as they are: a NaN coordinate and a file in millimetres are refused
// by the file's name before the model is built (they gave a NaN Jacobian and a "degenerate"
// element of a mean volume of 1e298).
TEST(MeshTest, MshNodesMustBeFiniteAndInMetres) {
  std::ifstream in(std::string(PROPRIO_TEST_DATA_DIR) + "/column_tet4.msh");
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  ASSERT_EQ(lines.at(42), "0 0 0.02");  // the first node of the $Nodes section
  const proprio::test::ScratchFolder dir("proprio_mesh_test");
  const auto error_of = [&](const std::string& node) {
    const std::string file = (dir / "column.msh").string();
    std::ofstream out(file);
    for (std::size_t i = 0; i < lines.size(); ++i) out << (i == 42 ? node : lines[i]) << "\n";
    out.close();
    RobotSpec r = from_file(Geometry::Kind::msh, "", ElementType::tet4, 0.0);
    r.geometry.path = file;
    std::string m;
    try {
      make_mesh(r);
    } catch (const MeshError& e) {
      m = e.what();
    }
    std::filesystem::remove(file);
    return std::make_pair(m, file);
  };
  const auto [nan, file] = error_of("nan 0 0.02");
  EXPECT_EQ(nan, "mesh file '" + file + "': the node at (nan, 0, 0.02) is not finite: every coordinate must be a finite number");
  const auto [far, file2] = error_of("0 0 20");
  EXPECT_EQ(far, "mesh file '" + file2 + "' spans 20 m (the largest side of its bounding box); a body must span between 0.0001 and 10 m (docs/robot-file.md, \"Limits\"); .msh coordinates are metres");
}

TEST(MeshTest, MshImportWithGroups) {
  // column_tet4.msh: a 10 x 10 x 20 mm box meshed by gmsh, physical surface "top" at z = 0.02.
  for (ElementType el : {ElementType::tet4, ElementType::tet10}) {
    const Mesh m = make_mesh(from_file(Geometry::Kind::msh, "column_tet4.msh", el, 0.0));
    EXPECT_EQ(m.elements.rows(), el == ElementType::tet4 ? 4 : 10);
    EXPECT_NEAR(total_volume(m), 2e-6, 1e-15);
    expect_closed_oriented(m);
    ASSERT_TRUE(m.surface_groups.count("top"));
    const Eigen::Vector3d n = normal_area_sum(m, m.surface_groups.at("top"));
    EXPECT_NEAR(n.z(), 1e-4, 1e-15);
    EXPECT_NEAR(n.head<2>().norm(), 0.0, 1e-15);
  }
  try {
    make_mesh(from_file(Geometry::Kind::msh, "surface_only.msh", ElementType::tet4, 0.0));
    FAIL() << "no error";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("no tetrahedra"), std::string::npos) << e.what();
  }
  EXPECT_THROW(make_mesh(from_file(Geometry::Kind::msh, "not_an_stl.stl", ElementType::tet4, 0.0)), MeshError);
  try {
    make_mesh(from_file(Geometry::Kind::msh, "truncated.msh", ElementType::tet4, 0.0));
    FAIL() << "no error";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot read mesh file"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated.msh"), std::string::npos) << e.what();
  }
}

TEST(MeshTest, MshImportOrientsElementsPositively) {
  // Element 2 of the file is listed with negative orientation (vertices 1 2 3 5); import swaps it.
  for (ElementType el : {ElementType::tet4, ElementType::tet10}) {
    const Mesh m = make_mesh(from_file(Geometry::Kind::msh, "two_tets_one_inverted.msh", el, 0.0));
    ASSERT_EQ(m.element_count(), 2);
    EXPECT_EQ(m.node_count(), el == ElementType::tet4 ? 5 : 5 + 9);  // 9 distinct edges
    for (int e = 0; e < 2; ++e) EXPECT_NEAR(element_volume(m, e), 1.0 / 6.0, 1e-15) << e;
    expect_closed_oriented(m);
    EXPECT_EQ(m.boundary.cols(), 6);
    EXPECT_NEAR(boundary_volume(m), 1.0 / 3.0, 1e-15);
    if (el == ElementType::tet10)
      for (int e = 0; e < 2; ++e)
        for (int a = 0; a < 4; ++a)
          for (int b = a + 1; b < 4; ++b) {
            const Eigen::Vector3d mid = 0.5 * (m.nodes.col(m.elements(a, e)) + m.nodes.col(m.elements(b, e)));
            EXPECT_LT((m.nodes.col(m.elements(tet10_edge_node(a, b), e)) - mid).norm(), 1e-15);
          }
  }
}

TEST(MeshTest, ExampleMeshesHaveThesisSize) {
  // The default meshes give a full-order model of the thesis's size (6,000-8,000 free dof;
  // the thesis had 6390 for the bar and 7218 for the PneuNet).
  for (const char* name : {"bar", "pneunet"}) {
    const RobotSpec r = load_robot(std::string(PROPRIO_EXAMPLES_DIR) + "/robots/" + name + ".yaml");
    const Mesh m = make_mesh(r);
    std::set<int> clamped;
    for (const Region& f : r.fixed) {
      const auto s = select_nodes(m, f, "fixed");
      clamped.insert(s.begin(), s.end());
    }
    const int n = 3 * (m.node_count() - static_cast<int>(clamped.size()));
    EXPECT_GE(n, 6000) << name;
    EXPECT_LE(n, 8000) << name;
    for (const ContactSpec& c : r.contacts) EXPECT_FALSE(select_nodes(m, c.region, c.name).empty());
    for (const ChamberSpec& c : r.actuation) EXPECT_FALSE(select_faces(m, c.surface, c.name).empty());
  }
}

TEST(MeshTest, SizeFarTooSmallIsRefused) {
  // 0.15 m bar at 0.1 mm: billions of elements. Refused up front, not after minutes of gmsh.
  try {
    make_mesh(cylinder(0.15, 0.005, 1e-4, ElementType::tet10));
    FAIL() << "no error";
  } catch (const MeshError& e) {
    EXPECT_NE(std::string(e.what()).find("use a larger size"), std::string::npos) << e.what();
  }
}

TEST(MeshTest, EmptySelectionNamesWhat) {
  const Mesh m = make_mesh(box({0.01, 0.01, 0.01}, 0.005, ElementType::tet4));
  Region plane;
  plane.kind = Region::Kind::plane;
  plane.point = {0, 0, 0.5};
  try {
    select_nodes(m, plane, "contact 'tip'");
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("contact 'tip'"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("selects no node"), std::string::npos) << e.what();
  }
  Region group;
  group.kind = Region::Kind::group;
  group.group = "chamber_7";
  try {
    select_faces(m, group, "chamber 'c7'");
    FAIL() << "no error";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("no surface group 'chamber_7'"), std::string::npos) << e.what();
  }
}
