// libFuzzer target: the path file readers (the paper's text lines and the CSV) on arbitrary
// bytes. Besides the sanitizers it checks that whatever a reader accepts formats back to text
// that the same reader accepts again with the same number of points.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string_view>

#include "hpt/path_store/path.h"

namespace {
void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "fuzz_path_files invariant failed: %s\n", what);
    std::abort();
  }
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  if (auto p = hpt::path_store::ParsePathText(text, "fuzz.txt")) {
    auto again = hpt::path_store::ParsePathText(hpt::path_store::FormatPathText(*p), "again.txt");
    Check(again.has_value(), "formatted text path does not parse");
    Check(again->points.size() == p->points.size(), "text round trip changed the point count");
  }
  if (auto p = hpt::path_store::ParsePathCsv(text, "fuzz.csv")) {
    auto again = hpt::path_store::ParsePathCsv(hpt::path_store::FormatPathCsv(*p), "again.csv");
    Check(again.has_value(), "formatted CSV path does not parse");
    Check(again->points.size() == p->points.size(), "CSV round trip changed the point count");
  }
  return 0;
}
