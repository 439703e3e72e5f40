// VTU / PVD writer: the file parses back with the right counts, cell types, connectivity in VTK's
// node order (a tet10 mid-node lands at the midpoint of the right VTK edge) and exact values.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>
#include <regex>
#include <sstream>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/vtu.hpp"
#include "sim_test_models.hpp"
#include "support/scratch_files.hpp"

namespace pc = proprio::codegen;

namespace {

std::string read_text(const std::filesystem::path& file) {
  std::ifstream in(file);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// The numbers inside the DataArray element whose opening tag matches `tag_pattern`.
std::vector<double> data_array(const std::string& xml, const std::string& tag_pattern) {
  const std::regex open("<DataArray[^>]*" + tag_pattern + "[^>]*>");
  std::smatch m;
  if (!std::regex_search(xml, m, open)) {
    ADD_FAILURE() << "no DataArray matching " << tag_pattern;
    return {};
  }
  const std::size_t start = static_cast<std::size_t>(m.position(0) + m.length(0));
  const std::size_t end = xml.find("</DataArray>", start);
  std::istringstream in(xml.substr(start, end - start));
  std::vector<double> values;
  for (std::string token; in >> token;) values.push_back(std::stod(token));
  return values;
}

std::string attribute(const std::string& xml, const std::string& name) {
  std::smatch m;
  if (!std::regex_search(xml, m, std::regex(name + "=\"([^\"]*)\""))) return {};
  return m[1];
}

/// The cube mesh with its nodes renumbered by a random permutation, so that a writer that
/// ignored the connectivity (or our-to-VTK order) could not pass by accident.
pc::Mesh shuffled(pc::Mesh mesh) {
  std::vector<int> perm(static_cast<std::size_t>(mesh.node_count()));
  std::iota(perm.begin(), perm.end(), 0);
  std::mt19937 rng(3);
  std::shuffle(perm.begin(), perm.end(), rng);
  Eigen::Matrix3Xd nodes(3, mesh.node_count());
  for (int i = 0; i < mesh.node_count(); ++i) nodes.col(perm[static_cast<std::size_t>(i)]) = mesh.nodes.col(i);
  mesh.nodes = nodes;
  for (int e = 0; e < mesh.element_count(); ++e)
    for (int a = 0; a < mesh.elements.rows(); ++a)
      mesh.elements(a, e) = perm[static_cast<std::size_t>(mesh.elements(a, e))];
  return mesh;
}

}  // namespace

TEST(Vtu, Tet10FileParsesBackWithVtkNodeOrder) {
  const pc::Mesh mesh = shuffled(pc::test::cube_mesh(true));
  const proprio::test::ScratchFolder dir("proprio_vtu_test");
  const auto file = dir / "tet10.vtu";
  Eigen::MatrixXd displacement = Eigen::MatrixXd::Random(3, mesh.node_count()) / 3.0;
  Eigen::MatrixXd quality = Eigen::MatrixXd::Random(1, mesh.element_count());
  pc::write_vtu(file, mesh, {{"displacement", displacement}}, {{"quality", quality}});
  const std::string xml = read_text(file);

  EXPECT_EQ(attribute(xml, "NumberOfPoints"), std::to_string(mesh.node_count()));
  EXPECT_EQ(attribute(xml, "NumberOfCells"), std::to_string(mesh.element_count()));
  const std::vector<double> points = data_array(xml.substr(xml.find("<Points>")), "");
  ASSERT_EQ(points.size(), 3u * static_cast<std::size_t>(mesh.node_count()));
  const std::vector<double> connectivity = data_array(xml, "Name=\"connectivity\"");
  const std::vector<double> offsets = data_array(xml, "Name=\"offsets\"");
  const std::vector<double> types = data_array(xml, "Name=\"types\"");
  ASSERT_EQ(connectivity.size(), 10u * static_cast<std::size_t>(mesh.element_count()));
  ASSERT_EQ(offsets.size(), static_cast<std::size_t>(mesh.element_count()));
  ASSERT_EQ(types.size(), static_cast<std::size_t>(mesh.element_count()));
  for (std::size_t e = 0; e < types.size(); ++e) {
    EXPECT_EQ(types[e], 24.0);
    EXPECT_EQ(offsets[e], 10.0 * static_cast<double>(e + 1));
  }
  auto point = [&](double id) {
    const std::size_t i = static_cast<std::size_t>(id);
    return Eigen::Vector3d(points[3 * i], points[3 * i + 1], points[3 * i + 2]);
  };
  // VTK_QUADRATIC_TETRA: points 4..9 are the midpoints of (0,1) (1,2) (2,0) (0,3) (1,3) (2,3).
  const int vtk_edges[6][2] = {{0, 1}, {1, 2}, {2, 0}, {0, 3}, {1, 3}, {2, 3}};
  for (int e = 0; e < mesh.element_count(); ++e) {
    const double* cell = &connectivity[10 * static_cast<std::size_t>(e)];
    for (int m = 0; m < 6; ++m) {
      const Eigen::Vector3d mid = 0.5 * (point(cell[vtk_edges[m][0]]) + point(cell[vtk_edges[m][1]]));
      EXPECT_LT((point(cell[4 + m]) - mid).norm(), 1e-15) << "element " << e << ", VTK edge " << m;
    }
    // Positive orientation as VTK expects: (p1-p0) x (p2-p0) . (p3-p0) > 0.
    const Eigen::Vector3d p0 = point(cell[0]);
    EXPECT_GT((point(cell[1]) - p0).cross(point(cell[2]) - p0).dot(point(cell[3]) - p0), 0.0);
  }
  // Point data: exact round trip of every value, in node order.
  const std::vector<double> u = data_array(xml, "Name=\"displacement\"");
  ASSERT_EQ(u.size(), static_cast<std::size_t>(displacement.size()));
  for (int i = 0; i < mesh.node_count(); ++i)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(u[3 * static_cast<std::size_t>(i) + static_cast<std::size_t>(c)], displacement(c, i));
  EXPECT_NE(xml.find("<PointData Vectors=\"displacement\">"), std::string::npos);
  const std::vector<double> q = data_array(xml, "Name=\"quality\"");
  ASSERT_EQ(q.size(), static_cast<std::size_t>(mesh.element_count()));
  EXPECT_EQ(q[3], quality(0, 3));
  std::filesystem::remove(file);
}

TEST(Vtu, Tet4CellTypeAndConnectivity) {
  const pc::Mesh mesh = shuffled(pc::test::cube_mesh(false));
  const proprio::test::ScratchFolder dir("proprio_vtu_test");
  const auto file = dir / "tet4.vtu";
  pc::write_vtu(file, mesh);
  const std::string xml = read_text(file);
  const std::vector<double> connectivity = data_array(xml, "Name=\"connectivity\"");
  ASSERT_EQ(connectivity.size(), 4u * static_cast<std::size_t>(mesh.element_count()));
  for (int e = 0; e < mesh.element_count(); ++e)
    for (int a = 0; a < 4; ++a) EXPECT_EQ(connectivity[4 * static_cast<std::size_t>(e) + static_cast<std::size_t>(a)], mesh.elements(a, e));
  for (double t : data_array(xml, "Name=\"types\"")) EXPECT_EQ(t, 10.0);
  EXPECT_EQ(xml.find("<PointData"), std::string::npos);  // no fields given, none written
  std::filesystem::remove(file);
}

TEST(Vtu, DisplacementOfModelHasClampedNodesZero) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true));
  Eigen::VectorXd x(model.n());
  for (int i = 0; i < model.n(); ++i) x(i) = 1.0 + i;
  const Eigen::Matrix3Xd u = pc::nodal_displacement(model, x);
  for (int node : model.clamped_nodes) EXPECT_EQ(u.col(node).norm(), 0.0);
  for (int i = 0; i < model.n(); ++i) {
    const int g = model.global_of_free[static_cast<std::size_t>(i)];
    EXPECT_EQ(u(g % 3, g / 3), x(i));
  }
  EXPECT_THROW(pc::nodal_displacement(model, Eigen::VectorXd::Zero(model.n() - 1)), pc::Error);
  const proprio::test::ScratchFolder dir("proprio_vtu_test");
  const auto file = dir / "model.vtu";
  pc::write_vtu_displacement(file, model, x);
  const std::vector<double> written = data_array(read_text(file), "Name=\"displacement\"");
  ASSERT_EQ(written.size(), 3u * static_cast<std::size_t>(model.mesh.node_count()));
  const int free_node = model.global_of_free[0] / 3;
  EXPECT_EQ(written[3 * static_cast<std::size_t>(free_node) + static_cast<std::size_t>(model.global_of_free[0] % 3)], x(0));
  std::filesystem::remove(file);
}

