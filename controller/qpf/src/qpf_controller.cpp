#include "cdlab/qpf/qpf_controller.hpp"

#include "cdlab/qpf/cholesky.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

namespace cdlab::qpf {

namespace {

using RowIt = Eigen::SparseMatrix<double, Eigen::RowMajor>::InnerIterator;

// Bisections of the exact line search bracket (2^-60 is below the rounding of any step), and
// the relative step below which an iterate no longer moves.
constexpr int kBisections = 60;
constexpr double kStagnation = 1e-15;

// The sparse path pays when its factor is a small part of the dense triangle: the simplicial
// LDL^T is unblocked, the dense Cholesky blocked and vectorised. Measured with bench/qpf (blown-
// film circulant, 7 parameters): at n = 45 the factor fills 79% of the triangle and the two take
// the same time; at n = 240 it fills 19% and the sparse one is 5 times faster. Models with more
// nonzeros than kSparseModelFraction of n^2 (general models are dense) skip the analysis.
constexpr double kSparseFactorFraction = 0.5;
constexpr double kSparseModelFraction = 0.25;

// A Toeplitz model arrives as U diag(Lambda) V^T, whose entries outside the band of its m
// parameters are rounding (about n eps max|g|), not zeros. Those entries are set to the zeros
// the structure says they are, when every one of them is within this many n eps max|g|;
// otherwise the matrix is kept as it came (and is dense).
constexpr double kToeplitzRounding = 64.0;

void drop_toeplitz_rounding(const core::ProcessModel& model, Eigen::MatrixXd& g) {
  const Eigen::Index n = g.rows();
  const Eigen::Index m = model.parameters.size();
  if (model.structure != core::StructureKind::toeplitz || m <= 0 || m >= n) return;
  const double tol = kToeplitzRounding * static_cast<double>(n) *
                     std::numeric_limits<double>::epsilon() * g.cwiseAbs().maxCoeff();
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (std::abs(i - j) >= m && std::abs(g(i, j)) > tol) return;
    }
  }
  for (Eigen::Index j = 0; j < n; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      if (std::abs(i - j) >= m) g(i, j) = 0.0;
    }
  }
}

}  // namespace

std::string to_string(ScanStatus status) {
  switch (status) {
    case ScanStatus::ok:
      return "ok";
    case ScanStatus::weights_exhausted:
      return "weights_exhausted";
    case ScanStatus::newton_limit:
      return "newton_limit";
    case ScanStatus::factorization_failed:
      return "factorization_failed";
    case ScanStatus::bad_input:
      return "bad_input";
    case ScanStatus::not_ready:
      return "not_ready";
  }
  return "unknown";
}

QpfController::QpfController(QpfSettings settings, core::ConstraintSet constraints)
    : settings_(std::move(settings)), constraints_(std::move(constraints)) {
  settings_.validate();
  constraints_->validate();
}

QpfController::QpfController(const core::ControllerContext& ctx)
    : settings_(settings_from(ctx.settings, ctx.sample_time)), plant_n_(ctx.n) {}

const core::ConstraintSet& QpfController::constraints() const {
  require_constraints("constraints()");
  return *constraints_;
}

void QpfController::require_constraints(const char* what) const {
  if (!constraints_) {
    throw std::logic_error(std::string("qpf: ") + what +
                           " before set_constraints(): the QPF needs the arm's constraint set "
                           "(actuator limits) first");
  }
}

core::DesignReport QpfController::design_report() const {
  core::DesignReport r;
  if (n_ == 0) return r;
  r.add("alpha", {alpha_});
  r.add("beta", {settings_.beta});
  r.add("initial_weight", {settings_.initial_weight});
  r.add_text("constraint_set", constraints_->name);
  r.add("rows", {static_cast<double>(rows_.b.size())});
  // The QP moves the whole actuator profile: every spatial direction (the report's spectrum
  // splits the profile by the directions a controller manipulates).
  r.add_text("manipulated_directions", "all");
  return r;
}

