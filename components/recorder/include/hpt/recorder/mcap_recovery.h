#pragma once
/// @file
/// Recovery of an MCAP file that was cut short (a recorder killed, a full disk) or damaged.
///
/// RecoverMcap() reads the input linearly (McapReader::ReadLinear) and writes a new, complete and
/// indexed file holding everything that was intact: every Schema and Channel, every complete chunk
/// whose CRC and compression check out (its messages, with their original sequence numbers and
/// times), messages outside chunks, Metadata and Attachments (CRC checked). A chunk cut by the end
/// of the file, a chunk with a bad CRC, and records after a length that runs past the end are
/// dropped and reported with their byte offsets. Message Index records are rebuilt, so missing or
/// damaged indexes cost nothing.

#include <cstdint>
#include <string>
#include <vector>

#include "hpt/core/expected.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_writer.h"

namespace hpt::recorder {

/// What RecoverMcap() kept and dropped.
struct RecoveryReport {
  uint64_t input_bytes = 0;
  uint64_t valid_end = 0;        ///< input offset after the last intact record
  bool input_complete = false;   ///< the input already ended with a Footer and magic
  uint64_t chunks_kept = 0;
  uint64_t chunks_dropped = 0;
  uint64_t messages_kept = 0;
  uint64_t schemas_kept = 0;
  uint64_t channels_kept = 0;
  uint64_t attachments_kept = 0;
  uint64_t metadata_kept = 0;
  std::vector<Problem> problems;  ///< what was wrong with the input, with byte offsets
  /// A few lines for a terminal.
  std::string ToString() const;
};

/// Recovers `input_path` into `output_path` (which must differ) written with `options`.
/// Errors: kInvalidArgument (same path), kNotFound / kIoError for either file, kProtocolError
/// when the input is not an MCAP file at all (no leading magic).
Expected<RecoveryReport> RecoverMcap(const std::string& input_path, const std::string& output_path,
                                     const McapWriterOptions& options = {});

}  // namespace hpt::recorder
