#include "csv.h"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ecaso::sweep {

int CsvTable::Column(const std::string& name) const {
  const auto it = std::find(header.begin(), header.end(), name);
  return it == header.end() ? -1 : static_cast<int>(it - header.begin());
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> cells;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, ',')) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

std::string JoinCsv(const std::vector<std::string>& cells) {
  std::string line;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) line += ',';
    line += cells[i];
  }
  return line;
}

CsvTable ReadCsv(const std::filesystem::path& path) {
  CsvTable table;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot read " + path.string());
  std::string line;
  if (std::getline(in, line)) table.header = SplitCsv(line);
  while (std::getline(in, line)) {
    auto cells = SplitCsv(line);
    if (cells.size() == table.header.size()) table.rows.push_back(std::move(cells));
  }
  return table;
}

}  // namespace ecaso::sweep
