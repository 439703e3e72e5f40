#pragma once
// The names of a robot file that become C++ (docs/robot-file.md, "Names"): the robot's name is
// the generated namespace and the umbrella header's file name, each contact case's name a type
// and a header; chamber and IMU names only reach string literals. The rules are written here
// once; the robot-file parser applies them with the file, key and line, generate() and
// emit_headers() again for a robot built in code. Each function returns why a name is refused,
// or an empty string when it is usable.
#include <string>
#include <string_view>
#include <vector>

namespace proprio::codegen {

/// A C++ identifier proprio accepts for every name: [A-Za-z_][A-Za-z0-9_]*, at most 200
/// characters, not a keyword, no `__`, not `_` followed by an upper-case letter (both reserved for
/// the implementation).
std::string identifier_problem(std::string_view name);

/// The robot's name: an identifier, not a macro-like name, not a namespace the generated code
/// names unqualified (`Eigen`, `std`, `proprio`) and not the stem of a file it writes next to
/// `<robot>.hpp` (`info`, `cases`, `estimators`, ...).
std::string robot_name_problem(std::string_view robot);

/// Contact case `name` of robot `robot` whose cases are `cases` (all of them, `name` among them):
/// an identifier, not a macro-like name, not ending with `_` (a derived name would hold `__`),
/// not a name the generated code declares (a member of a
/// generated type, a type, namespace or file of the robot's folder), not the robot's name, and
/// not a name another case generates (`<case>_sensors`, the estimator aliases `<case>_<strategy>`).
std::string case_name_problem(std::string_view name, std::string_view robot, const std::vector<std::string>& cases);

/// The names the generated code declares or names itself, in the robot's namespace and inside
/// its types (so a case must not be called like one); exposed for the test that checks this list
/// against every identifier the emitter writes.
const std::vector<std::string>& generated_names();

/// The suffixes the generated code appends to a case's name: `_sensors` and one estimator alias
/// per strategy (`_augmented_kalman`, ...).
const std::vector<std::string>& case_suffixes();

}  // namespace proprio::codegen
