#include "cdlab/dds/waitset.hpp"

#include <string.h>

#include "cdlab/dds/sample.hpp"

namespace cdlab::dds {

WaitSet::WaitSet(const Participant& participant)
    : waitset_(dds_create_waitset(participant.get()), "dds_create_waitset"),
      guard_(dds_create_guardcondition(participant.get()), "dds_create_guardcondition") {
  check(dds_waitset_attach(waitset_.get(), guard_.get(), 0), "dds_waitset_attach");
}

void WaitSet::attach(dds_entity_t condition, dds_attach_t token) {
  check(dds_waitset_attach(waitset_.get(), condition, token), "dds_waitset_attach");
}

void WaitSet::attach_each(dds_attach_t first, std::initializer_list<dds_entity_t> conditions) {
  for (const dds_entity_t condition : conditions) attach(condition, first++);
}

int WaitSet::wait(std::chrono::nanoseconds timeout, dds_attach_t* tokens, int capacity) {
  const dds_return_t n = dds_waitset_wait(waitset_.get(), tokens, static_cast<size_t>(capacity),
                                          static_cast<dds_duration_t>(timeout.count()));
  return check(n, "dds_waitset_wait");
}

void WaitSet::wake() {
  check(dds_set_guardcondition(guard_.get(), true), "dds_set_guardcondition");
}

void WaitSet::clear_wake() {
  check(dds_set_guardcondition(guard_.get(), false), "dds_set_guardcondition");
}

void assign_string(char*& field, std::string_view text) {
  // The old buffer holds at least strlen(old)+1 bytes: reuse it when the text fits.
  if (field != nullptr && strlen(field) >= text.size()) {
    memcpy(field, text.data(), text.size());
    field[text.size()] = '\0';
    return;
  }
  char* s = static_cast<char*>(dds_alloc(text.size() + 1));
  memcpy(s, text.data(), text.size());
  s[text.size()] = '\0';
  if (field != nullptr) dds_free(field);
  field = s;
}

}  // namespace cdlab::dds
