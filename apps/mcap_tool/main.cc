// hpt_mcap_tool: inspect, dump, check and recover MCAP recordings.
//   hpt_mcap_tool info <file> [--no-verify]          summary: channels, counts, chunks, attachments,
//                                                    and a pass over the data comparing every CRC
//   hpt_mcap_tool cat <file> [--topic T]... [--start-ns N] [--end-ns N] [--linear]
//   hpt_mcap_tool check <file>                       linear pass with every CRC; problems with offsets
//   hpt_mcap_tool recover <in> <out> [--compression zstd|lz4|none]
// `info` reads the summary section for its figures, then (unless --no-verify) reads every record
// to compare the CRCs the file holds: each chunk's, each attachment's and the data section's. Its
// last line says which it compared ("crc:         verified ...") or that it did not; a CRC that
// does not match is listed with the byte offset of its record and fails the command (exit 1).
// Exit codes: 0 fine, 1 problems found (for info: a CRC mismatch or a damaged record too) or the
// operation failed, 2 bad command line.
#include <cinttypes>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "hpt/cli/command_line.h"
#include "hpt/recorder/mcap_reader.h"
#include "hpt/recorder/mcap_recovery.h"

namespace {

using hpt::recorder::McapReader;

std::string Seconds(uint64_t ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f s", static_cast<double>(ns) * 1e-9);
  return buf;
}

// The CRC pass of `info`: compares every CRC the file holds and prints what it compared and
// every problem met. Returns 0 when everything matched and no record was damaged, else 1.
int ReportCrcs(const hpt::recorder::LinearScan& scan) {
  std::printf("crc:         verified %" PRIu64 " chunk CRCs, %" PRIu64 " attachment CRCs, data section CRC %s: %s\n",
              scan.chunk_crcs_checked, scan.attachment_crcs_checked, scan.data_crc_checked ? "compared" : "absent",
              scan.crc_mismatches == 0 ? "all match" : (std::to_string(scan.crc_mismatches) + " do not match").c_str());
  for (const auto& p : scan.problems) std::printf("problem: %s\n", p.ToString().c_str());
  if (scan.problem_count > scan.problems.size()) {
    std::printf("... and %" PRIu64 " more problems\n", scan.problem_count - scan.problems.size());
  }
  return scan.problem_count == 0 ? 0 : 1;
}

int VerifyCrcs(McapReader* reader) {
  auto scan = reader->ReadLinear({}, [](const hpt::recorder::MessageView&) { return true; });
  if (!scan) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", scan.error().message.c_str());
    return 1;
  }
  return ReportCrcs(*scan);
}

