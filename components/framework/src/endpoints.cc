#include "internal.h"  // first: see the note on include order there
#include <fastdds/dds/core/LoanableSequence.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <iterator>


namespace hpt::framework {

using eprosima::fastrtps::types::ReturnCode_t;

RawQos RawQos::FromKind(QosKind kind) {
  switch (kind) {
    case QosKind::kSensor: return {false, false, 4, false};
    case QosKind::kState: return {true, false, 8, true};
    case QosKind::kCommand: return {true, false, 1, true};
    case QosKind::kPath: return {true, true, 100000, false};
    case QosKind::kSettings: return {true, true, 1, false};
    case QosKind::kEvent: return {true, false, 64, false};
  }
  return {};
}

namespace internal {

RawQos QosOf(const Topic& topic, const EndpointOptions& options) {
  RawQos q = RawQos::FromKind(topic.qos);
  if (options.transient_local) q.transient_local = *options.transient_local;
  return q;
}

namespace {

// An element type for untyped loans: take() hands out pointers to samples of the topic's type.
struct Untyped {};

TimeNs ToNs(const eprosima::fastrtps::rtps::Time_t& t) {
  return static_cast<TimeNs>(t.seconds()) * kNsPerSecond + static_cast<TimeNs>(t.nanosec());
}

// The GUID's bytes as the framework names a writer: the 12-byte prefix, then the entity id.
WriterGuid ToWriterGuid(const eprosima::fastrtps::rtps::GUID_t& g) {
  WriterGuid out{};
  std::copy(std::begin(g.guidPrefix.value), std::end(g.guidPrefix.value), out.begin());
  std::copy(std::begin(g.entityId.value), std::end(g.entityId.value), out.begin() + 12);
  return out;
}

template <typename Qos>
void ApplyCommon(Qos& q, const RawQos& raw, bool data_sharing, int depth_override) {
  const int depth = depth_override > 0 ? depth_override : raw.depth;
  q.reliability().kind = raw.reliable ? dds::RELIABLE_RELIABILITY_QOS : dds::BEST_EFFORT_RELIABILITY_QOS;
  q.durability().kind = raw.transient_local ? dds::TRANSIENT_LOCAL_DURABILITY_QOS : dds::VOLATILE_DURABILITY_QOS;
  q.history().kind = dds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = depth;
  q.resource_limits().max_instances = 1;
  q.resource_limits().max_samples_per_instance = depth;
  q.resource_limits().max_samples = depth;
  q.resource_limits().allocated_samples = std::min(depth, 16);
  if (data_sharing) {
    q.data_sharing().automatic();
  } else {
    q.data_sharing().off();
  }
}

}  // namespace

bool UseDataSharing(const ParticipantConfig& config, DataSharing requested, std::uint32_t type_size_bytes) {
  switch (requested) {
    case DataSharing::kAuto: return true;
    case DataSharing::kOff: return false;
    case DataSharing::kProfileDefault:
      // Zero-copy pays for frames; small samples go through the shared-memory transport, whose
      // reliable KEEP_LAST history drops the oldest sample instead of waiting for a slow reader
      // to release a pool slot (a data-sharing writer's pool is held by its readers).
      return config.transport == TransportProfile::kShm && type_size_bytes >= kDataSharingMinBytes;
  }
  return false;
}

// fast_repair applies only where samples can be lost: not on the shm profile (RawQos::fast_repair).
bool FastRepair(const RawQos& raw, const ParticipantConfig& config) {
  return raw.reliable && raw.fast_repair && config.transport != TransportProfile::kShm;
}

dds::DataWriterQos WriterQos(const RawQos& raw, bool data_sharing, int depth_override, bool fast_repair) {
  dds::DataWriterQos q = dds::DATAWRITER_QOS_DEFAULT;
  ApplyCommon(q, raw, data_sharing, depth_override);
  if (raw.reliable) {
    // Heartbeats every 20 ms so a lost fragment is repaired well inside a 28 ms robot cycle.
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 20'000'000);
  }
  if (fast_repair) {
    // A lost sample is repaired about 2 ms after it was sent (RawQos::fast_repair).
    q.reliable_writer_qos().times.heartbeatPeriod = eprosima::fastrtps::Duration_t(0, 2'000'000);
    q.reliable_writer_qos().times.nackResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
  }
  return q;
}

dds::DataReaderQos ReaderQos(const RawQos& raw, bool data_sharing, int depth_override, bool fast_repair) {
  dds::DataReaderQos q = dds::DATAREADER_QOS_DEFAULT;
  ApplyCommon(q, raw, data_sharing, depth_override);
  if (fast_repair) q.reliable_reader_qos().times.heartbeatResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
  return q;
}

}  // namespace internal

