#include "cdlab/dds/liveliness_watch.hpp"

#include "cdlab/dds/error.hpp"

namespace cdlab::dds {

LivelinessWatch::LivelinessWatch(const Participant& participant,
                                 const Topic<cdlab_msg_Status>& topic, int keep_last) {
  Qos q = reader_qos(TopicKind::status);
  dds_qset_durability(q.get(), DDS_DURABILITY_VOLATILE);
  dds_qset_history(q.get(), DDS_HISTORY_KEEP_LAST, keep_last);
  dds_listener_t* l = dds_create_listener(this);
  if (l == nullptr) throw DdsError("dds_create_listener", DDS_RETCODE_OUT_OF_RESOURCES);
  dds_lset_liveliness_changed(l, &LivelinessWatch::on_change);
  const dds_entity_t reader = dds_create_reader(participant.subscriber(), topic.get(), q.get(), l);
  dds_delete_listener(l);
  reader_ = Entity(reader, "dds_create_reader");
}

void LivelinessWatch::on_change(dds_entity_t, const dds_liveliness_changed_status_t st, void* arg) {
  auto* self = static_cast<LivelinessWatch*>(arg);
  const dds_instance_handle_t w = st.last_publication_handle;
  if (w == 0) return;
  const std::lock_guard<std::mutex> lock(self->mutex_);
  if (st.alive_count_change > 0) {
    self->lapsed_since_.erase(w);  // regained, or a new writer
  } else if (st.alive_count_change < 0 || st.not_alive_count_change > 0) {
    if (self->lapsed_since_.count(w) > 0) return;  // lapsed, now deleted: still since then
    if (self->lapsed_since_.size() >= kMaxTracked) {
      // Writers that lapsed and never came back are dead; the oldest lapse goes first.
      auto oldest = self->lapsed_since_.begin();
      for (auto it = oldest; it != self->lapsed_since_.end(); ++it)
        if (it->second < oldest->second) oldest = it;
      self->lapsed_since_.erase(oldest);
    }
    self->lapsed_since_.emplace(w, Clock::now());
  }
}

std::optional<LivelinessWatch::Clock::duration> LivelinessWatch::lapsed_for(
    dds_instance_handle_t writer, Clock::time_point now) const {
  const std::lock_guard<std::mutex> lock(mutex_);
  const auto it = lapsed_since_.find(writer);
  if (it == lapsed_since_.end()) return std::nullopt;
  return now - it->second;
}

void LivelinessWatch::forget(dds_instance_handle_t writer) {
  const std::lock_guard<std::mutex> lock(mutex_);
  lapsed_since_.erase(writer);
}

bool LivelinessWatch::take(Sample<cdlab_msg_Status>& out, dds_sample_info_t& info) {
  void* buffer = out.get();
  return check(dds_take(reader_.get(), &buffer, &info, 1, 1), "dds_take") > 0;
}

}  // namespace cdlab::dds
