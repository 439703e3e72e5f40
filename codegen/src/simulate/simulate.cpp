// The full-order PMI scheme (MATH.md §2): PmiSimulator.
#include <cmath>
#include <optional>

#include "proprio/codegen/error.hpp"
#include "proprio/codegen/simulate.hpp"
#include "proprio/codegen/sparse_cholesky.hpp"

namespace proprio::codegen {

namespace {

void check_square(const SparseMatrix& m, Eigen::Index n, const char* name) {
  if (m.rows() != n || m.cols() != n)
    throw Error(std::string("PMI: ") + name + " is " + std::to_string(m.rows()) + " x " +
                std::to_string(m.cols()) + ", expected " + std::to_string(n) + " x " +
                std::to_string(n));
}

}  // namespace

struct PmiSimulator::Impl {
  double dt = 0.0;
  SparseMatrix M, K, M2;
  std::vector<SparseMatrix> contact_loads;  // A_e of each contact case (n x 3)
  SparseMatrix B_p;                         // n x p
  Eigen::VectorXd body_load;                // n, or empty (FemModel::body_load)
  int chambers = 0;
  bool from_model = false;
  int contact_case = -1;
  std::optional<SparseCholesky> M1;
  Eigen::VectorXd x, v, v_next, u, rhs;
  mutable Eigen::VectorXd work;
  long steps = 0;

  void setup(const SparseMatrix& C) {
    const Eigen::Index n = M.rows();
    if (n == 0) throw Error("PMI: the model has no free degree of freedom");
    check_square(M, n, "M");
    check_square(K, n, "K");
    check_square(C, n, "C");
    if (!(dt > 0.0) || !std::isfinite(dt))
      throw Error("PMI: the time step must be positive, got " + std::to_string(dt));
    // MATH.md §2: M1 = M/T + C/2 + K T/4, M2 = -M/T + C/2 + K T/4.
    const SparseMatrix M1_matrix = (1.0 / dt) * M + 0.5 * C + (0.25 * dt) * K;
    M2 = (-1.0 / dt) * M + 0.5 * C + (0.25 * dt) * K;
    M1.emplace(M1_matrix, "PMI: M/T + C/2 + K T/4 (n = " + std::to_string(n) + ")",
               "are M and K symmetric positive definite, i.e. is the model clamped?", SparseCholesky::Form::supernodal);
    x = v = v_next = u = rhs = work = Eigen::VectorXd::Zero(n);
  }

  void advance() {
    // M1 v_{k+1} = u_k - M2 v_k - K x_k;  x_{k+1} = x_k + (T/2)(v_k + v_{k+1}).
    rhs = u;
    rhs.noalias() -= M2 * v;
    rhs.noalias() -= K * x;
    M1->solve(rhs.data(), v_next.data(), 1);
    x += (0.5 * dt) * (v + v_next);
    v.swap(v_next);
    ++steps;
  }
};

PmiSimulator::PmiSimulator(const FemModel& model, int contact_case, double dt)
    : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.dt = dt > 0.0 ? dt : model.dt;
  s.M = model.M;
  s.K = model.K;
  s.from_model = true;
  s.chambers = model.p();
  const Eigen::Index n = model.n();
  if (s.M.rows() != n)
    throw ModelError("PMI: M is " + std::to_string(s.M.rows()) + " x " +
                     std::to_string(s.M.cols()) + " but the model has " + std::to_string(n) +
                     " free dofs");
  for (const ContactGroup& c : model.contacts) {
    if (c.A_e.rows() != n || c.A_e.cols() != 3)
      throw ModelError("PMI: contact '" + c.name + "' has a " + std::to_string(c.A_e.rows()) +
                       " x " + std::to_string(c.A_e.cols()) + " load matrix, expected " +
                       std::to_string(n) + " x 3");
    s.contact_loads.push_back(c.A_e);
  }
  if (s.chambers > 0) {
    if (model.B_p.rows() != n || model.B_p.cols() != s.chambers)
      throw ModelError("PMI: B_p is " + std::to_string(model.B_p.rows()) + " x " +
                       std::to_string(model.B_p.cols()) + ", expected " + std::to_string(n) +
                       " x " + std::to_string(s.chambers));
    s.B_p = model.B_p;
  }
  if (model.body_load.size() > 0) {
    if (model.body_load.size() != n) throw ModelError("PMI: the body load's size is not the model's dof count");
    s.body_load = model.body_load;
  }
  s.setup(model.C());
  set_contact_case(contact_case);
}

