// check_generated_names(): names.hpp's rules where generated code is made from a robot that may
// not come from a robot file (a RobotSpec or GeneratedRobot built in code).
#include "proprio/codegen/emit.hpp"
#include "proprio/codegen/names.hpp"

namespace proprio::codegen {

void check_generated_names(const std::string& robot, const std::vector<std::string>& cases) {
  auto refuse = [](const std::string& what, const std::string& name, const std::string& why) {
    throw GenerateError(what + " '" + name + "' cannot name generated C++ code: " + why + " (docs/robot-file.md, \"Names\")");
  };
  if (const std::string why = robot_name_problem(robot); !why.empty()) refuse("robot", robot, why);
  for (std::size_t i = 0; i < cases.size(); ++i) {
    for (std::size_t j = 0; j < i; ++j)
      if (cases[j] == cases[i]) refuse("contact case", cases[i], "two cases have this name");
    if (const std::string why = case_name_problem(cases[i], robot, cases); !why.empty()) refuse("contact case", cases[i], why);
  }
}

}  // namespace proprio::codegen