void QpfController::set_model(const core::ProcessModel& model) {
  require_constraints("set_model()");
  model.validate_for(plant_n_, settings_.sample_time);  // a model from the network: bounded
  Eigen::MatrixXd g = model.matrix();
  const int n = model.n;
  if (g.rows() != n || g.cols() != n) {
    throw std::invalid_argument("qpf: model matrix is " + std::to_string(g.rows()) + " x " +
                                std::to_string(g.cols()) + ", expected n = " + std::to_string(n) +
                                " square");
  }
  if (!g.allFinite()) throw std::invalid_argument("qpf: model matrix has a non-finite entry");
  drop_toeplitz_rounding(model, g);
  double alpha = 0.0;
  if (settings_.alpha) {
    alpha = *settings_.alpha;
  } else {
    const double horizon = settings_.lambda_factor * model.theta + model.tau;
    alpha = 1.0 - std::exp(-settings_.sample_time / horizon);
  }
  if (!(alpha > 0.0 && alpha <= 1.0)) {
    throw std::invalid_argument("qpf: move filter alpha = " + std::to_string(alpha) +
                                " from the model's tau and theta is outside (0, 1]");
  }
  core::ConstraintRows rows = core::constraint_rows(n, *constraints_);
  Hessian hess = make_hessian(g, rows, settings_.beta);

  // Everything that can throw is done; commit.
  g_ = std::move(g);
  hess_ = std::move(hess);
  rows_ = std::move(rows);
  n_ = n;
  alpha_ = alpha;
  for (Eigen::VectorXd* v : {&y_, &u_star_, &du_, &dn_, &dir_, &gty_, &rhs_, &resid_, &gd_}) {
    v->setZero(n);
  }
  rebuild_rows();
  started_ = false;
  info_ = ScanInfo{};
  info_.alpha = alpha_;
}

void QpfController::set_constraints(const core::ConstraintSet& constraints) {
  constraints.validate();
  if (n_ > 0) {
    core::ConstraintRows rows = core::constraint_rows(n_, constraints);
    // The rows' a_j^T a_j are part of the Hessian's pattern.
    Hessian hess = make_hessian(g_, rows, settings_.beta);
    rows_ = std::move(rows);
    hess_ = std::move(hess);
  }
  constraints_ = constraints;
  if (n_ > 0) rebuild_rows();
}

QpfController::Hessian QpfController::make_hessian(const Eigen::MatrixXd& g,
                                                   const core::ConstraintRows& rows, double beta) {
  const Eigen::Index n = g.cols();
  const Eigen::Index m = rows.a.rows();
  Hessian out;
  // Exact zeros only (|g_ij| <= 0): the sparse G is the same matrix.
  Eigen::SparseMatrix<double, Eigen::RowMajor> gs = g.sparseView(1.0, 0.0);
  const double dense_entries = static_cast<double>(n) * static_cast<double>(n);
  if (static_cast<double>(gs.nonZeros()) <= kSparseModelFraction * dense_entries) {
    const Eigen::SparseMatrix<double> gs_col = gs;
    Eigen::SparseMatrix<double> h0 = gs_col.transpose() * gs_col;
    const Eigen::SparseMatrix<double> ata =
        Eigen::SparseMatrix<double>(rows.a.transpose()) * Eigen::SparseMatrix<double>(rows.a);
    Eigen::SparseMatrix<double> pattern = h0 + ata;
    auto ldlt = std::make_unique<SparseLdlt>();
    ldlt->analyze(pattern);
    const double dense_factor = 0.5 * static_cast<double>(n) * static_cast<double>(n - 1);
    if (static_cast<double>(ldlt->factor_nonzeros()) <= kSparseFactorFraction * dense_factor) {
      out.sparse = true;
      out.h0_slots.setZero(ldlt->value_count());
      for (Eigen::Index c = 0; c < h0.outerSize(); ++c) {
        for (Eigen::SparseMatrix<double>::InnerIterator it(h0, c); it; ++it) {
          if (it.row() >= it.col()) out.h0_slots(ldlt->slot(it.row(), it.col())) += it.value();
        }
      }
      for (Eigen::Index i = 0; i < n; ++i) out.h0_slots(ldlt->slot(i, i)) += beta;
      out.g = std::move(gs);
      out.ldlt = std::move(ldlt);
    }
  }
  if (!out.sparse) {
    out.h0.resize(n, n);
    out.h0.noalias() = g.transpose() * g;
    out.h0.diagonal().array() += beta;
    out.h.resize(n, n);
  }
  // Slot of entry (p, q) of H: the LDLT's, or the column-major index in the dense lower
  // triangle.
  auto slot = [&](Eigen::Index p, Eigen::Index q) {
    if (out.sparse) return out.ldlt->slot(p, q);
    return std::min(p, q) * n + std::max(p, q);
  };
  out.start.assign(static_cast<size_t>(m) + 1, 0);
  for (Eigen::Index j = 0; j < m; ++j) {
    for (RowIt p(rows.a, j); p; ++p) {
      for (RowIt q(rows.a, j); q; ++q) {
        if (q.col() < p.col()) continue;
        out.slot.push_back(slot(p.col(), q.col()));
        out.coef.push_back(p.value() * q.value());
      }
    }
    out.start[static_cast<size_t>(j) + 1] = static_cast<Eigen::Index>(out.slot.size());
  }
  return out;
}

