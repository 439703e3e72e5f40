// The rules for names that become C++ (names.hpp, docs/robot-file.md "Names").
#include "proprio/codegen/names.hpp"

#include <algorithm>
#include <set>

namespace proprio::codegen {
namespace {

bool contains(const std::vector<std::string>& list, std::string_view name) {
  return std::find(list.begin(), list.end(), name) != list.end();
}

const std::set<std::string, std::less<>>& keywords() {
  // C++20 keywords, alternative tokens, and the identifiers with a special meaning in some
  // context (final, override, import, module).
  static const std::set<std::string, std::less<>> k = {
      "alignas", "alignof", "and", "and_eq", "asm", "auto", "bitand", "bitor", "bool", "break", "case",
      "catch", "char", "char8_t", "char16_t", "char32_t", "class", "compl", "concept", "const",
      "consteval", "constexpr", "constinit", "const_cast", "continue", "co_await", "co_return",
      "co_yield", "decltype", "default", "delete", "do", "double", "dynamic_cast", "else", "enum",
      "explicit", "export", "extern", "false", "float", "for", "friend", "goto", "if", "inline", "int",
      "long", "mutable", "namespace", "new", "noexcept", "not", "not_eq", "nullptr", "operator", "or",
      "or_eq", "private", "protected", "public", "register", "reinterpret_cast", "requires", "return",
      "short", "signed", "sizeof", "static", "static_assert", "static_cast", "struct", "switch",
      "template", "this", "thread_local", "throw", "true", "try", "typedef", "typeid", "typename",
      "union", "unsigned", "using", "virtual", "void", "volatile", "wchar_t", "while", "xor", "xor_eq",
      "final", "override", "import", "module"};
  return k;
}

// A name that a header the generated code includes may define as an object-like macro: one
// without a lower-case letter (the macro convention: NULL, EOF, M_PI, EIGEN_..., PROPRIO_...), or
// one of the lower-case macros of the C library and of GCC's GNU modes.
std::string macro_problem(std::string_view name) {
  if (std::none_of(name.begin(), name.end(), [](char c) { return c >= 'a' && c <= 'z'; }))
    return "a name without a lower-case letter may be a macro (NULL, EOF, M_PI, EIGEN_...)";
  for (const char* m : {"errno", "stdin", "stdout", "stderr", "linux", "unix", "i386"})
    if (name == m) return "a macro of the C library or of the compiler";
  return {};
}

// The namespaces the generated code names unqualified from inside the robot's namespace, and the
// files and namespaces next to the case types in the robot's folder.
const std::vector<std::string>& robot_reserved() {
  static const std::vector<std::string> names = {"Eigen", "std", "proprio", "cases", "info", "detail", "full", "mesh",
                                                 "estimators"};
  return names;
}

}  // namespace

std::string identifier_problem(std::string_view name) {
  if (name.empty()) return "an empty name";
  if (name.size() > 200) return "longer than 200 characters (it names files, and a file name holds 255 bytes)";
  const auto alpha = [](char c) { return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_'; };
  if (!alpha(name[0])) return "not a C++ identifier: it must start with a letter or _";
  for (char c : name)
    if (!alpha(c) && !(c >= '0' && c <= '9'))
      return "not a C++ identifier: only letters, digits and _ are allowed";
  if (name.find("__") != std::string_view::npos) return "names holding __ are reserved for the C++ implementation";
  if (name.size() > 1 && name[0] == '_' && name[1] >= 'A' && name[1] <= 'Z')
    return "names starting with _ and an upper-case letter are reserved for the C++ implementation";
  if (keywords().count(name)) return "a C++ keyword";
  return {};
}

std::string robot_name_problem(std::string_view robot) {
  if (std::string p = identifier_problem(robot); !p.empty()) return p;
  if (std::string p = macro_problem(robot); !p.empty()) return p;
  if (contains(robot_reserved(), robot))
    return "the generated code uses '" + std::string(robot) + "' itself (a namespace it names, or a file next to <robot>.hpp)";
  return {};
}

const std::vector<std::string>& generated_names() {
  static const std::vector<std::string> names = {
      // namespaces, files and types of the robot's folder, and what the code names unqualified
      "Eigen", "std", "proprio", "robots", "cases", "info", "detail", "full", "mesh", "estimators", "strategies",
      "Matrix", "Map", "Dynamic", "Identity", "array", "tuple", "tuple_element_t", "size_t", "Estimator", "NoiseFor",
      "AugmentedKalman", "SteadyStateKalman", "StaticLeastSquares", "MomentumObserver",
      // cases
      "models", "sensors", "count", "transfer", "To", "From", "T", "transfer_data",
      // info
      "robot", "source_file", "source_hash", "generator", "units", "element", "mesh_size", "youngs_modulus",
      "poisson_ratio", "density", "rayleigh_mass", "rayleigh_stiffness", "dt", "length", "n", "nodes", "case_count",
      "chambers", "imus", "outputs", "rates", "placed", "placement_sigma_min", "case_names", "chamber_names",
      "imu_names", "output_names", "output_nodes", "imu_plate_nodes", "imu_sites", "imu_p_ij", "imu_p_jk",
      "imu_plate_sizes", "output_positions", "orientation_std_rad", "rate_std_rad_s", "force_scale_fraction",
      "force_walk_fraction", "process_fraction", "gyro_bias_rad_s",
      // the model type <case>
      "r", "q", "p", "contact_force_components", "contact_case", "pmi_structured", "name", "extra", "alpha", "beta",
      "energy_retained", "lowest_frequency_hz", "A1", "Af", "Ap", "Mr", "Cr", "Kr", "Brf", "Brp", "projection_gain",
      "U1_out", "Phi_out", "hankel_values", "reduced_hankel_values", "sigma2", "force_basis",
      "removed_force_directions", "force_scale", "d",
      // the sensor-set type <case>_sensors
      "model", "observable", "pressures", "hu1_rank", "augmented_rank", "lambda", "has_steady_state_gain", "HU1",
      "static_response", "HU2", "hu1_singular_values", "default_R_diagonal", "default_Qz_diagonal",
      "default_Cf_diagonal", "model_error_R", "static_gain", "steady_state_gain",
      // full::mesh and full::<case>
      "coordinates", "global_of_free", "node_data", "global_of_free_data", "U1", "Phi"};
  return names;
}

const std::vector<std::string>& case_suffixes() {
  static const std::vector<std::string> suffixes = {"_sensors", "_augmented_kalman", "_steady_state_kalman",
                                                    "_static_least_squares", "_momentum_observer"};
  return suffixes;
}

std::string case_name_problem(std::string_view name, std::string_view robot, const std::vector<std::string>& cases) {
  if (std::string p = identifier_problem(name); !p.empty()) return p;
  if (std::string p = macro_problem(name); !p.empty()) return p;
  if (name.back() == '_') return "it ends with _: the generated " + std::string(name) + "_sensors would hold __ (reserved)";
  if (contains(generated_names(), name))
    return "the generated code declares or uses '" + std::string(name) + "' itself (a member, type, namespace or file)";
  if (name == robot) return "it is the robot's name: its header would replace the robot's " + std::string(robot) + ".hpp";
  for (const std::string& other : cases)
    for (const std::string& suffix : case_suffixes())
      if (other + suffix == name)
        return "case '" + other + "' generates a type of that name (" + other + suffix + ")";
  return {};
}

}  // namespace proprio::codegen