int Info(const std::string& path, bool verify) {
  auto reader = McapReader::Open(path);
  if (!reader) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", reader.error().message.c_str());
    return 1;
  }
  std::printf("file:        %s (%" PRIu64 " bytes)\n", path.c_str(), (*reader)->size());
  auto summary = (*reader)->ReadSummary();
  if (summary) {
    const auto& s = *summary;
    std::printf("header:      profile '%s', library '%s'\n", s.header.profile.c_str(), s.header.library.c_str());
    if (s.statistics) {
      const auto& st = *s.statistics;
      std::printf("messages:    %" PRIu64 " from %" PRIu64 " to %" PRIu64 " ns (%s)\n", st.message_count,
                  st.message_start_time, st.message_end_time, Seconds(st.message_end_time - st.message_start_time).c_str());
      std::printf("chunks:      %u", st.chunk_count);
      std::map<std::string, int> by_compression;
      uint64_t compressed = 0;
      uint64_t uncompressed = 0;
      for (const auto& ci : s.chunk_indexes) {
        ++by_compression[ci.compression.empty() ? "none" : ci.compression];
        compressed += ci.compressed_size;
        uncompressed += ci.uncompressed_size;
      }
      for (const auto& [name, n] : by_compression) std::printf(" (%d %s)", n, name.c_str());
      if (compressed > 0) {
        std::printf(", %" PRIu64 " -> %" PRIu64 " bytes (ratio %.2f)", uncompressed, compressed,
                    static_cast<double>(uncompressed) / static_cast<double>(compressed));
      }
      std::printf("\n");
    }
    std::printf("channels:    %zu\n", s.channels.size());
    for (const auto& [id, c] : s.channels) {
      const auto sc = s.schemas.find(c.schema_id);
      const uint64_t n = s.statistics && s.statistics->channel_message_counts.count(id)
                             ? s.statistics->channel_message_counts.at(id)
                             : 0;
      std::printf("  %3u %-36s %8" PRIu64 " msgs  %s  [%s/%s]\n", id, c.topic.c_str(), n,
                  sc == s.schemas.end() ? "(no schema)" : sc->second.name.c_str(), c.message_encoding.c_str(),
                  sc == s.schemas.end() ? "-" : sc->second.encoding.c_str());
    }
    std::printf("attachments: %zu\n", s.attachment_indexes.size());
    for (const auto& a : s.attachment_indexes) {
      std::printf("  %s (%s, %" PRIu64 " bytes)\n", a.name.c_str(), a.media_type.c_str(), a.data_size);
    }
    std::printf("metadata:    %zu\n", s.metadata_indexes.size());
    for (const auto& mi : s.metadata_indexes) {
      auto m = (*reader)->ReadMetadata(mi);
      if (!m) {
        std::printf("  %s: %s\n", mi.name.c_str(), m.error().message.c_str());
        continue;
      }
      std::printf("  %s\n", m->name.c_str());
      for (const auto& [k, v] : m->metadata) std::printf("    %s: %s\n", k.c_str(), v.c_str());
    }
    if (!verify) {
      std::printf("crc:         not verified (--no-verify)\n");
      return 0;
    }
    return VerifyCrcs(reader->get());
  }
  std::printf("summary:     unavailable (%s); linear pass:\n", summary.error().message.c_str());
  std::map<uint16_t, uint64_t> counts;
  auto scan = (*reader)->ReadLinear({}, [&](const hpt::recorder::MessageView& m) {
    ++counts[m.channel->id];
    return true;
  });
  if (!scan) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", scan.error().message.c_str());
    return 1;
  }
  std::printf("messages:    %" PRIu64 " in %" PRIu64 " good chunks (%" PRIu64 " bad), intact up to byte %" PRIu64 "\n",
              scan->messages, scan->chunks_ok, scan->chunks_bad, scan->valid_end);
  for (const auto& [id, c] : scan->channels) {
    std::printf("  %3u %-36s %8" PRIu64 " msgs\n", id, c.topic.c_str(), counts[id]);
  }
  (void)ReportCrcs(*scan);
  return 1;
}

int Cat(const std::string& path, const hpt::recorder::ReadFilter& filter, bool linear) {
  auto reader = McapReader::Open(path);
  if (!reader) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", reader.error().message.c_str());
    return 1;
  }
  auto print = [](const hpt::recorder::MessageView& m) {
    std::printf("%" PRIu64 " %s seq %u pub %" PRIu64 " %zu bytes", m.log_time, m.channel->topic.c_str(), m.sequence,
                m.publish_time, m.data.size());
    for (size_t i = 0; i < m.data.size() && i < 16; ++i) std::printf("%s%02x", i == 0 ? " : " : " ", m.data[i]);
    std::printf("\n");
    return true;
  };
  std::vector<hpt::recorder::Problem> problems;
  hpt::Status s = hpt::Ok();
  if (linear) {
    auto scan = (*reader)->ReadLinear(filter, print);
    if (!scan) s = scan.error();
    else problems = scan->problems;
  } else {
    s = (*reader)->ReadMessages(filter, print, nullptr, &problems);
  }
  for (const auto& p : problems) std::fprintf(stderr, "problem: %s\n", p.ToString().c_str());
  if (!s) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", s.error().message.c_str());
    return 1;
  }
  return problems.empty() ? 0 : 1;
}

