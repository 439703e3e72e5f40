// The reduction file: one JSON document per robot holding every contact case's reduced model
// (docs/reduction.md describes every key). Doubles are written in nlohmann's shortest
// round-trip form, so reading gives back bit-identical numbers; matrices are arrays of rows, which
// numpy.array(...) and MATLAB's jsondecode turn into matrices directly.
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "proprio/codegen/reduce.hpp"

namespace proprio::codegen {
namespace {

using json = nlohmann::json;
constexpr int kFormatVersion = 1;

json matrix_json(const Eigen::MatrixXd& A) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < A.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < A.cols(); ++j) row.push_back(A(i, j));
    rows.push_back(std::move(row));
  }
  return rows;
}

json vector_json(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

/// Reads keys with errors that name the file and the key path.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& where, const std::string& what) const {
    throw ReductionError("reduction file " + file_ + ": " + where + ": " + what);
  }
  const json& at(const json& j, const std::string& key, const std::string& where) const {
    if (!j.is_object() || !j.contains(key)) fail(where, "missing key '" + key + "'");
    return j.at(key);
  }
  double number(const json& j, const std::string& key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_number()) fail(where + "." + key, "expected a number");
    return v.get<double>();
  }
  int integer(const json& j, const std::string& key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_number_integer()) fail(where + "." + key, "expected an integer");
    return v.get<int>();
  }
  std::string text(const json& j, const std::string& key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_string()) fail(where + "." + key, "expected a string");
    return v.get<std::string>();
  }
  Eigen::VectorXd vector(const json& j, const std::string& key, const std::string& where) const {
    const json& v = at(j, key, where);
    if (!v.is_array()) fail(where + "." + key, "expected an array of numbers");
    Eigen::VectorXd out(static_cast<Eigen::Index>(v.size()));
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!v[i].is_number()) fail(where + "." + key, "entry " + std::to_string(i) + " is not a number");
      out(static_cast<Eigen::Index>(i)) = v[i].get<double>();
    }
    return out;
  }
  Eigen::MatrixXd matrix(const json& j, const std::string& key, const std::string& where, Eigen::Index rows,
                         Eigen::Index cols) const {
    const json& v = at(j, key, where);
    const std::string w = where + "." + key;
    if (!v.is_array() || static_cast<Eigen::Index>(v.size()) != rows)
      fail(w, "expected an array of " + std::to_string(rows) + " rows");
    Eigen::MatrixXd out(rows, cols);
    for (Eigen::Index i = 0; i < rows; ++i) {
      const json& row = v[static_cast<std::size_t>(i)];
      if (!row.is_array() || static_cast<Eigen::Index>(row.size()) != cols)
        fail(w, "row " + std::to_string(i) + " must have " + std::to_string(cols) + " numbers");
      for (Eigen::Index c = 0; c < cols; ++c) {
        const json& x = row[static_cast<std::size_t>(c)];
        if (!x.is_number()) fail(w, "entry (" + std::to_string(i) + ", " + std::to_string(c) + ") is not a number");
        out(i, c) = x.get<double>();
      }
    }
    return out;
  }

 private:
  std::string file_;
};

}  // namespace

ReductionFile make_reduction_file(const ReductionResult& result, const FemModel& model) {
  ReductionFile f;
  f.robot = result.robot;
  f.n = model.n();
  f.dt = model.dt;
  f.alpha = model.material.rayleigh_mass;
  f.beta = model.material.rayleigh_stiffness;
  f.global_of_free = model.global_of_free;
  f.models = result.models;
  for (const auto& m : result.models) f.discrete.push_back(discretize(m));
  for (const auto& c : result.cases) f.errors.push_back(c.errors);
  return f;
}

