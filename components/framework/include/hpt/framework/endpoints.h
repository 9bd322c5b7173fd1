#pragma once
/// @file
/// Typed publishers and subscribers over the non-template endpoint handles of the framework.
/// Included by participant.h; use Participant::CreatePublisher / CreateSubscriber.

#include <functional>
#include <memory>
#include <string>
#include <typeindex>
#include <utility>

#include "hpt/core/expected.h"
#include "hpt/core/time.h"

namespace hpt::framework {

class Participant;
struct Topic;
struct RawQos;
struct EndpointOptions;
struct SampleMeta;

namespace internal {

struct TypeEntry;

/// The QoS of `topic`'s kind with the overrides of `options`.
RawQos QosOf(const Topic& topic, const EndpointOptions& options);

/// A DataWriter of one topic (type-erased; samples are passed as pointers to the wire type).
class WriterHandle {
 public:
  static Expected<std::unique_ptr<WriterHandle>> Create(std::shared_ptr<Participant> participant,
                                                        const std::string& topic_name, const RawQos& qos,
                                                        const TypeEntry& type, const EndpointOptions& options);
  ~WriterHandle();
  Status Write(const void* sample);
  Expected<void*> Loan();
  Status WriteLoan(void* sample);
  void DiscardLoan(void* sample);
  int matched() const;
  bool WaitForMatch(int count, TimeNs timeout_ns) const;
  bool zero_copy_capable() const;
  const std::string& topic_name() const;

  struct State;

 private:
  explicit WriterHandle(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

/// A DataReader of one topic with a listener that calls `handler` per valid sample.
class ReaderHandle {
 public:
  using Handler = std::function<void(const void*, const SampleMeta&)>;
  static Expected<std::unique_ptr<ReaderHandle>> Create(std::shared_ptr<Participant> participant,
                                                        const std::string& topic_name, const RawQos& qos,
                                                        const TypeEntry& type, const EndpointOptions& options,
                                                        Handler handler);
  ~ReaderHandle();
  int matched() const;
  bool WaitForMatch(int count, TimeNs timeout_ns) const;
  /// Samples the middleware reported lost (best effort gaps) or rejected.
  std::uint64_t lost() const;
  /// Samples handed to the handler.
  std::uint64_t received() const;

  struct State;

 private:
  explicit ReaderHandle(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace internal

/// A sample loaned from a writer's pool (plain types only): fill it in place, then
/// Publisher::Publish(std::move(loan)). A loan dropped unpublished is returned to the pool.
template <typename T>
class Loan {
 public:
  Loan(Loan&& other) noexcept : writer_(std::exchange(other.writer_, nullptr)), sample_(std::exchange(other.sample_, nullptr)) {}
  Loan& operator=(Loan&&) = delete;
  Loan(const Loan&) = delete;
  ~Loan() {
    if (writer_ != nullptr) writer_->DiscardLoan(sample_);
  }
  T& operator*() { return *sample_; }
  T* operator->() { return sample_; }
  T* get() { return sample_; }

 private:
  template <typename U>
  friend class Publisher;
  Loan(internal::WriterHandle* writer, T* sample) : writer_(writer), sample_(sample) {}
  internal::WriterHandle* writer_;
  T* sample_;
};

/// A typed DataWriter. Publish() is thread-safe and never throws.
template <typename T>
class Publisher {
 public:
  explicit Publisher(std::unique_ptr<internal::WriterHandle> handle) : handle_(std::move(handle)) {}

  /// Sends a copy of `sample`. Errors: the middleware refused it (names the topic).
  Status Publish(const T& sample) { return handle_->Write(&sample); }

  /// Loans a sample from the writer's pool. Errors: the type is not plain, or the pool is empty.
  Expected<Loan<T>> Borrow() {
    auto p = handle_->Loan();
    if (!p) return Unexpected(p.error());
    return Loan<T>(handle_.get(), static_cast<T*>(*p));
  }

  /// Sends a loaned sample (zero-copy with data sharing).
  Status Publish(Loan<T>&& loan) {
    T* sample = std::exchange(loan.sample_, nullptr);
    loan.writer_ = nullptr;
    return handle_->WriteLoan(sample);
  }

  /// Matched remote readers.
  int matched() const { return handle_->matched(); }
  /// Waits until at least `count` readers match, or the timeout passes.
  bool WaitForMatch(int count, TimeNs timeout_ns) const { return handle_->WaitForMatch(count, timeout_ns); }
  /// True when Borrow() can loan from a data-sharing pool.
  bool zero_copy_capable() const { return handle_->zero_copy_capable(); }

 private:
  std::unique_ptr<internal::WriterHandle> handle_;
};

/// A typed DataReader whose handler runs on a Fast DDS thread. Destroying it waits for a running
/// handler to return and guarantees no call afterwards.
template <typename T>
class Subscriber {
 public:
  using Handler = std::function<void(const T&, const SampleMeta&)>;
  explicit Subscriber(std::unique_ptr<internal::ReaderHandle> handle) : handle_(std::move(handle)) {}
  int matched() const { return handle_->matched(); }
  bool WaitForMatch(int count, TimeNs timeout_ns) const { return handle_->WaitForMatch(count, timeout_ns); }
  std::uint64_t lost() const { return handle_->lost(); }
  std::uint64_t received() const { return handle_->received(); }

 private:
  std::unique_ptr<internal::ReaderHandle> handle_;
};

template <typename T>
Expected<std::unique_ptr<Publisher<T>>> Participant::CreatePublisher(const Topic& topic, const EndpointOptions& options) {
  auto h = internal::WriterHandle::Create(shared_from_this(), topic.name, internal::QosOf(topic, options),
                                          internal::LookupType(typeid(T)), options);
  if (!h) return Unexpected(h.error());
  return std::make_unique<Publisher<T>>(std::move(*h));
}

template <typename T>
Expected<std::unique_ptr<Subscriber<T>>> Participant::CreateSubscriber(
    const Topic& topic, std::function<void(const T&, const SampleMeta&)> handler, const EndpointOptions& options) {
  auto h = internal::ReaderHandle::Create(
      shared_from_this(), topic.name, internal::QosOf(topic, options), internal::LookupType(typeid(T)), options,
      [handler = std::move(handler)](const void* sample, const SampleMeta& meta) {
        handler(*static_cast<const T*>(sample), meta);
      });
  if (!h) return Unexpected(h.error());
  return std::make_unique<Subscriber<T>>(std::move(*h));
}

}  // namespace hpt::framework
