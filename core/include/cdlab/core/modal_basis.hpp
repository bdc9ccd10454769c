#pragma once
// Modal coordinates of a CD process model, for controllers that act per direction (paper
// Eqs. 1-6; docs/DESIGN.md §5). The model (process_model.hpp) is G_m = U diag(Lambda_m) V^T with
// orthonormal U and V, so a controller K = V diag(k_i) U^T works on
//     m   = V^T u      modal input of an actuator profile u           (to_modal_input)
//     e_m = U^T e      modal output of a profile (error) e            (to_modal_output)
//     u   = V m        the actuator profile of a modal input m        (from_modal_input)
// and V (V^T u) = u. Column i of U and V is direction i, in the order of the model's gains
// expanded per direction (ProcessModel::direction_gains()).
//
// For a circulant model V = U = R, the real Fourier basis (pseudo_svd.hpp; column order by
// spatial frequency), known before any data: from n >= fourier_min_n it is applied in
// O(n log n) through RealFourierTransform (FFTW), below that as the dense R (as fast at small
// n, and FFTW's plans for some sizes allocate inside fftw_execute). Every other structure
// uses the model's dense U and V (n x n), O(n^2) per transform.
//
// Everything is set up in the constructor; the transforms never allocate, so they may run in
// a controller's step(). For the same model and fourier_min_n the results are the same to the
// bit on every call (dense products with stored U^T, V, V^T, or the same FFTW_ESTIMATE plan).
//
// The length checks below are the ones every ControllerCore (controller.hpp) makes in start()
// and step(); they allocate only to build the message of the exception they throw.

#include <Eigen/Dense>
#include <memory>

#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/core/structure.hpp"

namespace cdlab::core {

class ModalBasis {
 public:
  /// The default n from which a circulant is transformed through FFTW.
  static constexpr int default_fourier_min_n = 64;

  /// An empty basis (size() == 0); every transform throws std::invalid_argument. A basis is
  /// move-only (it owns the FFTW plans).
  ModalBasis() = default;
  /// The basis of `model`: R for a circulant (FFTW when model.n >= fourier_min_n, dense R
  /// otherwise), else model.u and model.v. Throws std::invalid_argument when model.n < 1,
  /// fourier_min_n < 1, or a non-circulant model's u or v is not n x n.
  explicit ModalBasis(const ProcessModel& model, int fourier_min_n = default_fourier_min_n);

  /// n (0 for an empty basis).
  int size() const { return fft_ ? fft_->size() : static_cast<int>(v_.rows()); }
  StructureKind structure() const { return structure_; }
  /// True when R is applied through RealFourierTransform, false for dense products.
  bool uses_fourier_transform() const { return fft_ != nullptr; }

  /// m = V^T u. u and m have length n and may not alias; never allocates.
  void to_modal_input(const Eigen::Ref<const Eigen::VectorXd>& u, Eigen::Ref<Eigen::VectorXd> m);
  /// e_m = U^T e. e and e_m have length n and may not alias; never allocates.
  void to_modal_output(const Eigen::Ref<const Eigen::VectorXd>& e, Eigen::Ref<Eigen::VectorXd> e_m);
  /// u = V m. m and u have length n and may not alias; never allocates.
  void from_modal_input(const Eigen::Ref<const Eigen::VectorXd>& m, Eigen::Ref<Eigen::VectorXd> u);

 private:
  /// out = dense in, or R^T in (R in when `inverse`) through FFTW, after the length check.
  void apply(const char* what, const Eigen::MatrixXd& dense, bool inverse,
             const Eigen::Ref<const Eigen::VectorXd>& in, Eigen::Ref<Eigen::VectorXd> out);

  StructureKind structure_ = StructureKind::circulant;
  std::unique_ptr<RealFourierTransform> fft_;  // circulant with n >= fourier_min_n
  Eigen::MatrixXd ut_;                         // U^T (dense paths; R^T for a small circulant)
  Eigen::MatrixXd v_;                          // V
  Eigen::MatrixXd vt_;                         // V^T
};

/// Throws std::invalid_argument "<who>: <what> has length <got>, expected n = <n>" unless
/// got == n.
void require_length(const char* who, const char* what, Eigen::Index got, Eigen::Index n);

/// The argument checks of ControllerCore::start(): u_applied has length n (require_length)
/// and finite entries (else std::invalid_argument "<who>::start: u_applied has non-finite
/// entries").
void require_start_input(const char* who, Eigen::Index n, const Eigen::VectorXd& u_applied);

/// The length checks of ControllerCore::step(): y, u_applied, limited and u_next all have
/// length n (require_length, in that order). Never allocates when they do.
void require_step_lengths(const char* who, Eigen::Index n, const Eigen::VectorXd& y,
                          const Eigen::VectorXd& u_applied,
                          const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                          const Eigen::Ref<Eigen::VectorXd>& u_next);

}  // namespace cdlab::core
