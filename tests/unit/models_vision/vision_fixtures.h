#pragma once
/// @file
/// Readers for the independently computed vision fixtures in tests/data (CSV with a
/// header line and '#' comments; the rig description rig.json), shared by the vision test suites.

#include <fstream>
#include <map>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hpt/testing/env.h"

namespace hpt::testing {

/// One CSV row, by column name.
using CsvRow = std::map<std::string, std::string>;

/// Reads a CSV file whose first non-comment line is the header. Fails the test (throws) on
/// a missing file.
inline std::vector<CsvRow> ReadCsv(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path.string());
  std::vector<std::string> header;
  std::vector<CsvRow> rows;
  std::string line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (header.empty()) {
      header = cells;
      continue;
    }
    CsvRow row;
    for (std::size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows.push_back(std::move(row));
  }
  return rows;
}

inline double Num(const CsvRow& row, const std::string& key) { return std::stod(row.at(key)); }

/// The value of a scalar `"key": number` in a JSON text (the flat rig.json).
inline double JsonNumber(const std::string& json, const std::string& key) {
  const std::regex re("\"" + key + "\"\\s*:\\s*([-+0-9.eE]+)");
  std::smatch m;
  if (!std::regex_search(json, m, re)) throw std::runtime_error("rig.json has no " + key);
  return std::stod(m[1].str());
}

/// The whole text of a file.
inline std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace hpt::testing
