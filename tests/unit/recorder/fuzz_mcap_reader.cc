// libFuzzer target: any byte string given to the MCAP reader is read (summary, indexed, linear,
// attachments, metadata) without a crash, an out-of-bounds access or an unbounded allocation.
// Built only in the `fuzz` preset (tests/fuzz/CMakeLists.txt); seeds in tests/fuzz/corpus/fuzz_mcap_reader/.
#include <cstddef>
#include <cstdint>

#include "hpt/recorder/mcap_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  hpt::recorder::McapReaderOptions options;
  options.max_record_bytes = 1u << 20;  // a 4 KiB input may claim huge chunks: refuse, never allocate
  options.max_problems_kept = 16;
  auto reader = hpt::recorder::McapReader::FromBytes({data, size}, options);
  uint64_t bytes = 0;
  auto count = [&](const hpt::recorder::MessageView& m) {
    bytes += m.data.size();
    return true;
  };
  auto summary = reader->ReadSummary();
  if (summary) {
    (void)reader->ReadIndexed({}, count);
    for (const auto& a : summary->attachment_indexes) (void)reader->ReadAttachment(a);
    for (const auto& m : summary->metadata_indexes) (void)reader->ReadMetadata(m);
  }
  (void)reader->ReadLinear({}, count);
  bool used_index = false;
  (void)reader->ReadMessages({{"a"}, 10, 1000}, count, &used_index, nullptr);
  return 0;
}
