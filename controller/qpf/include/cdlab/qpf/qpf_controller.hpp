#pragma once
// The QPF controller core (docs/DESIGN.md §6): a steady-state constrained least-squares move with
// time-varying quadratic penalty weights on the actuator constraints, then a first-order
// move filter. It uses ALL directions of the identified model G_m (no sign screening), which
// is what the paper's comparison is about.
//
// With du = u - u_k, e = A u_k - b and the rows S active at du (a_j du + e_j > 0), the
// objective
//     J(du) = ||y + G du||^2 + beta ||du||^2 + sum_j rho_j max(0, a_j du + e_j)^2
// is convex, C^1 and piecewise quadratic. Newton on the active set solves
//     (G^T G + beta I + A_S^T diag(rho_S) A_S) du = -G^T y - A_S^T diag(rho_S) e_S,
// one Cholesky factorisation per step, with an exact line search on J when the active set
// changes (J is a convex piecewise quadratic along any line). A step whose active rows and
// weights are those of the factor already held (in steady state most steps: the active set
// and the weights repeat from scan to scan) reuses that factor: the same matrix, assembled
// the same way, would factor to the same bits. The Hessian's pattern is fixed at
// setup (every row's a_j^T a_j is a slot, active or not): a banded or circulant model gets a
// sparse LDL^T analysed once (sparse_ldlt.hpp), a dense one the blocked dense Cholesky.
// When the active set at the new iterate equals S, the iterate is the exact minimiser.
// Then the weight schedule: rows violated by more than the tolerance get rho_j *= growth
// (capped) and the scan is re-solved, warm-started; the weights persist to the next scan.

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cdlab/core/constraints.hpp"
#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/qpf/settings.hpp"
#include "cdlab/qpf/sparse_ldlt.hpp"

namespace cdlab::qpf {

enum class ScanStatus {
  ok,                    ///< u* minimises J and satisfies every row within the tolerance
  weights_exhausted,     ///< re-solves or the weight cap ran out with rows still violated
  newton_limit,          ///< a solve hit max_newton_iterations (u* is the last iterate)
  factorization_failed,  ///< the Hessian was not numerically positive definite; input held
  bad_input,             ///< y or u_applied had the wrong size or a non-finite entry; held
  not_ready,             ///< no model, or start() not called; input held
};
std::string to_string(ScanStatus status);

/// What one scan did. Violations are max(0, max_j a_j u - b_j) in row units.
struct ScanInfo {
  ScanStatus status = ScanStatus::not_ready;
  int newton_iterations = 0;  ///< over all solves of the scan
  /// Of those, the steps that factored the Hessian; the others found the active rows and their
  /// weights as in the factor held from an earlier step (or scan) and reused it.
  int factorizations = 0;
  int resolves = 0;     ///< solves after the first (weight schedule)
  int active_rows = 0;  ///< rows with a_j u* > b_j at the final u*
  int rows_grown = 0;   ///< weight increases applied during this scan
  double violation_u_star = 0.0;
  double violation_command = 0.0;
  double largest_weight = 0.0;
  double objective = 0.0;  ///< J at the final u*, with the weights used for that solve
  double alpha = 0.0;      ///< move filter in use
};

class QpfController final : public core::ControllerCore {
 public:
  /// Validates settings and constraints; throws std::invalid_argument (core::SettingError
  /// for a setting) naming the field.
  explicit QpfController(QpfSettings settings = {},
                         core::ConstraintSet constraints = core::ConstraintSet::cs1());
  /// The plug-in constructor: settings_from(ctx.settings, ctx.sample_time), and no
  /// constraint set yet: set_constraints() must come before set_model(), start(), solve()
  /// and step(), which throw std::logic_error until then. After that, models and constraint
  /// sets may follow in any order.
  explicit QpfController(const core::ControllerContext& ctx);

  std::string name() const override { return "qpf"; }
  /// Precomputes G^T G, analyses the Hessian's pattern and allocates every workspace. Strong
  /// guarantee: on a throw the previous design stays. Resets the weights to rho_0 and requires a
  /// new start(). Throws std::logic_error without a constraint set (the rows are built here).
  void set_model(const core::ProcessModel& model) override;
  bool has_model() const override { return n_ > 0; }
  /// Takes over from u_applied: warm start u* = u_applied, weights reset to rho_0.
  void start(const Eigen::VectorXd& u_applied) override;
  /// One scan; the applied input already carries the plant's limiting, so `limited` needs
  /// no anti-windup here (the QPF has no integrator state). Does not allocate. Without a
  /// constraint set: std::logic_error; without a model or start(): holds the input
  /// (ScanStatus::not_ready).
  core::ControllerStepInfo step(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied,
                                const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                                Eigen::Ref<Eigen::VectorXd> u_next) override;
  /// The design in force (empty before a model): "alpha" (the move filter in use), "beta",
  /// "initial_weight", "constraint_set" (text: the set's name), "rows" (constraint rows).
  core::DesignReport design_report() const override;