Eigen::Index QpfController::factor_nonzeros() const {
  if (hess_.sparse) return hess_.ldlt->factor_nonzeros();
  return n_ * (n_ - 1) / 2;
}

void QpfController::apply_g(const Eigen::VectorXd& x, Eigen::VectorXd& out) const {
  if (hess_.sparse) {
    out.noalias() = hess_.g * x;
  } else {
    out.noalias() = g_ * x;
  }
}

void QpfController::rebuild_rows() {
  const Eigen::Index m = rows_.b.size();
  for (Eigen::VectorXd* v : {&e_, &s_, &s_new_, &s_try_, &factor_rho_}) v->setZero(m);
  factor_valid_ = false;  // new rows or a new model: a new Hessian
  rho_.resize(m);
  reset_weights();
}

void QpfController::reset_weights() { rho_.setConstant(settings_.initial_weight); }

void QpfController::start(const Eigen::VectorXd& u_applied) {
  require_constraints("start()");
  if (n_ == 0) throw std::invalid_argument("qpf: start() before set_model()");
  if (u_applied.size() != n_ || !u_applied.allFinite()) {
    throw std::invalid_argument("qpf: start() needs a finite u_applied of length " +
                                std::to_string(n_) + ", got length " +
                                std::to_string(u_applied.size()));
  }
  u_star_ = u_applied;
  reset_weights();
  started_ = true;
  info_ = ScanInfo{};
  info_.alpha = alpha_;
}

double QpfController::objective_at(const Eigen::VectorXd& du, Eigen::VectorXd& s) {
  apply_g(du, resid_);
  resid_ += y_;
  s.noalias() = rows_.a * du;
  s += e_;
  double penalty = 0.0;
  for (Eigen::Index j = 0; j < s.size(); ++j) {
    if (s(j) > 0.0) penalty += rho_(j) * s(j) * s(j);
  }
  return resid_.squaredNorm() + settings_.beta * du.squaredNorm() + penalty;
}

bool QpfController::row_sets_differ(const Eigen::VectorXd& s_old,
                                    const Eigen::VectorXd& s_new) const {
  for (Eigen::Index j = 0; j < s_old.size(); ++j) {
    if ((s_old(j) > 0.0) != (s_new(j) > 0.0) &&
        std::abs(s_new(j)) > settings_.boundary_tolerance * (1.0 + std::abs(rows_.b(j)))) {
      return true;
    }
  }
  return false;
}

