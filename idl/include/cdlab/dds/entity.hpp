#pragma once
// RAII ownership of a Cyclone DDS entity handle: deleted (with its children) on destruction.

#include <dds/dds.h>

#include <utility>

#include "cdlab/dds/error.hpp"

namespace cdlab::dds {

class Entity {
 public:
  Entity() = default;
  /// Takes ownership of a handle returned by a dds_create_* call; throws on an error code.
  Entity(dds_entity_t handle, const char* call) : handle_(check(handle, call)) {}
  ~Entity() { reset(); }
  Entity(const Entity&) = delete;
  Entity& operator=(const Entity&) = delete;
  Entity(Entity&& other) noexcept : handle_(std::exchange(other.handle_, 0)) {}
  Entity& operator=(Entity&& other) noexcept {
    if (this != &other) {
      reset();
      handle_ = std::exchange(other.handle_, 0);
    }
    return *this;
  }
  dds_entity_t get() const { return handle_; }
  explicit operator bool() const { return handle_ > 0; }
  void reset() {
    // A failing dds_delete in a destructor cannot be reported by throwing; the handle is
    // gone either way (the domain cleans up at exit).
    if (handle_ > 0) (void)dds_delete(handle_);
    handle_ = 0;
  }

 private:
  dds_entity_t handle_ = 0;
};

}  // namespace cdlab::dds
