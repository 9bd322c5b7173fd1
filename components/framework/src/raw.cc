// Raw endpoints: a TopicDataType that carries the serialized payload as bytes, under the name
// of the real type, so that it matches typed endpoints and hands over the CDR exactly as sent.
#include "internal.h"  // first: see the note on include order there
#include "hpt/framework/raw.h"

#include <fastdds/rtps/common/SerializedPayload.h>

#include <cstring>
#include <span>


namespace hpt::framework {

namespace internal {
namespace {

// Encapsulation header + CDR body: owned when received, viewed when written (DataWriter::write
// serializes before it returns, so a publisher need not copy the caller's bytes).
struct RawSample {
  std::vector<std::uint8_t> bytes;
  std::span<const std::uint8_t> view;
  std::span<const std::uint8_t> cdr() const { return view.empty() ? std::span<const std::uint8_t>(bytes) : view; }
};

class RawType final : public dds::TopicDataType {
 public:
  RawType(const std::string& name, std::size_t max_bytes) {
    setName(name.c_str());
    m_typeSize = static_cast<std::uint32_t>(max_bytes);
    m_isGetKeyDefined = false;
  }
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    const std::span<const std::uint8_t> cdr = static_cast<RawSample*>(data)->cdr();
    if (cdr.size() < 4 || cdr.size() > payload->max_size) return false;
    std::memcpy(payload->data, cdr.data(), cdr.size());
    payload->length = static_cast<std::uint32_t>(cdr.size());
    // Byte 1 of the encapsulation header: 0x00 CDR big endian, 0x01 CDR little endian.
    payload->encapsulation = (cdr[1] & 1) != 0 ? CDR_LE : CDR_BE;
    return true;
  }
  bool deserialize(eprosima::fastrtps::rtps::SerializedPayload_t* payload, void* data) override {
    auto& s = *static_cast<RawSample*>(data);
    s.bytes.assign(payload->data, payload->data + payload->length);
    return true;
  }
  std::function<std::uint32_t()> getSerializedSizeProvider(void* data) override {
    return [data] { return static_cast<std::uint32_t>(static_cast<RawSample*>(data)->cdr().size()); };
  }
  void* createData() override { return new RawSample(); }
  void deleteData(void* data) override { delete static_cast<RawSample*>(data); }
  bool getKey(void*, eprosima::fastrtps::rtps::InstanceHandle_t*, bool) override { return false; }
};

TypeEntry RawEntry(const std::string& type_name, std::size_t max_payload_bytes) {
  // The bound of a known type is its own maximum serialized size.
  std::size_t bound = max_payload_bytes;
  if (const TypeEntry* known = FindTypeByName(type_name)) {
    std::unique_ptr<dds::TopicDataType> probe(known->make());
    bound = probe->m_typeSize;
  }
  TypeEntry e;
  e.name = type_name;
  e.make = [type_name, bound] { return new RawType(type_name, bound); };
  e.plain = false;
  e.raw = true;
  return e;
}

}  // namespace
}  // namespace internal

Expected<std::unique_ptr<RawPublisher>> RawPublisher::Create(std::shared_ptr<Participant> participant,
                                                             const std::string& topic_name, const std::string& type_name,
                                                             const RawQos& qos, std::size_t max_payload_bytes) {
  const internal::TypeEntry entry = internal::RawEntry(type_name, max_payload_bytes);
  EndpointOptions options;
  options.data_sharing = DataSharing::kOff;
  auto h = internal::WriterHandle::Create(std::move(participant), topic_name, qos, entry, options);
  if (!h) return Unexpected(h.error());
  return std::unique_ptr<RawPublisher>(new RawPublisher(std::move(*h)));
}

RawPublisher::~RawPublisher() = default;

Status RawPublisher::Publish(std::span<const std::uint8_t> cdr) {
  if (cdr.size() < 4) {
    return MakeError(ErrorCode::kInvalidArgument,
                     "a CDR payload of " + std::to_string(cdr.size()) + " bytes has no encapsulation header");
  }
  internal::RawSample sample;
  sample.view = cdr;
  return handle_->Write(&sample);
}

int RawPublisher::matched() const { return handle_->matched(); }
bool RawPublisher::WaitForMatch(int count, TimeNs timeout_ns) const { return handle_->WaitForMatch(count, timeout_ns); }

Expected<std::unique_ptr<RawSubscriber>> RawSubscriber::Create(std::shared_ptr<Participant> participant,
                                                               const std::string& topic_name, const std::string& type_name,
                                                               const RawQos& qos, Handler handler,
                                                               std::size_t max_payload_bytes) {
  const internal::TypeEntry entry = internal::RawEntry(type_name, max_payload_bytes);
  EndpointOptions options;
  options.data_sharing = DataSharing::kOff;
  auto h = internal::ReaderHandle::Create(
      std::move(participant), topic_name, qos, entry, options,
      [handler = std::move(handler)](const void* sample, const SampleMeta& meta) {
        const auto& bytes = static_cast<const internal::RawSample*>(sample)->bytes;
        handler(std::span<const std::uint8_t>(bytes.data(), bytes.size()), meta);
      });
  if (!h) return Unexpected(h.error());
  return std::unique_ptr<RawSubscriber>(new RawSubscriber(std::move(*h)));
}

RawSubscriber::~RawSubscriber() = default;
int RawSubscriber::matched() const { return handle_->matched(); }
bool RawSubscriber::WaitForMatch(int count, TimeNs timeout_ns) const { return handle_->WaitForMatch(count, timeout_ns); }
std::uint64_t RawSubscriber::received() const { return handle_->received(); }

}  // namespace hpt::framework
