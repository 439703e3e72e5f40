// `proprio export`: the clamped model of one contact case as Matrix Market files + model.json
// (format documented in docs/simulate-output.md, "export").
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/output_folder.hpp"
#include "proprio/codegen/error.hpp"
#include "proprio/codegen/matrix_market.hpp"

namespace proprio::codegen {

namespace {

const char* element_name(ElementType type) { return type == ElementType::tet4 ? "tet4" : "tet10"; }

void check_model_dimensions(const FemModel& model, int case_index) {
  const int n = model.n();
  auto check = [&](const SparseMatrix& m, int rows, int cols, const char* name) {
    if (m.rows() != rows || m.cols() != cols)
      throw ModelError("export: " + std::string(name) + " is " + std::to_string(m.rows()) + " x " +
                       std::to_string(m.cols()) + ", expected " + std::to_string(rows) + " x " +
                       std::to_string(cols) + " (n = " + std::to_string(n) + " free dofs)");
  };
  check(model.M, n, n, "M");
  check(model.K, n, n, "K");
  check(model.contacts[static_cast<std::size_t>(case_index)].A_e, n, 3, "A_e");
  // B_p may be left empty (0 x 0) by a model without chambers.
  if (model.p() > 0 || model.B_p.size() > 0) check(model.B_p, n, model.p(), "B_p");
}

}  // namespace

ExportedFiles export_model(const FemModel& model, const std::string& case_name,
                           const std::filesystem::path& out_dir, const std::string& robot_name) {
  const int case_index = model.contact_index(case_name);  // throws ModelError listing names
  check_model_dimensions(model, case_index);
  const ContactGroup& contact = model.contacts[static_cast<std::size_t>(case_index)];

  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw Error("export: cannot create " + out_dir.string() + ": " + ec.message());

  ExportedFiles files{out_dir / "M.mtx", out_dir / "K.mtx", out_dir / "A_e.mtx",
                      out_dir / "B_p.mtx", out_dir / "model.json"};
  for (const auto* f : {&files.M, &files.K, &files.A_e, &files.B_p, &files.model_json})
    detail::check_inside(out_dir, *f, "export");
  const std::string origin = "proprio export" + (robot_name.empty() ? "" : ": robot " + robot_name) +
                             ", contact case '" + case_name + "'\n" +
                             "rows/columns: free dofs in the order of model.json global_of_free\n";
  // M and K are assembled symmetric; store them as such when they are so to the bit, otherwise
  // keep every entry (general) rather than silently symmetrising them.
  auto symmetry_of = [](const SparseMatrix& m) {
    return is_exactly_symmetric(m) ? MatrixMarketSymmetry::symmetric : MatrixMarketSymmetry::general;
  };
  const MatrixMarketSymmetry m_symmetry = symmetry_of(model.M);
  const MatrixMarketSymmetry k_symmetry = symmetry_of(model.K);
  write_matrix_market(files.M, model.M, m_symmetry, origin + "M: consistent mass matrix (kg)");
  write_matrix_market(files.K, model.K, k_symmetry, origin + "K: stiffness matrix (N/m)");
  write_matrix_market(files.A_e, contact.A_e, MatrixMarketSymmetry::general,
                      origin + "A_e: contact-group load matrix, nodal load = A_e f, f in N (eq. 2.2)");
  const SparseMatrix B_p = model.p() > 0 ? model.B_p : SparseMatrix(model.n(), 0);
  write_matrix_market(files.B_p, B_p, MatrixMarketSymmetry::general,
                      origin + "B_p: chamber load matrix, nodal load = B_p p, p in Pa (m^2)");

  using nlohmann::json;
  auto symmetry_name = [](MatrixMarketSymmetry s) {
    return s == MatrixMarketSymmetry::symmetric ? "symmetric" : "general";
  };
  json j;
  j["format"] = "proprio-export";
  j["version"] = 1;
  j["robot"] = robot_name;
  j["case"] = case_name;
  j["case_index"] = case_index;
  j["n"] = model.n();
  j["q"] = model.q();
  j["p"] = model.p();
  j["dt"] = model.dt;
  j["rayleigh"] = {{"mass", model.material.rayleigh_mass},
                   {"stiffness", model.material.rayleigh_stiffness}};
  j["material"] = {{"youngs_modulus", model.material.youngs_modulus},
                   {"poisson_ratio", model.material.poisson_ratio},
                   {"density", model.material.density}};
  j["element"] = element_name(model.mesh.element);
  j["dof_numbering"] =
      "0-based: global dof = 3 * node + component (0 = x, 1 = y, 2 = z); row/column i of M, K, "
      "A_e, B_p (1-based i + 1 in the .mtx files) is global dof global_of_free[i]; clamped "
      "nodes have no free dof";
  j["global_of_free"] = model.global_of_free;
  j["clamped_nodes"] = model.clamped_nodes;
  json nodes = json::array();
  for (int i = 0; i < model.mesh.node_count(); ++i)
    nodes.push_back({model.mesh.nodes(0, i), model.mesh.nodes(1, i), model.mesh.nodes(2, i)});
  j["node_count"] = model.mesh.node_count();
  j["nodes"] = std::move(nodes);
  json elements = json::array();
  for (int e = 0; e < model.mesh.element_count(); ++e) {
    json element = json::array();
    for (int a = 0; a < model.mesh.elements.rows(); ++a) element.push_back(model.mesh.elements(a, e));
    elements.push_back(std::move(element));
  }
  j["elements"] = std::move(elements);
  j["element_node_order"] =
      "tet4: v0..v3 positively oriented; tet10: v0..v3 then edge mid-nodes (0,1) (1,2) (0,2) "
      "(0,3) (1,3) (2,3)";
  j["contact"] = {{"name", contact.name}, {"nodes", contact.nodes}};
  json contact_names = json::array();
  for (const ContactGroup& c : model.contacts) contact_names.push_back(c.name);
  j["contacts"] = std::move(contact_names);
  json chamber_names = json::array();
  for (const Chamber& c : model.chambers) chamber_names.push_back(c.name);
  j["chambers"] = std::move(chamber_names);
  j["files"] = {{"M", files.M.filename().string()},
                {"K", files.K.filename().string()},
                {"A_e", files.A_e.filename().string()},
                {"B_p", files.B_p.filename().string()}};
  j["storage"] = {{"M", symmetry_name(m_symmetry)},
                  {"K", symmetry_name(k_symmetry)},
                  {"A_e", "general"},
                  {"B_p", "general"}};
  j["units"] = {{"M", "kg"}, {"K", "N/m"}, {"A_e", "1 (nodal N per N of contact force)"},
                {"B_p", "m^2 (nodal N per Pa)"}, {"nodes", "m"}, {"dt", "s"},
                {"rayleigh.mass", "1/s"}, {"rayleigh.stiffness", "s"}};

  std::ofstream out(files.model_json);
  if (!out) throw Error("export: cannot open " + files.model_json.string() + " for writing");
  out << j.dump(1) << '\n';
  if (!out) throw Error("export: writing " + files.model_json.string() + " failed");
  return files;
}

}  // namespace proprio::codegen
