// Matrix Market writer/reader (exact round trip, symmetric storage, clear errors) and the
// `proprio export` bundle (all files, consistent dimensions, values equal to the model's).
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/matrix_market.hpp"
#include "sim_test_models.hpp"
#include "support/scratch_files.hpp"

namespace pc = proprio::codegen;
using pc::SparseMatrix;

namespace {

std::filesystem::path temp(const std::string& name) {
  static const proprio::test::ScratchFolder dir("proprio_mm_test");
  return dir / name;
}

void write_text(const std::filesystem::path& file, const std::string& text) {
  std::ofstream(file) << text;
}

/// Same shape, same stored pattern, same values bit for bit (so -0.0 and 0.0 differ).
void expect_identical(const SparseMatrix& a, const SparseMatrix& b) {
  ASSERT_EQ(a.rows(), b.rows());
  ASSERT_EQ(a.cols(), b.cols());
  ASSERT_EQ(a.nonZeros(), b.nonZeros());
  SparseMatrix ac = a, bc = b;
  ac.makeCompressed();
  bc.makeCompressed();
  for (int j = 0; j < ac.outerSize(); ++j) {
    SparseMatrix::InnerIterator ia(ac, j), ib(bc, j);
    for (; ia && ib; ++ia, ++ib) {
      ASSERT_EQ(ia.row(), ib.row()) << "column " << j;
      ASSERT_EQ(std::memcmp(&ia.valueRef(), &ib.valueRef(), sizeof(double)), 0)
          << "entry (" << ia.row() << ", " << j << "): " << ia.value() << " vs " << ib.value();
    }
    ASSERT_FALSE(ia || ib) << "column " << j;
  }
}

SparseMatrix awkward_matrix(int rows, int cols, std::uint64_t seed) {
  // Values whose shortest decimal form is long or extreme: the round trip must be exact.
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::vector<Eigen::Triplet<double>> t;
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j)
      if ((i * 7 + j * 3) % 5 == 0) t.emplace_back(i, j, uniform(rng) * std::pow(10.0, (i + j) % 40 - 20));
  t.emplace_back(0, 0, 1.0 / 3.0);
  t.emplace_back(rows - 1, cols - 1, std::numeric_limits<double>::denorm_min());
  t.emplace_back(rows - 1, 0, -std::numeric_limits<double>::max());
  t.emplace_back(0, cols - 1, 0.1 + 0.2);
  SparseMatrix m(rows, cols);
  m.setFromTriplets(t.begin(), t.end());
  m.coeffRef(1, 1) = 0.0;  // an explicitly stored zero keeps its place in the pattern
  return m;
}

}  // namespace

TEST(MatrixMarket, GeneralRoundTripIsExactToTheBit) {
  const SparseMatrix m = awkward_matrix(17, 11, 1);
  const auto file = temp("general.mtx");
  pc::write_matrix_market(file, m, pc::MatrixMarketSymmetry::general, "a comment\nsecond line");
  std::ifstream in(file);
  std::string header, comment;
  std::getline(in, header);
  std::getline(in, comment);
  EXPECT_EQ(header, "%%MatrixMarket matrix coordinate real general");
  EXPECT_EQ(comment, "% a comment");
  expect_identical(pc::read_matrix_market(file), m);
  std::filesystem::remove(file);
}

TEST(MatrixMarket, SymmetricStoresLowerTriangleAndReadsBackFull) {
  const SparseMatrix a = awkward_matrix(12, 12, 2);
  const SparseMatrix s = SparseMatrix(a + SparseMatrix(a.transpose()));
  ASSERT_TRUE(pc::is_exactly_symmetric(s));
  const auto file = temp("symmetric.mtx");
  pc::write_matrix_market(file, s, pc::MatrixMarketSymmetry::symmetric);
  std::ifstream in(file);
  std::string header, size_line;
  std::getline(in, header);
  std::getline(in, size_line);
  EXPECT_EQ(header, "%%MatrixMarket matrix coordinate real symmetric");
  long rows = 0, cols = 0, entries = 0;
  std::istringstream(size_line) >> rows >> cols >> entries;
  long lower = 0;
  for (int j = 0; j < s.outerSize(); ++j)
    for (SparseMatrix::InnerIterator it(s, j); it; ++it) lower += it.row() >= it.col();
  EXPECT_EQ(entries, lower);
  EXPECT_LT(entries, s.nonZeros());
  expect_identical(pc::read_matrix_market(file), s);
  std::filesystem::remove(file);
}

TEST(MatrixMarket, RefusesToWriteAnAsymmetricMatrixAsSymmetric) {
  SparseMatrix m = awkward_matrix(6, 6, 3);
  EXPECT_FALSE(pc::is_exactly_symmetric(m));
  EXPECT_THROW(pc::write_matrix_market(temp("bad.mtx"), m, pc::MatrixMarketSymmetry::symmetric), pc::Error);
  EXPECT_THROW(pc::write_matrix_market(temp("bad.mtx"), awkward_matrix(4, 5, 3), pc::MatrixMarketSymmetry::symmetric),
               pc::Error);
  EXPECT_THROW(pc::write_matrix_market("/nonexistent_dir/m.mtx", m), pc::Error);
  std::filesystem::remove(temp("bad.mtx"));
}