void write_reduction_file(const std::filesystem::path& file, const ReductionFile& contents) {
  if (contents.discrete.size() != contents.models.size() || contents.errors.size() != contents.models.size())
    throw ReductionError("reduction file: one discrete model and one error record per case expected");
  json j;
  j["format"] = "proprio-reduction";
  j["version"] = kFormatVersion;
  j["robot"] = contents.robot;
  j["n"] = contents.n;
  j["dt"] = contents.dt;
  j["rayleigh"] = {{"mass", contents.alpha}, {"stiffness", contents.beta}};
  j["free_dofs"] = contents.global_of_free;
  j["cases"] = json::array();
  for (std::size_t c = 0; c < contents.models.size(); ++c) {
    const ReducedModel& m = contents.models[c];
    const ReducedDiscreteModel& d = contents.discrete[c];
    const ReductionErrors& e = contents.errors[c];
    json k;
    k["case"] = m.name;
    k["route"] = route_name(m.route);
    k["n"] = m.n;
    k["r"] = m.r;
    k["force_inputs"] = m.force_inputs;
    k["pressure_inputs"] = m.pressure_inputs;
    k["output"] = m.all_positions ? "positions" : "sensors";
    k["energy_target"] = m.energy_target;
    k["energy_retained"] = m.energy_retained;
    k["energy_order"] = m.energy_order;
    k["basis_size"] = m.basis_size;
    k["modes_used"] = m.modes_used;
    k["time_s"] = m.time_s;
    k["hankel_values"] = vector_json(m.hankel_values);
    k["reduced_hankel_values"] = vector_json(m.reduced_hankel_values);
    k["natural_frequencies_hz"] = vector_json(m.natural_frequencies_hz);
    k["input_weights"] = vector_json(m.input_weights);
    k["Mr"] = matrix_json(m.Mr);
    k["Kr"] = matrix_json(m.Kr);
    k["Cr"] = matrix_json(m.Cr);
    k["Br_f"] = matrix_json(m.Br_f);
    k["Br_p"] = matrix_json(m.Br_p);
    k["sigma2"] = vector_json(m.sigma2);
    k["U1"] = matrix_json(m.U1);
    k["U2"] = matrix_json(m.U2);
    k["discrete"] = {{"dt", d.dt}, {"A1", matrix_json(d.A1)}, {"Af", matrix_json(d.Af)}, {"Ap", matrix_json(d.Ap)}};
    k["errors"] = {{"band_hz", {e.band_min_hz, e.band_max_hz}},
                   {"sample_hz", e.sample_hz},
                   {"freq_error_max", e.freq_error_max},
                   {"freq_error_at_hz", e.freq_error_at_hz},
                   {"time_steps", e.time_steps},
                   {"time_error_rel_rms", e.time_error_rel_rms}};
    j["cases"].push_back(std::move(k));
  }
  std::ofstream out(file);
  if (!out) throw ReductionError("reduction file " + file.string() + ": cannot open for writing");
  out << j.dump(1) << '\n';
  if (!out) throw ReductionError("reduction file " + file.string() + ": write failed");
}