TEST(Vtu, PvdListsTimestepsInOrder) {
  const proprio::test::ScratchFolder dir("proprio_vtu_test");
  const auto file = dir / "file.pvd";
  pc::write_pvd(file, {{0.0, "snap/a.vtu"}, {0.125, "snap/b.vtu"}, {0.25, "snap/c&d.vtu"}});
  const std::string xml = read_text(file);
  EXPECT_NE(xml.find("<VTKFile type=\"Collection\""), std::string::npos);
  const std::regex dataset("<DataSet timestep=\"([^\"]*)\"[^>]*file=\"([^\"]*)\"/>");
  std::vector<std::pair<std::string, std::string>> found;
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), dataset); it != std::sregex_iterator(); ++it)
    found.emplace_back((*it)[1], (*it)[2]);
  ASSERT_EQ(found.size(), 3u);
  EXPECT_EQ(found[1], std::make_pair(std::string("0.125"), std::string("snap/b.vtu")));
  EXPECT_EQ(found[2].second, "snap/c&amp;d.vtu");  // XML-escaped
  std::filesystem::remove(file);
}

TEST(Vtu, RejectsMismatchedFields) {
  const pc::Mesh mesh = pc::test::cube_mesh(false);
  const proprio::test::ScratchFolder dir("proprio_vtu_test");
  const auto file = dir / "bad.vtu";
  EXPECT_THROW(pc::write_vtu(file, mesh, {{"u", Eigen::MatrixXd::Zero(3, mesh.node_count() - 1)}}), pc::Error);
  EXPECT_THROW(pc::write_vtu(file, mesh, {}, {{"q", Eigen::MatrixXd::Zero(1, mesh.element_count() + 1)}}), pc::Error);
  EXPECT_THROW(pc::write_vtu(file, mesh, {{"", Eigen::MatrixXd::Zero(1, mesh.node_count())}}), pc::Error);
  EXPECT_THROW(pc::write_vtu(file, mesh, {{"a", Eigen::MatrixXd::Zero(1, mesh.node_count())},
                                          {"a", Eigen::MatrixXd::Zero(1, mesh.node_count())}}),
               pc::Error);
  pc::Mesh broken = mesh;
  broken.elements(2, 1) = 99;
  EXPECT_THROW(pc::write_vtu(file, broken), pc::Error);
  EXPECT_THROW(pc::write_vtu("/nonexistent_dir/x.vtu", mesh), pc::Error);
  std::filesystem::remove(file);
}
