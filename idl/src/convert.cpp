#include "cdlab/dds/convert.hpp"

#include <cstring>
#include <stdexcept>

namespace cdlab::dds {
namespace {

// n x n from a row-major sequence. The size is compared in 64 bits: in 32 bits n*n wraps for
// n > 65535, and a sequence of the wrapped length (131073 values for n = 65537, found by
// fuzz_model) passed the check, then a 34 GB matrix was read from it past its end.
Eigen::MatrixXd square_from(const dds_sequence_double& seq, std::uint64_t n, const char* field) {
  if (seq._length == 0) return {};
  if (seq._length != n * n)
    throw std::invalid_argument(std::string("ProcessModel.") + field + ": length " +
                                std::to_string(seq._length) +
                                ", expected n*n = " + std::to_string(n * n));
  const auto k = static_cast<Eigen::Index>(n);
  Eigen::MatrixXd m(k, k);
  for (Eigen::Index i = 0; i < k; ++i)
    for (Eigen::Index j = 0; j < k; ++j) m(i, j) = seq._buffer[i * k + j];
  return m;
}

template <class M>
void row_major(dds_sequence_double& seq, const M& m) {
  reserve(seq, static_cast<std::uint32_t>(m.size()));
  std::uint32_t idx = 0;
  for (Eigen::Index i = 0; i < m.rows(); ++i)
    for (Eigen::Index j = 0; j < m.cols(); ++j) seq._buffer[idx++] = m(i, j);
  seq._length = idx;
}

}  // namespace

void to_message(const core::ProcessModel& model, cdlab_msg_ProcessModel& msg) {
  msg.version = model.version;
  switch (model.structure) {
    case core::StructureKind::circulant:
      msg.structure = cdlab_msg_STRUCTURE_CIRCULANT;
      break;
    case core::StructureKind::toeplitz:
      msg.structure = cdlab_msg_STRUCTURE_TOEPLITZ;
      break;
    case core::StructureKind::general:
      msg.structure = cdlab_msg_STRUCTURE_GENERAL;
      break;
  }
  msg.n = static_cast<std::uint32_t>(model.n);
  assign(msg.parameters, model.parameters);
  row_major(msg.parameter_covariance, model.parameter_covariance);
  assign(msg.gains, model.gains);
  assign(msg.gain_radius, model.gain_radius);
  Eigen::VectorX<bool> conf(static_cast<Eigen::Index>(model.confident.size()));
  for (std::size_t i = 0; i < model.confident.size(); ++i)
    conf(static_cast<Eigen::Index>(i)) = model.confident[i];
  assign(msg.confident, conf);
  row_major(msg.u, model.u);
  row_major(msg.v, model.v);
  msg.tau = model.tau;
  msg.theta = model.theta;
  msg.noise_variance = model.noise_variance;
}

core::ProcessModel from_message(const cdlab_msg_ProcessModel& msg) {
  core::ProcessModel m;
  m.version = msg.version;
  switch (msg.structure) {
    case cdlab_msg_STRUCTURE_CIRCULANT:
      m.structure = core::StructureKind::circulant;
      break;
    case cdlab_msg_STRUCTURE_TOEPLITZ:
      m.structure = core::StructureKind::toeplitz;
      break;
    case cdlab_msg_STRUCTURE_GENERAL:
      m.structure = core::StructureKind::general;
      break;
    default:
      throw std::invalid_argument("ProcessModel.structure: unknown value " +
                                  std::to_string(static_cast<int>(msg.structure)));
  }
  if (msg.n < 1 || msg.n > 100000)
    throw std::invalid_argument("ProcessModel.n: " + std::to_string(msg.n) + " out of range");
  m.n = static_cast<int>(msg.n);
  m.parameters = view(msg.parameters);
  // 64 bits for the same reason as square_from (and m*m of an int overflowed for m > 46340).
  const std::uint64_t np = msg.parameters._length;
  if (msg.parameter_covariance._length > 0) {
    if (msg.parameter_covariance._length != np * np)
      throw std::invalid_argument("ProcessModel.parameter_covariance: length " +
                                  std::to_string(msg.parameter_covariance._length) +
                                  ", expected m*m = " + std::to_string(np * np));
    const auto k = static_cast<Eigen::Index>(np);
    m.parameter_covariance.resize(k, k);
    for (Eigen::Index i = 0; i < k; ++i)
      for (Eigen::Index j = 0; j < k; ++j)
        m.parameter_covariance(i, j) = msg.parameter_covariance._buffer[i * k + j];
  }
  m.gains = view(msg.gains);
  m.gain_radius = view(msg.gain_radius);
  m.confident.assign(msg.confident._buffer, msg.confident._buffer + msg.confident._length);
  m.u = square_from(msg.u, msg.n, "u");
  m.v = square_from(msg.v, msg.n, "v");
  m.tau = msg.tau;
  m.theta = msg.theta;
  m.noise_variance = msg.noise_variance;
  m.validate();
  return m;
}

void to_message(const core::DesignReport& report, cdlab_msg_ControllerDesign& msg) {
  // Free the previous facts (strings and sequences inside) before building the new ones.
  for (std::uint32_t i = 0; i < msg.facts._length; ++i)
    dds_sample_free(&msg.facts._buffer[i], &cdlab_msg_DesignFact_desc, DDS_FREE_CONTENTS);
  if (msg.facts._release && msg.facts._buffer != nullptr) dds_free(msg.facts._buffer);
  const auto count = static_cast<std::uint32_t>(report.facts.size());
  msg.facts._buffer = static_cast<cdlab_msg_DesignFact*>(
      dds_alloc(sizeof(cdlab_msg_DesignFact) * (count > 0 ? count : 1)));
  std::memset(msg.facts._buffer, 0, sizeof(cdlab_msg_DesignFact) * (count > 0 ? count : 1));
  msg.facts._maximum = count;
  msg.facts._length = count;
  msg.facts._release = true;
  for (std::uint32_t i = 0; i < count; ++i) {
    const core::DesignFact& f = report.facts[i];
    cdlab_msg_DesignFact& m = msg.facts._buffer[i];
    assign_string(m.name, f.name);
    assign_string(m.text, f.text);
    assign_string(m.unit, f.unit);
    reserve(m.values, static_cast<std::uint32_t>(f.values.size()));
    for (std::size_t j = 0; j < f.values.size(); ++j) m.values._buffer[j] = f.values[j];
    m.values._length = static_cast<std::uint32_t>(f.values.size());
  }
}

core::DesignReport from_message(const cdlab_msg_ControllerDesign& msg) {
  if (msg.facts._length > kMaxDesignFacts)
    throw std::invalid_argument("ControllerDesign: " + std::to_string(msg.facts._length) +
                                " facts (at most " + std::to_string(kMaxDesignFacts) + ")");
  core::DesignReport r;
  for (std::uint32_t i = 0; i < msg.facts._length; ++i) {
    const cdlab_msg_DesignFact& m = msg.facts._buffer[i];
    if (m.values._length > kMaxDesignValues)
      throw std::invalid_argument("ControllerDesign: fact with " +
                                  std::to_string(m.values._length) + " values (at most " +
                                  std::to_string(kMaxDesignValues) + ")");
    core::DesignFact f;
    f.name = m.name ? m.name : "";
    f.text = m.text ? m.text : "";
    f.unit = m.unit ? m.unit : "";
    f.values.assign(m.values._buffer, m.values._buffer + m.values._length);
    r.facts.push_back(std::move(f));
  }
  return r;
}

}  // namespace cdlab::dds
