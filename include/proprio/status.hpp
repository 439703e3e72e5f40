// proprio online side: status codes returned by every construction check and every step.
// The online side never throws (hard real-time loop); each failure is a value of Status.
#pragma once

#include <cstdint>

namespace proprio {

enum class Status : std::uint8_t {
  ok = 0,             ///< step: predict + full measurement update; construction: valid
  masked,             ///< step: some IMUs masked, their rows were not used (partial update)
  predict_only,       ///< step: every IMU masked (or no measurement rows): prediction only
  rejected_nan,       ///< step: NaN/Inf in the input; state left exactly as before the call
  outlier_rejected,   ///< step: chi-square innovation gate fired; prediction kept, counted
  not_initialized,    ///< the object was not validly constructed; the step did nothing
  numerical_failure,  ///< a factorization failed (S or a gain not SPD); state left unchanged
  size_mismatch,      ///< run-time sizes disagree (dynamic-size path, construction or step)
  invalid_noise,      ///< a noise matrix is not symmetric positive definite (or Qz/Cf not PSD)
  not_converged,      ///< the Riccati solver (steady-state gain) did not converge
  invalid_argument,   ///< a scalar option is out of range (gate probability, gains, dt)
  invalid_model       ///< the model's matrices contradict what its type declares (pmi_structured)
};

/// True when the step's result can be used (the state was advanced by the model).
constexpr bool advanced(Status s) noexcept {
  return s == Status::ok || s == Status::masked || s == Status::predict_only ||
         s == Status::outlier_rejected;
}

constexpr const char* to_string(Status s) noexcept {
  switch (s) {
    case Status::ok: return "ok";
    case Status::masked: return "masked";
    case Status::predict_only: return "predict_only";
    case Status::rejected_nan: return "rejected_nan";
    case Status::outlier_rejected: return "outlier_rejected";
    case Status::not_initialized: return "not_initialized";
    case Status::numerical_failure: return "numerical_failure";
    case Status::size_mismatch: return "size_mismatch";
    case Status::invalid_noise: return "invalid_noise";
    case Status::not_converged: return "not_converged";
    case Status::invalid_argument: return "invalid_argument";
    case Status::invalid_model: return "invalid_model";
  }
  return "unknown";
}

}  // namespace proprio
