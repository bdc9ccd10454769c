#include "cdlab/dds/error.hpp"

namespace cdlab::dds {

DdsError::DdsError(std::string call, dds_return_t code)
    : std::runtime_error(call + " failed: " + dds_strretcode(code) + " (" + std::to_string(code) +
                         ")"),
      call_(std::move(call)),
      code_(code) {}

}  // namespace cdlab::dds