  /// The steady-state part alone: computes u* for (y, u_k) with the weight schedule (the
  /// weights change and persist exactly as in step()). Result in u_star(). Needs start().
  const ScanInfo& solve(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied);

  /// Sets or switches the constraint set (e.g. CS-1 <-> CS-2 at runtime): with a model,
  /// rebuilds the rows and resets every weight to rho_0 (a running controller keeps running
  /// with the new rows). Validates first; throws std::invalid_argument and keeps the old set
  /// on failure. Allocates (not a per-scan call).
  void set_constraints(const core::ConstraintSet& constraints) override;
  bool has_constraints() const { return constraints_.has_value(); }
  /// The constraint set in force (std::logic_error before set_constraints()).
  const core::ConstraintSet& constraints() const;
  const QpfSettings& settings() const { return settings_; }

  const ScanInfo& last_scan() const { return info_; }
  const Eigen::VectorXd& u_star() const { return u_star_; }
  /// Penalty weights rho_j, one per row of rows().
  const Eigen::VectorXd& weights() const { return rho_; }
  const core::ConstraintRows& rows() const { return rows_; }
  double alpha() const { return alpha_; }
  const Eigen::MatrixXd& model_matrix() const { return g_; }
  /// Whether the scans factor the Hessian with the sparse LDL^T (a model whose Hessian is
  /// sparse enough to pay, e.g. a circulant with few parameters at large n) rather than the
  /// dense Cholesky. Decided at every set_model() and set_constraints().
  bool sparse_hessian() const { return hess_.sparse; }
  /// Stored entries of the factor's strict lower triangle (n (n - 1) / 2 when dense).
  Eigen::Index factor_nonzeros() const;

 private:
  // Everything a Newton step needs to assemble and factor the Hessian for one model and
  // one set of rows (built before a commit, so set_model keeps its strong guarantee).
  struct Hessian {
    bool sparse = false;
    Eigen::MatrixXd h0;  // dense: G^T G + beta I
    Eigen::MatrixXd h;   // dense: Hessian / 2 of the active set, then its Cholesky factor
    Eigen::SparseMatrix<double, Eigen::RowMajor> g;  // sparse: G_m
    std::unique_ptr<SparseLdlt> ldlt;                // sparse: the factorisation
    Eigen::VectorXd h0_slots;                        // sparse: G^T G + beta I in its slots
    // Row j adds rho_j coef[k] to slot[k] for k in [start[j], start[j + 1]): each unordered
    // pair of its entries once (the factorisations read one triangle).
    std::vector<Eigen::Index> start, slot;
    std::vector<double> coef;
  };
  static Hessian make_hessian(const Eigen::MatrixXd& g, const core::ConstraintRows& rows,
                              double beta);
  // out = G x, with the sparse G when the Hessian is sparse.
  void apply_g(const Eigen::VectorXd& x, Eigen::VectorXd& out) const;
  void rebuild_rows();
  void reset_weights();
  // J(du) with the current weights and y_; fills s with A du + e.
  double objective_at(const Eigen::VectorXd& du, Eigen::VectorXd& s);
  // Newton on the active set for the current weights, from du_ (s_ must hold A du_ + e).
  // Returns J at the result, or NaN when the factorisation failed.
  double newton_solve(ScanInfo& info);
  // Shared part of solve() and step(); inputs already checked.
  void solve_checked(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied);
  void require_constraints(const char* what) const;
  bool inputs_ok(const Eigen::VectorXd& y, const Eigen::VectorXd& u_applied) const;
  bool row_sets_differ(const Eigen::VectorXd& s_old, const Eigen::VectorXd& s_new) const;
  void hold(const Eigen::VectorXd& u_applied, Eigen::Ref<Eigen::VectorXd> u_next) const;

  QpfSettings settings_;
  std::optional<core::ConstraintSet> constraints_;
  int n_ = 0;
  int plant_n_ = 0;  // from the context; 0: not known (a model of any n is accepted)
  bool started_ = false;
  double alpha_ = 0.0;

  Eigen::MatrixXd g_;  // G_m
  Hessian hess_;
  core::ConstraintRows rows_;
  Eigen::VectorXd rho_;

  // Per-scan workspaces (sized n or rows), allocated in set_model()/set_constraints().
  Eigen::VectorXd y_, u_star_, du_, dn_, dir_, gty_, rhs_, resid_, gd_;
  Eigen::VectorXd e_, s_, s_new_, s_try_;
  // The factor held (hess_.h or hess_.ldlt) is of the Hessian with these active rows and these
  // weights (0 for an inactive row): in steady state the active set and the weights repeat
  // from step to step and scan to scan, and the same matrix assembled the same way gives the
  // same factor bit for bit, so it is reused instead of refactored.
  bool factor_valid_ = false;
  Eigen::VectorXd factor_rho_;
  ScanInfo info_;
};

}  // namespace cdlab::qpf
