// libFuzzer target: the DDCMP stream decoder, the link state machine behind it and the ALTER
// payload decoders, on arbitrary bytes split into arbitrary reads. Besides the sanitizers it
// checks that every message the decoder reports re-encodes to bytes that decode to the same
// message, and that the decoder's byte accounting matches what it was fed.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "hpt/puma_alter/alter.h"
#include "hpt/puma_alter/ddcmp.h"
#include "hpt/puma_alter/ddcmp_link.h"

namespace {

void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_ddcmp invariant failed: %s\n", what);
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace hpt::puma_alter;
  if (size == 0) return 0;
  // First byte: read size pattern (1..16 bytes per read); the rest is the line.
  const std::size_t chunk = 1 + (data[0] & 0x0Fu);
  const bool small_max = (data[0] & 0x10u) != 0;
  DdcmpStreamDecoder decoder(small_max ? 32 : 512);
  DdcmpLinkConfig cfg;
  cfg.drop_unacked_on_nak = (data[0] & 0x20u) != 0;
  DdcmpLink link(cfg);
  std::vector<std::uint8_t> out;
  link.Start(0, &out);
  std::vector<DecodeEvent> events;
  std::vector<std::vector<std::uint8_t>> delivered;
  std::int64_t now = 0;
  for (std::size_t i = 1; i < size; i += chunk) {
    const std::size_t n = std::min(chunk, size - i);
    events.clear();
    decoder.Feed(std::span<const std::uint8_t>(data + i, n), &events);
    for (const DecodeEvent& e : events) {
      Check(e.end_offset > e.offset && e.end_offset <= decoder.bytes_consumed(), "event offsets");
      if (e.kind == DecodeEventKind::kMessage) {
        const auto bytes = Encode(e.message);
        auto back = DecodeFrame(bytes);
        Check(back.has_value(), "re-encoded message decodes");
        Check(back->index() == e.message.index(), "same kind after re-encoding");
        if (const auto* d = std::get_if<DataMessage>(&e.message)) {
          Check(std::get<DataMessage>(*back) == *d, "same data message after re-encoding");
          (void)DecodeStatus(d->data);
          (void)DecodeCorrection(d->data);
        } else {
          Check(std::get<ControlMessage>(*back) == std::get<ControlMessage>(e.message), "same control message");
        }
      }
      link.OnEvent(e, now, &out, &delivered);
    }
    now += 1'000'000;
    link.Poll(now, &out);
    if (link.running() && (i & 3u) == 0) (void)link.SendData(std::span<const std::uint8_t>(data + i, n), now, &out);
    out.clear();
    delivered.clear();
  }
  Check(decoder.bytes_consumed() == size - 1, "every byte consumed");
  (void)DecodeFrame(std::span<const std::uint8_t>(data + 1, size - 1));
  return 0;
}