double QpfController::newton_solve(ScanInfo& info) {
  objective_at(du_, s_);
  for (int it = 0; it < settings_.max_newton_iterations; ++it) {
    // Right-hand side of the quadratic that equals J near du_, and whether its Hessian is
    // the one whose factor is held (same active rows, same weights).
    rhs_ = -gty_;
    bool same = factor_valid_;
    for (Eigen::Index j = 0; j < s_.size(); ++j) {
      const double rho = s_(j) > 0.0 ? rho_(j) : 0.0;
      same = same && rho == factor_rho_(j);
      if (rho == 0.0) continue;
      for (RowIt p(rows_.a, j); p; ++p) rhs_(p.col()) -= rho * p.value() * e_(j);
    }
    ++info.newton_iterations;
    if (!same) {
      // Half Hessian (one triangle: that is what either factorisation reads).
      double* h = nullptr;
      if (hess_.sparse) {
        h = hess_.ldlt->values();
        std::copy(hess_.h0_slots.data(), hess_.h0_slots.data() + hess_.h0_slots.size(), h);
      } else {
        hess_.h = hess_.h0;
        h = hess_.h.data();
      }
      for (Eigen::Index j = 0; j < s_.size(); ++j) {
        if (!(s_(j) > 0.0)) continue;
        const double rho = rho_(j);
        const auto begin = static_cast<size_t>(hess_.start[static_cast<size_t>(j)]);
        const auto end = static_cast<size_t>(hess_.start[static_cast<size_t>(j) + 1]);
        for (size_t k = begin; k < end; ++k) h[hess_.slot[k]] += rho * hess_.coef[k];
      }
      ++info.factorizations;
      factor_valid_ = hess_.sparse ? hess_.ldlt->factorize() : cholesky_in_place(hess_.h);
      if (!factor_valid_) return std::numeric_limits<double>::quiet_NaN();
      for (Eigen::Index j = 0; j < s_.size(); ++j) factor_rho_(j) = s_(j) > 0.0 ? rho_(j) : 0.0;
    }
    dn_ = rhs_;
    if (hess_.sparse) {
      hess_.ldlt->solve_in_place(dn_);
    } else {
      cholesky_solve_in_place(hess_.h, dn_);
    }

    s_new_.noalias() = rows_.a * dn_;
    s_new_ += e_;
    if (!row_sets_differ(s_, s_new_)) {
      // Same pieces on both sides: dn_ is the stationary point of J itself.
      du_ = dn_;
      return objective_at(du_, s_);
    }
    // The active set changed. dn_ - du_ is still a descent direction of J (J and the
    // quadratic share value and gradient at du_), and along it J is a convex piecewise
    // quadratic in t, so the exact line search is cheap: phi'(t) is piecewise linear and
    // increasing, with O(rows) per evaluation once G d and A d are known.
    dir_ = dn_ - du_;
    apply_g(dir_, gd_);
    s_try_.noalias() = rows_.a * dir_;  // q = A d
    const double c0 = resid_.dot(gd_) + settings_.beta * du_.dot(dir_);
    const double c1 = gd_.squaredNorm() + settings_.beta * dir_.squaredNorm();
    auto half_slope = [&](double t) {
      double v = c0 + t * c1;
      for (Eigen::Index j = 0; j < s_.size(); ++j) {
        const double sj = s_(j) + t * s_try_(j);
        if (sj > 0.0) v += rho_(j) * sj * s_try_(j);
      }
      return v;
    };
    double t = 1.0;
    if (half_slope(1.0) > 0.0) {
      double lo = 0.0;
      double hi = 1.0;
      for (int b = 0; b < kBisections; ++b) {
        const double mid = 0.5 * (lo + hi);
        (half_slope(mid) > 0.0 ? hi : lo) = mid;
      }
      // On the piece around the bracket phi' is linear: solve it exactly.
      const double mid = 0.5 * (lo + hi);
      double alpha0 = c0;
      double beta1 = c1;
      for (Eigen::Index j = 0; j < s_.size(); ++j) {
        if (s_(j) + mid * s_try_(j) > 0.0) {
          alpha0 += rho_(j) * s_(j) * s_try_(j);
          beta1 += rho_(j) * s_try_(j) * s_try_(j);
        }
      }
      t = std::clamp(-alpha0 / beta1, lo, hi);
    }
    if (!(t > 0.0) || t * dir_.norm() <= kStagnation * (1.0 + du_.norm())) {
      // No progress possible at this precision: du_ is the minimiser to rounding.
      return objective_at(du_, s_);
    }
    du_ += t * dir_;
    objective_at(du_, s_);
  }
  info.status = ScanStatus::newton_limit;
  return objective_at(du_, s_);
}

bool QpfController::inputs_ok(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) const {
  return y.size() == n_ && u_applied.size() == n_ && y.allFinite() && u_applied.allFinite();
}

