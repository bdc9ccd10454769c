// Fuzz target: the path of a ProcessModel sample through a controller node (docs/FUZZING.md):
// dds::from_message on the received C struct, then set_model of every built-in controller kind,
// built as the node builds it (registry, context of the scenario's n, constraint set). The bytes
// give the message field by field, with lengths that are mostly consistent (so valid models are
// reached) and sometimes off by one or arbitrary. A model must be refused with
// std::invalid_argument or designed; a design must then refuse a mismatched n or step to a
// finite command.

#include <Eigen/Dense>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <memory>
#include <stdexcept>
#include <vector>

#include "cdlab.h"
#include "cdlab/controllers/builtin.hpp"
#include "cdlab/core/controller.hpp"
#include "cdlab/core/process_model.hpp"
#include "cdlab/core/pseudo_svd.hpp"
#include "cdlab/dds/convert.hpp"
#include "fuzz_input.hpp"

namespace {

[[noreturn]] void broken(const std::string& what) {
  std::fprintf(stderr, "fuzz_model: %s\n", what.c_str());
  std::abort();
}

// Sequence contents live here; the message only points at them (as after deserialisation, the
// lengths always match the buffers).
constexpr std::uint64_t kMaxSequence = 1u << 18;

template <class T>
struct Sequence {
  std::vector<T> data;
};

// A length: mostly the one the model needs (or one off), else anything below 48.
std::uint32_t length(cdlab::fuzz::FuzzInput& in, std::uint64_t expected) {
  const std::uint8_t tag = in.byte();
  std::uint64_t len = tag % 48;
  if (tag >= 128) {
    static constexpr int kOff[] = {0, 0, 0, 0, 0, -1, 1, 2};
    const std::int64_t l = static_cast<std::int64_t>(expected) + kOff[tag % 8];
    len = l < 0 ? 0 : static_cast<std::uint64_t>(l);
  }
  return static_cast<std::uint32_t>(std::min(len, kMaxSequence));
}

void fill(cdlab::fuzz::FuzzInput& in, std::vector<double>& v, std::uint32_t len,
          dds_sequence_double& seq) {
  v.resize(len);
  for (auto& x : v) x = in.number();
  seq._maximum = seq._length = len;
  seq._buffer = v.empty() ? nullptr : v.data();
  seq._release = false;
}

// Models of this size design in well under a millisecond; a larger one that does not match the
// plant's n is where SVD and QPF design on it anyway (docs/FUZZING.md, findings), so it is
// converted but not designed.
constexpr std::uint32_t kMaxDesignN = 64;

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  cdlab::fuzz::FuzzInput in(data, size);
  const int plant_n = in.small(2, 12);
  cdlab::core::ConstraintSet cs =
      in.byte() % 2 ? cdlab::core::ConstraintSet::cs2() : cdlab::core::ConstraintSet::cs1();
  cs.periodic = (in.byte() & 1) != 0;