int Check(const std::string& path) {
  auto reader = McapReader::Open(path);
  if (!reader) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", reader.error().message.c_str());
    return 1;
  }
  auto scan = (*reader)->ReadLinear({}, [](const hpt::recorder::MessageView&) { return true; });
  if (!scan) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", scan.error().message.c_str());
    return 1;
  }
  auto summary = (*reader)->ReadSummary();
  std::printf("%s: %" PRIu64 " messages, %" PRIu64 " good chunks, %" PRIu64 " bad chunks, %" PRIu64
              " unknown records; data CRC %s; footer %s; summary %s\n",
              path.c_str(), scan->messages, scan->chunks_ok, scan->chunks_bad, scan->unknown_records,
              scan->data_crc_ok ? "ok" : "not verified", scan->footer_seen ? "present" : "missing",
              summary ? "ok" : summary.error().message.c_str());
  for (const auto& p : scan->problems) std::printf("problem: %s\n", p.ToString().c_str());
  if (scan->problem_count > scan->problems.size()) {
    std::printf("... and %" PRIu64 " more problems\n", scan->problem_count - scan->problems.size());
  }
  return scan->problem_count == 0 && summary ? 0 : 1;
}

int Recover(const std::string& in, const std::string& out, const std::string& compression) {
  hpt::recorder::McapWriterOptions o;
  auto c = hpt::recorder::ParseCompression(compression);
  if (!c) {
    std::fprintf(stderr, "hpt_mcap_tool: --compression: %s\n", c.error().message.c_str());
    return 2;
  }
  o.compression = *c;
  o.compression_level = *c == hpt::recorder::Compression::kZstd ? 3 : 0;
  auto report = hpt::recorder::RecoverMcap(in, out, o);
  if (!report) {
    std::fprintf(stderr, "hpt_mcap_tool: %s\n", report.error().message.c_str());
    return 1;
  }
  std::printf("%s", report->ToString().c_str());
  std::printf("wrote %s\n", out.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  hpt::cli::App app{"Inspect, dump, check and recover HumanPT MCAP recordings"};
  app.require_subcommand(1);
  std::string file;
  std::string out;
  std::string compression = "zstd";
  std::vector<std::string> topics;
  uint64_t start_ns = 0;
  uint64_t end_ns = UINT64_MAX;
  bool linear = false;

  bool no_verify = false;
  auto* info = app.add_subcommand("info", "summary of a recording, and a pass comparing its CRCs");
  info->add_option("file", file, "MCAP file")->required();
  info->add_flag("--no-verify", no_verify, "summary only: do not read the data to compare the CRCs");
  auto* cat = app.add_subcommand("cat", "one line per message (log time, topic, sequence, size, first bytes)");
  cat->add_option("file", file, "MCAP file")->required();
  cat->add_option("--topic", topics, "only these topics (repeatable)");
  cat->add_option("--start-ns", start_ns, "first log time, ns (inclusive)");
  cat->add_option("--end-ns", end_ns, "last log time, ns (exclusive)");
  cat->add_flag("--linear", linear, "read record by record instead of through the index");
  auto* check = app.add_subcommand("check", "verify every record and CRC; list problems with byte offsets");
  check->add_option("file", file, "MCAP file")->required();
  auto* recover = app.add_subcommand("recover", "write a complete, indexed copy of everything intact");
  recover->add_option("in", file, "damaged or cut MCAP file")->required();
  recover->add_option("out", out, "recovered MCAP file (must differ from in)")->required();
  recover->add_option("--compression", compression, "zstd, lz4 or none");
  if (const auto exit_code = hpt::cli::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (*info) return Info(file, !no_verify);
  if (*cat) return Cat(file, hpt::recorder::ReadFilter{topics, start_ns, end_ns}, linear);
  if (*check) return Check(file);
  if (*recover) return Recover(file, out, compression);
  return 2;
}
