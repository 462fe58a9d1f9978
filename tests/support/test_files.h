// Files the tests read: the checkout's examples and fixtures, and whatever a test wrote.
#pragma once

#include <filesystem>
#include <string>

namespace ecaso::test {

/// The whole file, bytes as they are; "" when it cannot be read (the test's comparison then fails).
std::string ReadFile(const std::filesystem::path& path);

/// `relative` inside the source checkout (ECASO_SOURCE_DIR).
std::string SourcePath(const std::string& relative);

/// examples/<name> inside the checkout.
std::string ExamplePath(const std::string& name);

/// The text of examples/<name>.
std::string ReadExample(const std::string& name);

}  // namespace ecaso::test