void QpfController::solve_checked(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) {
  ScanInfo info;
  info.status = ScanStatus::ok;
  info.alpha = alpha_;
  y_ = y;
  if (hess_.sparse) {
    gty_.noalias() = hess_.g.transpose() * y_;
  } else {
    gty_.noalias() = g_.transpose() * y_;
  }
  e_.noalias() = rows_.a * u_applied;
  e_ -= rows_.b;
  du_ = u_star_ - u_applied;  // warm start from the previous scan's u*

  double objective = 0.0;
  for (;;) {
    objective = newton_solve(info);
    if (std::isnan(objective)) {
      info.status = ScanStatus::factorization_failed;
      du_.setZero();
      s_ = e_;
      objective = objective_at(du_, s_);
      break;
    }
    int violated = 0;
    int grown = 0;
    for (Eigen::Index j = 0; j < s_.size(); ++j) {
      if (!(s_(j) > settings_.violation_tolerance)) continue;
      ++violated;
      if (rho_(j) < settings_.weight_cap) {
        rho_(j) = std::min(rho_(j) * settings_.weight_growth, settings_.weight_cap);
        ++grown;
      }
    }
    info.rows_grown += grown;
    if (violated == 0) break;
    if (grown == 0 || info.resolves >= settings_.max_resolves) {
      if (info.status == ScanStatus::ok) info.status = ScanStatus::weights_exhausted;
      break;
    }
    ++info.resolves;
  }

  if (info.status != ScanStatus::factorization_failed) u_star_ = u_applied + du_;
  info.objective = objective;
  double worst = 0.0;
  for (Eigen::Index j = 0; j < s_.size(); ++j) {
    worst = std::max(worst, s_(j));
    if (s_(j) > 0.0) ++info.active_rows;
  }
  info.violation_u_star = worst;
  info.largest_weight = rho_.size() > 0 ? rho_.maxCoeff() : 0.0;
  info_ = info;
}

const ScanInfo& QpfController::solve(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) {
  require_constraints("solve()");
  if (!started_) {
    info_ = ScanInfo{};
    info_.status = ScanStatus::not_ready;
  } else if (!inputs_ok(y, u_applied)) {
    info_ = ScanInfo{};
    info_.status = ScanStatus::bad_input;
  } else {
    solve_checked(y, u_applied);
  }
  return info_;
}

void QpfController::hold(const Eigen::VectorXd& u_applied,
                         Eigen::Ref<Eigen::VectorXd> u_next) const {
  if (u_applied.size() == u_next.size() && u_applied.allFinite()) {
    u_next = u_applied;
  } else if (u_star_.size() == u_next.size()) {
    u_next = u_star_;
  }
}

core::ControllerStepInfo QpfController::step(
    const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
    const Eigen::Ref<const Eigen::VectorX<bool>>& /*limited*/, Eigen::Ref<Eigen::VectorXd> u_next) {
  require_constraints("step()");
  core::ControllerStepInfo out;
  if (!started_ || n_ == 0) {
    info_ = ScanInfo{};
    info_.status = ScanStatus::not_ready;
    hold(u_applied, u_next);
    return out;
  }
  if (!inputs_ok(y, u_applied) || u_next.size() != n_) {
    info_ = ScanInfo{};
    info_.status = ScanStatus::bad_input;
    hold(u_applied, u_next);
    return out;
  }
  solve_checked(y, u_applied);
  if (info_.status == ScanStatus::factorization_failed) {
    u_next = u_applied;
  } else {
    u_next = u_applied + alpha_ * du_;
  }
  // The command's rows are the convex combination (1 - alpha) e + alpha s of u_k's and u*'s.
  const double a = info_.status == ScanStatus::factorization_failed ? 0.0 : alpha_;
  double worst = 0.0;
  for (Eigen::Index j = 0; j < e_.size(); ++j) {
    worst = std::max(worst, (1.0 - a) * e_(j) + a * s_(j));
  }
  info_.violation_command = worst;

  out.iterations = info_.newton_iterations;
  out.residual = info_.violation_command;
  out.largest_weight = info_.largest_weight;
  out.active_rows = info_.active_rows;
  return out;
}

}  // namespace cdlab::qpf
