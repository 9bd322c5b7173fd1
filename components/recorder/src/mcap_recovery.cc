#include "hpt/recorder/mcap_recovery.h"

#include <filesystem>
#include <map>
#include <sstream>

namespace hpt::recorder {

std::string RecoveryReport::ToString() const {
  std::ostringstream os;
  os << "input: " << input_bytes << " bytes, intact up to byte " << valid_end
     << (input_complete ? " (complete file)" : " (incomplete)") << "\n"
     << "kept: " << chunks_kept << " chunks, " << messages_kept << " messages, " << schemas_kept << " schemas, "
     << channels_kept << " channels, " << attachments_kept << " attachments, " << metadata_kept << " metadata\n"
     << "dropped: " << chunks_dropped << " chunks\n";
  for (const Problem& p : problems) os << "  " << p.ToString() << "\n";
  return os.str();
}

Expected<RecoveryReport> RecoverMcap(const std::string& input_path, const std::string& output_path,
                                     const McapWriterOptions& options) {
  std::error_code ec;
  if (std::filesystem::equivalent(input_path, output_path, ec)) {
    return MakeError(ErrorCode::kInvalidArgument, "recovery output " + output_path + " is the input file itself");
  }
  HPT_ASSIGN_OR_RETURN(auto reader, McapReader::Open(input_path));
  // Pass 1: what the file holds (schemas, channels, metadata, attachments, problems).
  HPT_ASSIGN_OR_RETURN(LinearScan scan, reader->ReadLinear(ReadFilter{}, [](const MessageView&) { return true; }));
  if (!scan.header && scan.valid_end <= 8) {
    return MakeError(ErrorCode::kProtocolError,
                     input_path + " is not an MCAP file: " +
                         (scan.problems.empty() ? std::string("no header") : scan.problems.front().ToString()));
  }
  RecoveryReport report;
  report.input_bytes = reader->size();
  report.valid_end = scan.valid_end;
  report.input_complete = scan.footer_seen;
  report.chunks_kept = scan.chunks_ok;
  report.chunks_dropped = scan.chunks_bad;
  report.problems = scan.problems;

  McapWriterOptions out_options = options;
  if (scan.header) out_options.profile = scan.header->profile;
  HPT_ASSIGN_OR_RETURN(auto writer, McapWriter::Create(output_path, out_options));
  std::map<uint16_t, uint16_t> schema_ids{{0, 0}};
  for (const auto& [id, s] : scan.schemas) {
    HPT_ASSIGN_OR_RETURN(schema_ids[id], writer->AddSchema(s.name, s.encoding, s.data));
    ++report.schemas_kept;
  }
  std::map<uint16_t, uint16_t> channel_ids;
  for (const auto& [id, c] : scan.channels) {
    const auto sid = schema_ids.find(c.schema_id);
    HPT_ASSIGN_OR_RETURN(channel_ids[id], writer->AddChannel(c.topic, c.message_encoding,
                                                             sid == schema_ids.end() ? 0 : sid->second, c.metadata));
    ++report.channels_kept;
  }
  for (const Metadata& m : scan.metadata) {
    HPT_TRY(writer->AddMetadata(m));
    ++report.metadata_kept;
  }
  for (const Attachment& a : scan.attachments) {
    HPT_TRY(writer->AddAttachment(a));
    ++report.attachments_kept;
  }
  // Pass 2: the messages, in file order, with their original sequence numbers.
  Status write_status = Ok();
  auto copied = reader->ReadLinear(ReadFilter{}, [&](const MessageView& m) {
    write_status = writer->WriteMessageWithSequence(channel_ids.at(m.channel->id), m.sequence, m.log_time,
                                                    m.publish_time, m.data);
    if (!write_status) return false;
    ++report.messages_kept;
    return true;
  });
  HPT_TRY(copied);
  HPT_TRY(write_status);
  HPT_TRY(writer->Close());
  return report;
}

}  // namespace hpt::recorder
