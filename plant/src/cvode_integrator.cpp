#include "cdlab/plant/cvode_integrator.hpp"

#include <cvode/cvode.h>
#include <cvode/cvode_diag.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include <cmath>
#include <cstdlib>
#include <limits>

namespace cdlab::plant {

namespace {

std::string owned_name(char* name) {
  // CVodeGetReturnFlagName / CVDiagGetReturnFlagName return malloc'd strings.
  std::string s = name != nullptr ? name : "unknown flag";
  std::free(name);
  return s;
}

// CVODE's own explanation of the last error (it would otherwise print it to stderr); read
// only on the failure path, and only on the thread that made the failing call.
thread_local std::string last_cvode_message;

void error_handler(int error_code, const char* /*module*/, const char* function, char* msg,
                   void* /*user_data*/) {
  if (error_code < 0) {
    last_cvode_message =
        std::string(function != nullptr ? function : "") + ": " + (msg != nullptr ? msg : "");
  }
}

void check_cvode(int flag, const char* call) {
  if (flag < 0) {
    std::string name = owned_name(CVodeGetReturnFlagName(flag));
    if (!last_cvode_message.empty()) name += " [" + last_cvode_message + "]";
    last_cvode_message.clear();
    throw SundialsError(call, flag, name);
  }
}

void check_diag(int flag, const char* call) {
  if (flag != CVDIAG_SUCCESS) {
    throw SundialsError(call, flag, owned_name(CVDiagGetReturnFlagName(flag)));
  }
}

void check_generic(int flag, const char* call) {
  // SUNContext_* and SUNNonlinSol_* return generic SUNDIALS error codes (0 = success).
  if (flag != 0) throw SundialsError(call, flag, "SUNDIALS error code");
}

template <class T>
T* check_ptr(T* p, const char* call) {
  if (p == nullptr) throw SundialsError(call, 0, "returned NULL");
  return p;
}

struct ContextDeleter {
  void operator()(SUNContext ctx) const { SUNContext_Free(&ctx); }
};
struct NVectorDeleter {
  void operator()(N_Vector v) const { N_VDestroy(v); }
};
struct CvodeMemDeleter {
  void operator()(void* mem) const { CVodeFree(&mem); }
};
struct NonlinSolDeleter {
  void operator()(SUNNonlinearSolver nls) const { SUNNonlinSolFree(nls); }
};

using ContextPtr = std::unique_ptr<std::remove_pointer_t<SUNContext>, ContextDeleter>;
using NVectorPtr = std::unique_ptr<std::remove_pointer_t<N_Vector>, NVectorDeleter>;
using CvodeMemPtr = std::unique_ptr<void, CvodeMemDeleter>;
using NonlinSolPtr = std::unique_ptr<std::remove_pointer_t<SUNNonlinearSolver>, NonlinSolDeleter>;

}  // namespace

std::string to_string(CvodeMethod method) { return method == CvodeMethod::adams ? "adams" : "bdf"; }
std::string to_string(CvodeIteration iteration) {
  return iteration == CvodeIteration::fixed_point ? "fixed_point" : "newton_diag";
}

SundialsError::SundialsError(const std::string& call, int flag, const std::string& flag_name)
    : std::runtime_error(call + ": " + flag_name + " (" + std::to_string(flag) + ")"),
      flag_(flag) {}

void CvodeSettings::validate() const {
  auto fail = [](const std::string& field, double value) {
    throw std::invalid_argument("CvodeSettings." + field + " invalid: " + std::to_string(value));
  };
  if (!(rtol > 0.0) || !std::isfinite(rtol)) fail("rtol", rtol);
  if (!(atol > 0.0) || !std::isfinite(atol)) fail("atol", atol);
  if (max_steps < 1) fail("max_steps", static_cast<double>(max_steps));
  const int order_cap = method == CvodeMethod::adams ? 12 : 5;
  if (max_order < 0 || max_order > order_cap) fail("max_order", max_order);
  if (!(max_step >= 0.0) || !std::isfinite(max_step)) fail("max_step", max_step);
  if (!(initial_step >= 0.0) || !std::isfinite(initial_step)) fail("initial_step", initial_step);
  if (fixed_point_accel < 0) fail("fixed_point_accel", fixed_point_accel);
}

struct CvodeIntegrator::Impl {
  OdeSystem* system = nullptr;
  sunindextype n = 0;
  ContextPtr ctx;
  NVectorPtr y;
  NonlinSolPtr nls;
  CvodeMemPtr mem;
  CvodeStats totals;

  static int rhs(realtype t, N_Vector y, N_Vector ydot, void* user_data) {
    auto* self = static_cast<Impl*>(user_data);
    Eigen::Map<const Eigen::VectorXd> x(N_VGetArrayPointer(y), self->n);
    Eigen::Map<Eigen::VectorXd> xdot(N_VGetArrayPointer(ydot), self->n);
    self->system->rhs(t, x, xdot);
    return 0;
  }

