#include "test_files.h"

#include <fstream>
#include <sstream>

namespace ecaso::test {

std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string SourcePath(const std::string& relative) { return std::string(ECASO_SOURCE_DIR) + "/" + relative; }

std::string ExamplePath(const std::string& name) { return SourcePath("examples/" + name); }

std::string ReadExample(const std::string& name) { return ReadFile(ExamplePath(name)); }

}  // namespace ecaso::test