PmiSimulator::PmiSimulator(const SparseMatrix& M, const SparseMatrix& C, const SparseMatrix& K,
                           double dt)
    : impl_(std::make_unique<Impl>()) {
  impl_->dt = dt;
  impl_->M = M;
  impl_->K = K;
  impl_->setup(C);
}

PmiSimulator::~PmiSimulator() = default;
PmiSimulator::PmiSimulator(PmiSimulator&&) noexcept = default;
PmiSimulator& PmiSimulator::operator=(PmiSimulator&&) noexcept = default;

void PmiSimulator::set_contact_case(int contact_case) {
  Impl& s = *impl_;
  const int count = static_cast<int>(s.contact_loads.size());
  if (contact_case < -1 || contact_case >= count)
    throw ModelError("PMI: contact case " + std::to_string(contact_case) +
                     " does not exist (the model has " + std::to_string(count) +
                     " contact cases; -1 = no contact)");
  if (!s.from_model && contact_case != -1)
    throw Error("PMI: a simulator built from bare matrices has no contact cases");
  s.contact_case = contact_case;
}

int PmiSimulator::contact_case() const { return impl_->contact_case; }

void PmiSimulator::step(const Eigen::Vector3d& f, const Eigen::VectorXd& p) {
  Impl& s = *impl_;
  if (p.size() != s.chambers)
    throw Error("PMI: " + std::to_string(p.size()) + " pressures given, the model has " +
                std::to_string(s.chambers) + " chambers");
  // u_k = A_e f_k + B_p p_k (eq. 2.2), into preallocated storage.
  if (s.contact_case >= 0)
    s.u.noalias() = s.contact_loads[static_cast<std::size_t>(s.contact_case)] * f;
  else
    s.u.setZero();
  if (s.chambers > 0) s.u.noalias() += s.B_p * p;
  if (s.body_load.size() > 0) s.u += s.body_load;
  s.advance();
}

void PmiSimulator::step_load(const Eigen::VectorXd& u) {
  Impl& s = *impl_;
  if (u.size() != s.u.size())
    throw Error("PMI: load vector has " + std::to_string(u.size()) + " entries, expected " +
                std::to_string(s.u.size()));
  if (&u != &s.u) s.u = u;
  s.advance();
}

void PmiSimulator::reset() {
  impl_->x.setZero();
  impl_->v.setZero();
  impl_->u.setZero();
  impl_->steps = 0;
}

void PmiSimulator::set_state(const Eigen::VectorXd& x, const Eigen::VectorXd& v) {
  const Eigen::Index n = impl_->x.size();
  if (x.size() != n || v.size() != n)
    throw Error("PMI: state of sizes " + std::to_string(x.size()) + ", " +
                std::to_string(v.size()) + " given, expected " + std::to_string(n));
  impl_->x = x;
  impl_->v = v;
}

const Eigen::VectorXd& PmiSimulator::x() const { return impl_->x; }
const Eigen::VectorXd& PmiSimulator::v() const { return impl_->v; }
const Eigen::VectorXd& PmiSimulator::load() const { return impl_->u; }

double PmiSimulator::energy() const {
  const Impl& s = *impl_;
  s.work.noalias() = s.M * s.v;
  double e = 0.5 * s.v.dot(s.work);
  s.work.noalias() = s.K * s.x;
  e += 0.5 * s.x.dot(s.work);
  return e;
}

long PmiSimulator::steps() const { return impl_->steps; }
double PmiSimulator::time() const { return static_cast<double>(impl_->steps) * impl_->dt; }
double PmiSimulator::dt() const { return impl_->dt; }
int PmiSimulator::n() const { return static_cast<int>(impl_->x.size()); }

}  // namespace proprio::codegen