  void accumulate() {
    long v = 0;
    check_cvode(CVodeGetNumSteps(mem.get(), &v), "CVodeGetNumSteps");
    totals.steps += v;
    check_cvode(CVodeGetNumRhsEvals(mem.get(), &v), "CVodeGetNumRhsEvals");
    totals.rhs_evals += v;
    check_cvode(CVodeGetNumNonlinSolvIters(mem.get(), &v), "CVodeGetNumNonlinSolvIters");
    totals.nonlinear_iterations += v;
    check_cvode(CVodeGetNumNonlinSolvConvFails(mem.get(), &v), "CVodeGetNumNonlinSolvConvFails");
    totals.nonlinear_failures += v;
    check_cvode(CVodeGetNumErrTestFails(mem.get(), &v), "CVodeGetNumErrTestFails");
    totals.error_test_failures += v;
  }
};

CvodeIntegrator::CvodeIntegrator(OdeSystem& system, const CvodeSettings& settings)
    : impl_(std::make_unique<Impl>()), settings_(settings) {
  settings_.validate();
  if (system.size() < 1) throw std::invalid_argument("CvodeIntegrator: system size < 1");
  Impl& m = *impl_;
  m.system = &system;
  m.n = system.size();

  SUNContext ctx = nullptr;
  check_generic(SUNContext_Create(nullptr, &ctx), "SUNContext_Create");
  m.ctx.reset(ctx);
  m.y.reset(check_ptr(N_VNew_Serial(m.n, m.ctx.get()), "N_VNew_Serial"));
  N_VConst(0.0, m.y.get());

  const int lmm = settings_.method == CvodeMethod::adams ? CV_ADAMS : CV_BDF;
  m.mem.reset(check_ptr(CVodeCreate(lmm, m.ctx.get()), "CVodeCreate"));
  void* mem = m.mem.get();
  check_cvode(CVodeSetErrHandlerFn(mem, &error_handler, nullptr), "CVodeSetErrHandlerFn");
  check_cvode(CVodeInit(mem, &Impl::rhs, 0.0, m.y.get()), "CVodeInit");
  check_cvode(CVodeSetUserData(mem, &m), "CVodeSetUserData");
  check_cvode(CVodeSStolerances(mem, settings_.rtol, settings_.atol), "CVodeSStolerances");
  check_cvode(CVodeSetMaxNumSteps(mem, settings_.max_steps), "CVodeSetMaxNumSteps");
  if (settings_.max_order > 0) {
    check_cvode(CVodeSetMaxOrd(mem, settings_.max_order), "CVodeSetMaxOrd");
  }
  if (settings_.max_step > 0.0) {
    check_cvode(CVodeSetMaxStep(mem, settings_.max_step), "CVodeSetMaxStep");
  }
  if (settings_.initial_step > 0.0) {
    check_cvode(CVodeSetInitStep(mem, settings_.initial_step), "CVodeSetInitStep");
  }
  if (settings_.iteration == CvodeIteration::fixed_point) {
    m.nls.reset(
        check_ptr(SUNNonlinSol_FixedPoint(m.y.get(), settings_.fixed_point_accel, m.ctx.get()),
                  "SUNNonlinSol_FixedPoint"));
    check_cvode(CVodeSetNonlinearSolver(mem, m.nls.get()), "CVodeSetNonlinearSolver");
  } else {
    check_diag(CVDiag(mem), "CVDiag");
  }
}

CvodeIntegrator::~CvodeIntegrator() {
  // Members are declared ctx, y, nls, mem: destroy the CVODE memory first (it refers to the
  // nonlinear solver and the vectors), then the solver, the vector and the context.
  if (impl_) {
    impl_->mem.reset();
    impl_->nls.reset();
    impl_->y.reset();
    impl_->ctx.reset();
  }
}

void CvodeIntegrator::reset(double t0, const Eigen::Ref<const Eigen::VectorXd>& x0) {
  Impl& m = *impl_;
  if (x0.size() != m.n) {
    throw std::invalid_argument("CvodeIntegrator::reset: x0 has length " +
                                std::to_string(x0.size()) + ", expected " + std::to_string(m.n));
  }
  m.accumulate();
  Eigen::Map<Eigen::VectorXd>(N_VGetArrayPointer(m.y.get()), m.n) = x0;
  check_cvode(CVodeReInit(m.mem.get(), t0, m.y.get()), "CVodeReInit");
  ++m.totals.reinits;
  t_ = t0;
}

void CvodeIntegrator::integrate_to(double t_stop) {
  Impl& m = *impl_;
  if (!(t_stop > t_)) {
    throw std::invalid_argument("CvodeIntegrator::integrate_to: t_stop " + std::to_string(t_stop) +
                                " is not after the current time " + std::to_string(t_));
  }
  check_cvode(CVodeSetStopTime(m.mem.get(), t_stop), "CVodeSetStopTime");
  realtype t_ret = t_;
  check_cvode(CVode(m.mem.get(), t_stop, m.y.get(), &t_ret, CV_NORMAL), "CVode");
  t_ = t_stop;
}

Eigen::Map<const Eigen::VectorXd> CvodeIntegrator::state() const {
  return {N_VGetArrayPointer(impl_->y.get()), static_cast<Eigen::Index>(impl_->n)};
}

CvodeStats CvodeIntegrator::stats() const {
  Impl& m = *impl_;
  CvodeStats s = m.totals;
  long v = 0;
  check_cvode(CVodeGetNumSteps(m.mem.get(), &v), "CVodeGetNumSteps");
  s.steps += v;
  check_cvode(CVodeGetNumRhsEvals(m.mem.get(), &v), "CVodeGetNumRhsEvals");
  s.rhs_evals += v;
  check_cvode(CVodeGetNumNonlinSolvIters(m.mem.get(), &v), "CVodeGetNumNonlinSolvIters");
  s.nonlinear_iterations += v;
  check_cvode(CVodeGetNumNonlinSolvConvFails(m.mem.get(), &v), "CVodeGetNumNonlinSolvConvFails");
  s.nonlinear_failures += v;
  check_cvode(CVodeGetNumErrTestFails(m.mem.get(), &v), "CVodeGetNumErrTestFails");
  s.error_test_failures += v;
  return s;
}

}  // namespace cdlab::plant
