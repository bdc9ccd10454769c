#include "cdlab/core/modal_basis.hpp"

#include <sstream>
#include <stdexcept>
#include <string>

namespace cdlab::core {

ModalBasis::ModalBasis(const ProcessModel& model, int fourier_min_n) : structure_(model.structure) {
  const int n = model.n;
  if (n < 1) throw std::invalid_argument("ModalBasis: n = " + std::to_string(n) + " must be >= 1");
  if (fourier_min_n < 1) {
    throw std::invalid_argument("ModalBasis: fourier_min_n = " + std::to_string(fourier_min_n) +
                                " must be >= 1");
  }
  if (model.structure == StructureKind::circulant && n >= fourier_min_n) {
    fft_ = std::make_unique<RealFourierTransform>(n);
  } else if (model.structure == StructureKind::circulant) {
    v_ = real_fourier_matrix(n);
    ut_ = v_.transpose();
    vt_ = ut_;
  } else {
    if (model.u.rows() != n || model.u.cols() != n || model.v.rows() != n || model.v.cols() != n) {
      std::ostringstream os;
      os << "ModalBasis: a " << to_string(model.structure)
         << " model needs n x n u and v (n = " << n << "), got u " << model.u.rows() << " x "
         << model.u.cols() << ", v " << model.v.rows() << " x " << model.v.cols();
      throw std::invalid_argument(os.str());
    }
    ut_ = model.u.transpose();
    v_ = model.v;
    vt_ = model.v.transpose();
  }
}

void ModalBasis::apply(const char* what, const Eigen::MatrixXd& dense, bool inverse,
                       const Eigen::Ref<const Eigen::VectorXd>& in,
                       Eigen::Ref<Eigen::VectorXd> out) {
  if (in.size() != size() || out.size() != size()) {
    std::ostringstream os;
    os << "ModalBasis::" << what << ": lengths " << in.size() << " -> " << out.size()
       << ", expected n = " << size();
    throw std::invalid_argument(os.str());
  }
  if (!fft_)
    out.noalias() = dense * in;
  else if (inverse)
    fft_->inverse(in, out);  // R in
  else
    fft_->forward(in, out);  // R^T in
}

void ModalBasis::to_modal_input(const Eigen::Ref<const Eigen::VectorXd>& u,
                                Eigen::Ref<Eigen::VectorXd> m) {
  apply("to_modal_input", vt_, false, u, m);
}

void ModalBasis::to_modal_output(const Eigen::Ref<const Eigen::VectorXd>& e,
                                 Eigen::Ref<Eigen::VectorXd> e_m) {
  apply("to_modal_output", ut_, false, e, e_m);
}

void ModalBasis::from_modal_input(const Eigen::Ref<const Eigen::VectorXd>& m,
                                  Eigen::Ref<Eigen::VectorXd> u) {
  apply("from_modal_input", v_, true, m, u);
}

void require_length(const char* who, const char* what, Eigen::Index got, Eigen::Index n) {
  if (got != n) {
    std::ostringstream os;
    os << who << ": " << what << " has length " << got << ", expected n = " << n;
    throw std::invalid_argument(os.str());
  }
}

void require_start_input(const char* who, Eigen::Index n, const Eigen::VectorXd& u_applied) {
  require_length(who, "u_applied", u_applied.size(), n);
  if (!u_applied.allFinite())
    throw std::invalid_argument(std::string(who) + "::start: u_applied has non-finite entries");
}

void require_step_lengths(const char* who, Eigen::Index n, const Eigen::VectorXd& y,
                          const Eigen::VectorXd& u_applied,
                          const Eigen::Ref<const Eigen::VectorX<bool>>& limited,
                          const Eigen::Ref<Eigen::VectorXd>& u_next) {
  require_length(who, "y", y.size(), n);
  require_length(who, "u_applied", u_applied.size(), n);
  require_length(who, "limited", limited.size(), n);
  require_length(who, "u_next", u_next.size(), n);
}

}  // namespace cdlab::core