// ---------------------------------------------------------------------------------------------
// Writers.

namespace internal {

struct WriterHandle::State : public dds::DataWriterListener {
  std::shared_ptr<Participant> participant;
  std::string topic_name;
  dds::TypeSupport type;
  dds::DataWriter* writer = nullptr;
  bool plain = false;
  mutable std::mutex mutex;
  mutable std::condition_variable cv;
  int matched = 0;

  void on_publication_matched(dds::DataWriter*, const dds::PublicationMatchedStatus& info) override {
    std::lock_guard<std::mutex> lock(mutex);
    matched = info.current_count;
    cv.notify_all();
  }
};

WriterHandle::WriterHandle(std::unique_ptr<State> state) : state_(std::move(state)) {}

WriterHandle::~WriterHandle() {
  if (state_->writer != nullptr) {
    state_->writer->set_listener(nullptr);
    state_->participant->impl().publisher()->delete_datawriter(state_->writer);
  }
  state_->participant->impl().ReleaseTopic(state_->topic_name);
}

Expected<std::unique_ptr<WriterHandle>> WriterHandle::Create(std::shared_ptr<Participant> participant,
                                                             const std::string& topic_name, const RawQos& qos,
                                                             const TypeEntry& type, const EndpointOptions& options) {
  auto state = std::make_unique<State>();
  state->participant = participant;
  state->topic_name = topic_name;
  state->type = dds::TypeSupport(type.make());
  state->plain = type.plain;
  HPT_ASSIGN_OR_RETURN(dds::Topic * t, participant->impl().AcquireTopic(topic_name, state->type, type.raw));
  const bool sharing =
      type.plain && UseDataSharing(participant->config(), options.data_sharing, state->type->m_typeSize);
  state->writer = participant->impl().publisher()->create_datawriter(
      t, WriterQos(qos, sharing, options.depth, FastRepair(qos, participant->config())), state.get(),
      dds::StatusMask::publication_matched());
  if (state->writer == nullptr) {
    participant->impl().ReleaseTopic(topic_name);
    return MakeError(ErrorCode::kInternal, "Fast DDS refused a writer on topic " + topic_name);
  }
  return std::unique_ptr<WriterHandle>(new WriterHandle(std::move(state)));
}

Status WriterHandle::Write(const void* sample) {
  if (!state_->writer->write(const_cast<void*>(sample))) {
    return MakeError(ErrorCode::kUnavailable, "write on topic " + state_->topic_name + " was refused");
  }
  return Ok();
}

Expected<void*> WriterHandle::Loan() {
  if (!state_->plain) {
    return MakeError(ErrorCode::kInvalidArgument, "topic " + state_->topic_name + " has a type that is not plain: no loans");
  }
  void* sample = nullptr;
  const ReturnCode_t rc = state_->writer->loan_sample(sample, dds::DataWriter::LoanInitializationKind::NO_LOAN_INITIALIZATION);
  if (rc != ReturnCode_t::RETCODE_OK || sample == nullptr) {
    return MakeError(ErrorCode::kUnavailable, "no free sample to loan on topic " + state_->topic_name +
                                                  " (return code " + std::to_string(rc()) + ")");
  }
  return sample;
}

Status WriterHandle::WriteLoan(void* sample) {
  if (!state_->writer->write(sample)) {
    state_->writer->discard_loan(sample);
    return MakeError(ErrorCode::kUnavailable, "write of a loaned sample on topic " + state_->topic_name + " was refused");
  }
  return Ok();
}

void WriterHandle::DiscardLoan(void* sample) { state_->writer->discard_loan(sample); }

int WriterHandle::matched() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->matched;
}

bool WriterHandle::WaitForMatch(int count, TimeNs timeout_ns) const {
  std::unique_lock<std::mutex> lock(state_->mutex);
  return state_->cv.wait_for(lock, std::chrono::nanoseconds(timeout_ns), [&] { return state_->matched >= count; });
}

bool WriterHandle::zero_copy_capable() const {
  return state_->plain && state_->writer->get_qos().data_sharing().kind() != dds::OFF;
}

const std::string& WriterHandle::topic_name() const { return state_->topic_name; }

// ---------------------------------------------------------------------------------------------
// Readers.