ReductionFile read_reduction_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw ReductionError("reduction file " + file.string() + ": cannot open");
  json j;
  try {
    j = json::parse(in);
  } catch (const json::parse_error& e) {
    throw ReductionError("reduction file " + file.string() + ": not valid JSON (" + e.what() + ")");
  }
  const Reader R(file.string());
  if (R.text(j, "format", "top level") != "proprio-reduction")
    R.fail("format", "expected \"proprio-reduction\"");
  if (R.integer(j, "version", "top level") != kFormatVersion)
    R.fail("version", "unsupported version (this reader knows " + std::to_string(kFormatVersion) + ")");
  ReductionFile f;
  f.robot = R.text(j, "robot", "top level");
  f.n = R.integer(j, "n", "top level");
  f.dt = R.number(j, "dt", "top level");
  const json& ray = R.at(j, "rayleigh", "top level");
  f.alpha = R.number(ray, "mass", "rayleigh");
  f.beta = R.number(ray, "stiffness", "rayleigh");
  const json& dofs = R.at(j, "free_dofs", "top level");
  if (!dofs.is_array()) R.fail("free_dofs", "expected an array of integers");
  for (const auto& d : dofs) {
    if (!d.is_number_integer()) R.fail("free_dofs", "expected integers");
    f.global_of_free.push_back(d.get<int>());
  }
  const json& cases = R.at(j, "cases", "top level");
  if (!cases.is_array()) R.fail("cases", "expected an array");
  for (std::size_t c = 0; c < cases.size(); ++c) {
    const json& k = cases[c];
    const std::string w = "cases[" + std::to_string(c) + "]";
    ReducedModel m;
    m.name = R.text(k, "case", w);
    const std::string route = R.text(k, "route", w);
    if (route != "dense" && route != "ritz") R.fail(w + ".route", "expected \"dense\" or \"ritz\"");
    m.route = route == "dense" ? ReductionRoute::dense : ReductionRoute::ritz;
    m.n = R.integer(k, "n", w);
    m.r = R.integer(k, "r", w);
    if (m.n != f.n || m.r < 1 || m.r > m.n) R.fail(w, "n or r out of range");
    m.force_inputs = R.integer(k, "force_inputs", w);
    m.pressure_inputs = R.integer(k, "pressure_inputs", w);
    const std::string output = R.text(k, "output", w);
    if (output != "positions" && output != "sensors") R.fail(w + ".output", "expected \"positions\" or \"sensors\"");
    m.all_positions = output == "positions";
    m.alpha = f.alpha;
    m.beta = f.beta;
    m.dt = f.dt;
    m.energy_target = R.number(k, "energy_target", w);
    m.energy_retained = R.number(k, "energy_retained", w);
    m.energy_order = R.integer(k, "energy_order", w);
    m.basis_size = R.integer(k, "basis_size", w);
    m.modes_used = R.integer(k, "modes_used", w);
    m.time_s = R.number(k, "time_s", w);
    m.hankel_values = R.vector(k, "hankel_values", w);
    m.reduced_hankel_values = R.vector(k, "reduced_hankel_values", w);
    m.natural_frequencies_hz = R.vector(k, "natural_frequencies_hz", w);
    m.input_weights = R.vector(k, "input_weights", w);
    const int r = m.r, q = m.force_inputs, p = m.pressure_inputs;
    m.Mr = R.matrix(k, "Mr", w, r, r);
    m.Kr = R.matrix(k, "Kr", w, r, r);
    m.Cr = R.matrix(k, "Cr", w, r, r);
    m.Br_f = R.matrix(k, "Br_f", w, r, q);
    m.Br_p = R.matrix(k, "Br_p", w, r, p);
    m.sigma2 = R.vector(k, "sigma2", w);
    m.U1 = R.matrix(k, "U1", w, m.n, r);
    m.U2 = R.matrix(k, "U2", w, m.n, m.sigma2.size());
    if (m.input_weights.size() != q + p) R.fail(w + ".input_weights", "expected one weight per input");
    const json& dj = R.at(k, "discrete", w);
    ReducedDiscreteModel d;
    d.dt = R.number(dj, "dt", w + ".discrete");
    d.A1 = R.matrix(dj, "A1", w + ".discrete", 2 * r, 2 * r);
    d.Af = R.matrix(dj, "Af", w + ".discrete", 2 * r, q);
    d.Ap = R.matrix(dj, "Ap", w + ".discrete", 2 * r, p);
    const json& ej = R.at(k, "errors", w);
    ReductionErrors e;
    const Eigen::VectorXd band = R.vector(ej, "band_hz", w + ".errors");
    if (band.size() != 2) R.fail(w + ".errors.band_hz", "expected [min, max]");
    e.band_min_hz = band(0);
    e.band_max_hz = band(1);
    const Eigen::VectorXd samples = R.vector(ej, "sample_hz", w + ".errors");
    e.sample_hz.assign(samples.data(), samples.data() + samples.size());
    e.freq_error_max = R.number(ej, "freq_error_max", w + ".errors");
    e.freq_error_at_hz = R.number(ej, "freq_error_at_hz", w + ".errors");
    e.time_steps = R.integer(ej, "time_steps", w + ".errors");
    e.time_error_rel_rms = R.number(ej, "time_error_rel_rms", w + ".errors");
    f.models.push_back(std::move(m));
    f.discrete.push_back(std::move(d));
    f.errors.push_back(std::move(e));
  }
  return f;
}

}  // namespace proprio::codegen
