// The CSV dialect of a sweep's tables: comma-separated cells, no quoting (sweep cells never hold a
// comma, a quote or a newline). The one splitter and joiner for the runner, the figures and tests.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace ecaso::sweep {

/// A CSV held in memory: rows of cells, in file order.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int Column(const std::string& name) const;  ///< -1 when absent
};

/// The cells of one line; a trailing comma gives a trailing empty cell, an empty line none.
std::vector<std::string> SplitCsv(const std::string& line);

/// The line of `cells`, without the newline.
std::string JoinCsv(const std::vector<std::string>& cells);

/// Reads a CSV written by a sweep. Rows whose cell count differs from the header's (a line cut
/// short by a killed writer) are skipped. Throws std::runtime_error when the file cannot be read.
CsvTable ReadCsv(const std::filesystem::path& path);

}  // namespace ecaso::sweep
