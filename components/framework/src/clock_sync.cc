#include "hpt/framework/clock_sync.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

#include "hpt/core/time.h"
#include "hpt/framework/topics.h"
#include "hpt/msg/system.h"

namespace hpt::framework {

ClockSyncServer::~ClockSyncServer() {
  request_sub_.reset();  // no reply is sent once the reader is gone
  reply_pub_.reset();
}

Expected<std::unique_ptr<ClockSyncServer>> ClockSyncServer::Create(std::shared_ptr<Participant> participant,
                                                                   std::uint32_t server_id,
                                                                   const std::string& topic_suffix) {
  if (server_id == 0) return MakeError(ErrorCode::kInvalidArgument, "clock sync server: server_id must be > 0, got 0");
  std::unique_ptr<ClockSyncServer> s(new ClockSyncServer());
  s->server_id_ = server_id;
  auto pub = participant->CreatePublisher<msg::ClockReply>(topics::kClockReply.WithSuffix(topic_suffix));
  if (!pub) return Unexpected(pub.error());
  s->reply_pub_ = std::move(*pub);
  ClockSyncServer* self = s.get();
  auto sub = participant->CreateSubscriber<msg::ClockRequest>(
      topics::kClockRequest.WithSuffix(topic_suffix), [self](const msg::ClockRequest& req, const SampleMeta&) {
        const TimeNs t2 = MonotonicNowNs();
        msg::ClockReply r;
        r.header().seq(self->seq_++);
        r.header().source_id(self->server_id_);
        r.requester(req.header().source_id());
        r.request_seq(req.header().seq());
        r.t1_ns(req.header().stamp_ns());
        r.t2_ns(t2);
        r.header().stamp_ns(MonotonicNowNs());  // t3, as late as it can be taken
        // Counted before it is sent, so that a client holding the reply never sees it uncounted.
        self->answered_.fetch_add(1);
        if (!self->reply_pub_->Publish(r)) self->answered_.fetch_sub(1);
      });
  if (!sub) return Unexpected(sub.error());
  s->request_sub_ = std::move(*sub);
  return s;
}

Status ClockSyncClientConfig::Validate() const {
  if (period_ms < 10 || period_ms > 60000) {
    return MakeError(ErrorCode::kInvalidConfig,
                     "clock sync: period_ms must be in [10, 60000], got " + std::to_string(period_ms));
  }
  return estimator.Validate();
}

Expected<std::unique_ptr<ClockSyncClient>> ClockSyncClient::Create(std::shared_ptr<Participant> participant,
                                                                   const ClockSyncClientConfig& config,
                                                                   const std::string& topic_suffix) {
  if (auto s = config.Validate(); !s) return Unexpected(s.error());
  std::unique_ptr<ClockSyncClient> c(new ClockSyncClient(config));
  if (c->config_.client_id == 0) c->config_.client_id = static_cast<std::uint32_t>(::getpid());
  c->server_id_ = config.server_id;
  auto pub = participant->CreatePublisher<msg::ClockRequest>(topics::kClockRequest.WithSuffix(topic_suffix));
  if (!pub) return Unexpected(pub.error());
  c->request_pub_ = std::move(*pub);
  ClockSyncClient* self = c.get();
  auto sub = participant->CreateSubscriber<msg::ClockReply>(
      topics::kClockReply.WithSuffix(topic_suffix),
      [self](const msg::ClockReply& r, const SampleMeta&) { self->OnReply(r); });
  if (!sub) return Unexpected(sub.error());
  c->reply_sub_ = std::move(*sub);
  c->thread_ = std::thread([self] { self->Run(); });
  return c;
}

ClockSyncClient::~ClockSyncClient() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stop_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  reply_sub_.reset();  // waits for a running handler
}

void ClockSyncClient::Run() {
  std::uint64_t seq = 0;
  std::unique_lock<std::mutex> lock(mutex_);
  while (!stop_) {
    lock.unlock();
    msg::ClockRequest req;
    req.header().seq(seq++);
    req.header().source_id(config_.client_id);
    req.header().stamp_ns(MonotonicNowNs());  // t1, as late as it can be taken
    (void)request_pub_->Publish(req);  // best effort: a lost request is a missing exchange
    lock.lock();
    cv_.wait_for(lock, std::chrono::milliseconds(config_.period_ms), [this] { return stop_; });
  }
}

void ClockSyncClient::OnReply(const msg::ClockReply& r) {
  const TimeNs t4 = MonotonicNowNs();
  if (r.requester() != config_.client_id) return;  // another client's exchange: not ours to count
  std::lock_guard<std::mutex> lock(mutex_);
  if (server_id_ == 0) server_id_ = r.header().source_id();
  if (r.header().source_id() != server_id_) {
    refused_.fetch_add(1);
    return;
  }
  const ClockExchange e{r.t1_ns(), r.t2_ns(), r.header().stamp_ns(), t4};
  if (!estimator_.Add(e)) {
    refused_.fetch_add(1);
    return;
  }
  replies_.fetch_add(1);
  if (const auto o = estimator_.Estimate(t4)) mapping_->Set(o->offset_ns);
  cv_.notify_all();
}

std::optional<ClockOffset> ClockSyncClient::Estimate() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return estimator_.Estimate(MonotonicNowNs());
}

std::uint32_t ClockSyncClient::server_id() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return server_id_;
}

Expected<ClockOffset> ClockSyncClient::WaitForEstimate(TimeNs max_uncertainty_ns, TimeNs timeout_ns) const {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::nanoseconds(timeout_ns);
  std::unique_lock<std::mutex> lock(mutex_);
  std::optional<ClockOffset> best;
  for (;;) {
    best = estimator_.Estimate(MonotonicNowNs());
    if (best && best->uncertainty_ns <= max_uncertainty_ns) return *best;
    if (cv_.wait_until(lock, deadline) == std::cv_status::timeout) break;
  }
  best = estimator_.Estimate(MonotonicNowNs());
  if (best && best->uncertainty_ns <= max_uncertainty_ns) return *best;
  char b[256];
  std::snprintf(b, sizeof b,
                "clock sync: no offset within +- %.3f ms after %.1f s (best +- %s, %llu replies, %llu refused)",
                static_cast<double>(max_uncertainty_ns) / 1e6, NsToSeconds(timeout_ns),
                best ? (std::to_string(static_cast<double>(best->uncertainty_ns) / 1e6) + " ms").c_str() : "none",
                static_cast<unsigned long long>(replies_.load()), static_cast<unsigned long long>(refused_.load()));
  return MakeError(ErrorCode::kTimeout, b);
}

}  // namespace hpt::framework
