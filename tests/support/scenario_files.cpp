#include "scenario_files.h"

#include "json_codec.h"
#include "test_files.h"

#include <gtest/gtest.h>

namespace ecaso::test {

Scenario ScenarioFromText(const std::string& text) {
  json::ScenarioParse parse = json::ParseScenarioText(text);
  EXPECT_TRUE(parse.scenario) << (parse.errors.empty() ? "" : parse.errors.front().message);
  return parse.scenario ? *parse.scenario : Scenario{};
}

Scenario ScenarioFromFile(const std::string& path) {
  const std::string text = ReadFile(path);
  EXPECT_FALSE(text.empty()) << "cannot read " << path;
  return ScenarioFromText(text);
}

Scenario ExampleScenario(const std::string& name) { return ScenarioFromFile(ExamplePath(name)); }

}  // namespace ecaso::test