TEST(MatrixMarket, ReadsOtherWritersFilesAndSumsDuplicates) {
  const auto file = temp("foreign.mtx");
  write_text(file,
             "%%MatrixMarket matrix coordinate integer symmetric\n% from elsewhere\n\n"
             "3 3 4\n1 1 2\n3 1 -1\n3 1 -1\n2 2 +5\n");
  const SparseMatrix m = pc::read_matrix_market(file);
  EXPECT_EQ(m.coeff(0, 0), 2.0);
  EXPECT_EQ(m.coeff(2, 0), -2.0);
  EXPECT_EQ(m.coeff(0, 2), -2.0);
  EXPECT_EQ(m.coeff(1, 1), 5.0);
  write_text(file, "%%MatrixMarket matrix coordinate pattern general\n2 3 2\n1 3\n2 1\n");
  const SparseMatrix p = pc::read_matrix_market(file);
  EXPECT_EQ(p.cols(), 3);
  EXPECT_EQ(p.coeff(0, 2), 1.0);
  EXPECT_EQ(p.coeff(1, 0), 1.0);
  std::filesystem::remove(file);
}

TEST(MatrixMarket, BadFilesGiveErrorsNamingTheLine) {
  const auto file = temp("broken.mtx");
  auto message = [&](const std::string& text) {
    write_text(file, text);
    try {
      pc::read_matrix_market(file);
    } catch (const pc::Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message("hello\n1 1 0\n").find("line 1"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix array real general\n1 1\n1\n").find("coordinate"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate complex general\n1 1 0\n").find("complex"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate real general\n2 2 1\n3 1 1.0\n").find("line 3"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate real general\n2 2 2\n1 1 1.0\n").find("announces 2"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 x\n").find("line 3"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate real general\n2 2 1\n1 1 1\n2 2 2\n").find("more entries"), std::string::npos);
  EXPECT_NE(message("%%MatrixMarket matrix coordinate real symmetric\n2 2 1\n1 2 1\n").find("lower triangle"), std::string::npos);
  EXPECT_NE(message("").find("empty"), std::string::npos);
  EXPECT_THROW(pc::read_matrix_market(temp("does_not_exist.mtx")), pc::Error);
  std::filesystem::remove(file);
}

TEST(Export, WritesAllFilesWithConsistentDimensions) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(true), 100.0, 0.01, 0.5, 0.002);
  const auto dir = temp("export");
  std::filesystem::remove_all(dir);
  const pc::ExportedFiles files = pc::export_model(model, "double", dir, "cube");
  for (const auto& f : {files.M, files.K, files.A_e, files.B_p, files.model_json})
    ASSERT_TRUE(std::filesystem::exists(f)) << f;
  expect_identical(pc::read_matrix_market(files.M), model.M);
  expect_identical(pc::read_matrix_market(files.K), model.K);
  expect_identical(pc::read_matrix_market(files.A_e), model.contacts[1].A_e);
  expect_identical(pc::read_matrix_market(files.B_p), model.B_p);
  std::ifstream mh(files.M);
  std::string header;
  std::getline(mh, header);
  EXPECT_EQ(header, "%%MatrixMarket matrix coordinate real symmetric");

  const auto j = nlohmann::json::parse(std::ifstream(files.model_json));
  const int n = model.n();
  EXPECT_EQ(j["n"], n);
  EXPECT_EQ(j["q"], 3);
  EXPECT_EQ(j["p"], 1);
  EXPECT_EQ(j["case"], "double");
  EXPECT_EQ(j["case_index"], 1);
  EXPECT_EQ(j["robot"], "cube");
  EXPECT_EQ(j["dt"].get<double>(), model.dt);
  EXPECT_EQ(j["rayleigh"]["mass"].get<double>(), 0.5);
  EXPECT_EQ(j["rayleigh"]["stiffness"].get<double>(), 0.002);
  EXPECT_EQ(j["global_of_free"].get<std::vector<int>>(), model.global_of_free);
  EXPECT_EQ(j["clamped_nodes"].get<std::vector<int>>(), model.clamped_nodes);
  ASSERT_EQ(j["nodes"].size(), static_cast<std::size_t>(model.mesh.node_count()));
  EXPECT_EQ(j["nodes"][7][2].get<double>(), model.mesh.nodes(2, 7));
  ASSERT_EQ(j["elements"].size(), static_cast<std::size_t>(model.mesh.element_count()));
  EXPECT_EQ(j["elements"][0].size(), 10u);
  EXPECT_EQ(j["element"], "tet10");
  EXPECT_EQ(j["chambers"], std::vector<std::string>{"c0"});
  EXPECT_EQ(j["contact"]["nodes"].get<std::vector<int>>(), model.contacts[1].nodes);
  // Every free dof is a dof of a node that is not clamped, each exactly once.
  std::vector<int> seen(3 * static_cast<std::size_t>(model.mesh.node_count()), 0);
  for (int g : model.global_of_free) ++seen[static_cast<std::size_t>(g)];
  for (int node : model.clamped_nodes)
    for (int c = 0; c < 3; ++c) EXPECT_EQ(seen[3 * static_cast<std::size_t>(node) + static_cast<std::size_t>(c)], 0);
  std::filesystem::remove_all(dir);
}

TEST(Export, UnknownCaseNamesTheAvailableOnes) {
  const pc::FemModel model = pc::test::spring_model(pc::test::cube_mesh(false));
  try {
    pc::export_model(model, "elbow", temp("export_bad"), "cube");
    FAIL() << "no error";
  } catch (const pc::ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("top"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(temp("export_bad") / "M.mtx"));
}