  // ---- the message
  cdlab_msg_ProcessModel msg{};
  char run_id[] = "fuzz";
  msg.run_id = run_id;
  msg.version = in.byte();
  // 3 is no StructureKind: the unknown-value branch (values stay inside the enum's range).
  msg.structure = static_cast<cdlab_msg_StructureKind>(in.byte() % 4);
  const std::uint8_t n_tag = in.byte();
  msg.n = n_tag < 128   ? static_cast<std::uint32_t>(plant_n)
          : n_tag < 252 ? 1u + n_tag % 40u
                        : in.u32();
  const std::uint64_t n = msg.n;
  const bool circulant = msg.structure == cdlab_msg_STRUCTURE_CIRCULANT;
  const std::uint64_t distinct = circulant && n >= 1 && n <= 100000
                                     ? cdlab::core::distinct_gain_count(static_cast<int>(n))
                                     : n;
  std::vector<double> params, cov, gains, radius, u, v;
  fill(in, params, length(in, circulant ? std::min<std::uint64_t>(3, n / 2 + 1) : n),
       msg.parameters);
  fill(in, cov, length(in, std::uint64_t{msg.parameters._length} * msg.parameters._length),
       msg.parameter_covariance);
  fill(in, gains, length(in, distinct), msg.gains);
  fill(in, radius, length(in, msg.gains._length), msg.gain_radius);
  std::vector<std::uint8_t> conf_bytes(length(in, msg.gains._length));
  for (auto& b : conf_bytes) b = in.byte() & 1;
  std::unique_ptr<bool[]> conf(new bool[conf_bytes.size() + 1]);
  for (std::size_t i = 0; i < conf_bytes.size(); ++i) conf[i] = conf_bytes[i] != 0;
  msg.confident._maximum = msg.confident._length = static_cast<std::uint32_t>(conf_bytes.size());
  msg.confident._buffer = conf.get();
  msg.confident._release = false;
  // What a sender computes for n x n in 32 bits: wraps for n > 65535.
  const auto nn = static_cast<std::uint32_t>(n * n);
  fill(in, u, length(in, circulant ? 0 : nn), msg.u);
  fill(in, v, length(in, circulant ? 0 : nn), msg.v);
  msg.tau = in.number();
  msg.theta = in.number();
  msg.noise_variance = in.number();

  cdlab::core::ProcessModel model;
  try {
    model = cdlab::dds::from_message(msg);
  } catch (const std::invalid_argument&) {
    return 0;  // refused with a message: what the node reports as a fault
  }
  // Accepted: it must be a model the library calls valid, and of the message's size.
  try {
    model.validate();
  } catch (const std::invalid_argument& e) {
    broken(std::string("from_message accepted an invalid model: ") + e.what());
  }
  if (static_cast<std::uint64_t>(model.n) != n) broken("from_message changed n");
  if (model.n != plant_n && static_cast<std::uint32_t>(model.n) > kMaxDesignN) return 0;

  // ---- every built-in controller kind, as the node builds it
  Eigen::VectorXd y(plant_n), u_next(plant_n);
  for (int i = 0; i < plant_n; ++i) y(i) = (static_cast<double>(in.byte()) - 128.0) / 64.0;
  const Eigen::VectorXd u_applied = Eigen::VectorXd::Zero(plant_n);
  const Eigen::VectorX<bool> limited = Eigen::VectorX<bool>::Zero(plant_n);
  const auto& registry = cdlab::controllers::builtin_controllers();
  for (const std::string& kind : registry.kinds()) {
    cdlab::core::ControllerContext ctx;
    ctx.name = kind;
    ctx.n = plant_n;
    ctx.sample_time = 0.1;
    std::unique_ptr<cdlab::core::ControllerCore> core = registry.make(kind, ctx);
    core->set_constraints(cs);
    try {
      core->set_model(model);
    } catch (const std::invalid_argument&) {
      if (core->has_model()) broken(kind + ": refused model left a design in force");
      continue;
    }
    if (!core->has_model()) broken(kind + ": set_model returned without a design");
    (void)core->design_report();
    try {
      core->start(u_applied);
      core->step(y, u_applied, limited, u_next);
    } catch (const std::exception&) {
      // A design for another n cannot run on this plant: it must say so, not step.
      if (model.n != plant_n) continue;
      throw;
    }
    if (model.n != plant_n)
      broken(kind + ": stepped a design for n = " + std::to_string(model.n) +
             " on a plant of n = " + std::to_string(plant_n));
    if (!u_next.allFinite()) {
      std::fprintf(stderr, "model: n %d tau %g theta %g noise %g\n", model.n, model.tau, model.theta,
                   model.noise_variance);
      for (Eigen::Index i = 0; i < model.gains.size(); ++i)
        std::fprintf(stderr, "  gain %g radius %g confident %d\n", model.gains(i),
                     model.gain_radius(i), static_cast<int>(model.confident[static_cast<std::size_t>(i)]));
      for (Eigen::Index i = 0; i < model.parameters.size(); ++i)
        std::fprintf(stderr, "  parameter %g\n", model.parameters(i));
      broken(kind + ": non-finite command from a valid model");
    }
  }
  return 0;
}
