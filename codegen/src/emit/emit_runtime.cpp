// The generated cases as run-time-sized online types (runtime_model.hpp): the one mapping from a
// GeneratedCase to the model concept's matrices, which emit_headers() writes out as well.
#include "proprio/codegen/runtime_model.hpp"

namespace proprio::codegen {
namespace {

const GeneratedCase& case_at(const GeneratedRobot& robot, std::size_t index) {
  if (index >= robot.cases.size())
    throw GenerateError("internal: contact case " + std::to_string(index) + " of robot `" + robot.robot.name + "` (it has " +
                        std::to_string(robot.cases.size()) + ")");
  return robot.cases[index];
}

}  // namespace

DynamicModel runtime_model(const GeneratedRobot& robot, std::size_t index) {
  const GeneratedCase& c = case_at(robot, index);
  DynamicModel d;
  d.A1 = c.discrete.A1;
  d.Af = c.discrete.Af;
  d.Ap = c.discrete.Ap;
  d.Mr = c.model.Mr;
  d.Cr = c.model.Cr;
  d.Kr = c.model.Kr;
  d.Brf = c.model.Br_f;
  d.Brp = c.model.Br_p;
  d.projection_gain = c.projection_gain;
  d.U1_out = c.U1_out;
  d.Phi_out = c.Phi_out;
  d.dt = c.model.dt;
  d.contact_case = static_cast<int>(index);
  return d;
}

DynamicSensors runtime_sensors(const GeneratedRobot& robot, std::size_t index) {
  const GeneratedCase& c = case_at(robot, index);
  DynamicSensors s;
  s.HU1 = c.HU1;
  s.static_response = c.static_response;
  s.imus = static_cast<int>(robot.plates.size());
  s.rates = robot.rates;
  return s;
}

DynamicNoise runtime_default_noise(const GeneratedRobot& robot, std::size_t index) {
  const GeneratedCase& c = case_at(robot, index);
  DynamicNoise n = DynamicNoise::make(c.R_diagonal.asDiagonal(), c.Qz_diagonal.asDiagonal(), c.Cf_diagonal.asDiagonal());
  if (!n.valid())
    throw GenerateError("the default noise of case `" + c.model.name + "` is not positive definite (" + to_string(n.status()) + ")");
  return n;
}

}  // namespace proprio::codegen