struct ReaderHandle::State : public dds::DataReaderListener {
  std::shared_ptr<Participant> participant;
  std::string topic_name;
  dds::TypeSupport type;
  dds::DataReader* reader = nullptr;
  Handler handler;
  std::mutex callback_mutex;  // held while the handler runs; the destructor takes it to close
  bool closing = false;
  mutable std::mutex mutex;
  mutable std::condition_variable cv;
  int matched = 0;
  std::atomic<std::uint64_t> lost{0};
  std::atomic<std::uint64_t> received{0};
  std::function<void(const WriterGuid&)> on_writer_lost;

  void on_data_available(dds::DataReader* r) override {
    std::lock_guard<std::mutex> lock(callback_mutex);
    if (closing) return;
    dds::LoanableSequence<Untyped> data;
    dds::SampleInfoSeq infos;
    while (r->take(data, infos) == ReturnCode_t::RETCODE_OK) {
      for (dds::LoanableCollection::size_type i = 0; i < infos.length(); ++i) {
        if (!infos[i].valid_data) continue;
        SampleMeta meta;
        meta.source_timestamp_ns = ToNs(infos[i].source_timestamp);
        meta.reception_timestamp_ns = ToNs(infos[i].reception_timestamp);
        meta.writer_seq = infos[i].sample_identity.sequence_number().to64long();
        meta.writer_guid = ToWriterGuid(infos[i].sample_identity.writer_guid());
        handler(data.buffer()[i], meta);
        received.fetch_add(1, std::memory_order_relaxed);
      }
      r->return_loan(data, infos);
    }
  }
  void on_sample_lost(dds::DataReader*, const dds::SampleLostStatus& status) override {
    lost.store(static_cast<std::uint64_t>(status.total_count), std::memory_order_relaxed);
  }
  void on_subscription_matched(dds::DataReader*, const dds::SubscriptionMatchedStatus& info) override {
    {
      std::lock_guard<std::mutex> lock(mutex);
      matched = info.current_count;
      cv.notify_all();
    }
    if (info.current_count_change < 0 && on_writer_lost) {
      std::lock_guard<std::mutex> lock(callback_mutex);
      if (!closing) on_writer_lost(ToWriterGuid(eprosima::fastrtps::rtps::iHandle2GUID(info.last_publication_handle)));
    }
  }
};

ReaderHandle::ReaderHandle(std::unique_ptr<State> state) : state_(std::move(state)) {}

ReaderHandle::~ReaderHandle() {
  {
    std::lock_guard<std::mutex> lock(state_->callback_mutex);
    state_->closing = true;
  }
  if (state_->reader != nullptr) {
    state_->reader->set_listener(nullptr);
    state_->participant->impl().subscriber()->delete_datareader(state_->reader);
  }
  state_->participant->impl().ReleaseTopic(state_->topic_name);
}

Expected<std::unique_ptr<ReaderHandle>> ReaderHandle::Create(std::shared_ptr<Participant> participant,
                                                             const std::string& topic_name, const RawQos& qos,
                                                             const TypeEntry& type, const EndpointOptions& options,
                                                             Handler handler) {
  auto state = std::make_unique<State>();
  state->participant = participant;
  state->topic_name = topic_name;
  state->type = dds::TypeSupport(type.make());
  state->handler = std::move(handler);
  state->on_writer_lost = options.on_writer_lost;
  HPT_ASSIGN_OR_RETURN(dds::Topic * t, participant->impl().AcquireTopic(topic_name, state->type, type.raw));
  const bool sharing =
      type.plain && UseDataSharing(participant->config(), options.data_sharing, state->type->m_typeSize);
  dds::StatusMask mask = dds::StatusMask::data_available() << dds::StatusMask::subscription_matched()
                         << dds::StatusMask::sample_lost();
  state->reader = participant->impl().subscriber()->create_datareader(
      t, ReaderQos(qos, sharing, options.depth, FastRepair(qos, participant->config())), state.get(), mask);
  if (state->reader == nullptr) {
    participant->impl().ReleaseTopic(topic_name);
    return MakeError(ErrorCode::kInternal, "Fast DDS refused a reader on topic " + topic_name);
  }
  return std::unique_ptr<ReaderHandle>(new ReaderHandle(std::move(state)));
}

int ReaderHandle::matched() const {
  std::lock_guard<std::mutex> lock(state_->mutex);
  return state_->matched;
}

bool ReaderHandle::WaitForMatch(int count, TimeNs timeout_ns) const {
  std::unique_lock<std::mutex> lock(state_->mutex);
  return state_->cv.wait_for(lock, std::chrono::nanoseconds(timeout_ns), [&] { return state_->matched >= count; });
}

std::uint64_t ReaderHandle::lost() const { return state_->lost.load(); }
std::uint64_t ReaderHandle::received() const { return state_->received.load(); }

}  // namespace internal
}  // namespace hpt::framework
