// The one name table per enum (ecaso/enum_names.h): both ways round, and against every enum list
// the OpenAPI contract (openapi/openapi.yaml, read from the source tree) spells for it.
#include "ecaso/enum_names.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace ecaso {
namespace {

using NameSet = std::set<std::string>;

template <class Enum>
NameSet TableNames() {
  const std::vector<std::string> names = NamesOf<Enum>();
  return {names.begin(), names.end()};
}

template <class Enum>
void ExpectRoundTrip() {
  NameSet seen;
  for (const EnumName<Enum>& entry : NameTable(Enum{})) {
    EXPECT_STREQ(AsString(entry.value), entry.name);
    const std::optional<Enum> back = FromString<Enum>(entry.name);
    ASSERT_TRUE(back.has_value()) << entry.name;
    EXPECT_EQ(*back, entry.value) << entry.name;
    EXPECT_TRUE(seen.insert(entry.name).second) << "duplicate name " << entry.name;
  }
  EXPECT_FALSE(FromString<Enum>("no-such-name").has_value());
  EXPECT_FALSE(FromString<Enum>("").has_value());
}

TEST(EnumNames, EveryTableRoundTrips) {
  ExpectRoundTrip<PlannerMethod>();
  ExpectRoundTrip<SeparationForm>();
  ExpectRoundTrip<UncertaintySource>();
  ExpectRoundTrip<ChanceFormula>();
  ExpectRoundTrip<DirectionCorrection>();
  ExpectRoundTrip<OnArrival>();
  ExpectRoundTrip<ObstacleShape>();
  ExpectRoundTrip<MissionStatus>();
  ExpectRoundTrip<SolveStatus>();
  ExpectRoundTrip<RequirementSource>();
  ExpectRoundTrip<ControllerRule>();
  ExpectRoundTrip<BudgetShortfall>();
  EXPECT_EQ(NameTable(SolveStatus{}).size(), static_cast<std::size_t>(kSolveStatusCount));
}

TEST(EnumNames, TablesCoverEveryValue) {
  // The enums are dense from 0; a value left out of its table would be written as "unknown".
  EXPECT_EQ(NameTable(PlannerMethod{}).size(), 6u);
  for (int v = 0; v < 6; ++v) EXPECT_STRNE(AsString(static_cast<PlannerMethod>(v)), "unknown") << v;
  for (int v = 0; v < 3; ++v) EXPECT_STRNE(AsString(static_cast<DirectionCorrection>(v)), "unknown") << v;
  for (int v = 0; v < 4; ++v) EXPECT_STRNE(AsString(static_cast<MissionStatus>(v)), "unknown") << v;
  for (int v = 0; v < 2; ++v) EXPECT_STRNE(AsString(static_cast<OnArrival>(v)), "unknown") << v;
  for (int v = 0; v < 2; ++v) EXPECT_STRNE(AsString(static_cast<ObstacleShape>(v)), "unknown") << v;
  for (int v = 0; v < kSolveStatusCount; ++v) EXPECT_STRNE(AsString(static_cast<SolveStatus>(v)), "unknown") << v;
  for (int v = 0; v < kRequirementSourceCount; ++v) EXPECT_STRNE(AsString(static_cast<RequirementSource>(v)), "unknown") << v;
  for (int v = 0; v < kControllerRuleCount; ++v) EXPECT_STRNE(AsString(static_cast<ControllerRule>(v)), "unknown") << v;
  EXPECT_EQ(NameTable(BudgetShortfall{}).size(), static_cast<std::size_t>(kBudgetShortfallCount));
  for (int v = 0; v < kBudgetShortfallCount; ++v) EXPECT_STRNE(AsString(static_cast<BudgetShortfall>(v)), "unknown") << v;
}

// Every `enum: [..]` (and `required: [..]`) list of the spec, by the property key it belongs to:
// the nearest key line indented two spaces less.
struct SpecLists {
  std::map<std::string, std::vector<NameSet>> enums;
  std::map<std::string, std::vector<NameSet>> required;
};

NameSet SplitList(const std::string& inside) {
  NameSet names;
  std::stringstream items(inside);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto first = item.find_first_not_of(" '\"");
    const auto last = item.find_last_not_of(" '\"");
    if (first != std::string::npos) names.insert(item.substr(first, last - first + 1));
  }
  return names;
}

SpecLists ReadSpecLists() {
  std::ifstream file(std::string(ECASO_SOURCE_DIR) + "/openapi/openapi.yaml");
  EXPECT_TRUE(file.good());
  static const std::regex key_line(R"(^( *)([A-Za-z_][A-Za-z0-9_]*):\s*$)");
  static const std::regex list_line(R"(^( *)(enum|required): \[(.*)\]\s*$)");
  SpecLists lists;
  std::map<std::size_t, std::string> key_at_indent;
  std::string line;
  std::smatch match;
  while (std::getline(file, line)) {
    if (std::regex_match(line, match, key_line)) {
      key_at_indent[match[1].length()] = match[2];
    } else if (std::regex_match(line, match, list_line)) {
      const std::size_t indent = match[1].length();
      if (indent < 2 || !key_at_indent.count(indent - 2)) continue;
      auto& target = match[2] == "enum" ? lists.enums : lists.required;
      target[key_at_indent[indent - 2]].push_back(SplitList(match[3]));
    }
  }
  return lists;
}

TEST(EnumNames, OpenApiEnumsMatchTheTables) {
  const SpecLists spec = ReadSpecLists();
  const std::map<std::string, NameSet> expected = {
      {"method", TableNames<PlannerMethod>()},
      {"separation", TableNames<SeparationForm>()},
      {"miqp_solver", TableNames<MiqpSolver>()},
      {"uncertainty", TableNames<UncertaintySource>()},
      {"chance_formula", TableNames<ChanceFormula>()},
      {"direction_correction", TableNames<DirectionCorrection>()},
      {"RequirementSource", TableNames<RequirementSource>()},
      {"propertyNames", TableNames<ControllerRule>()},
      {"OnArrival", TableNames<OnArrival>()},
      {"shape", TableNames<ObstacleShape>()},
  };
  for (const auto& [key, names] : expected) {
    ASSERT_TRUE(spec.enums.count(key)) << key << " has no enum in the spec";
    for (const NameSet& listed : spec.enums.at(key)) EXPECT_EQ(listed, names) << key;
  }
  // A kept step's reason is written null, not "none".
  NameSet shortfalls = TableNames<BudgetShortfall>();
  shortfalls.erase(AsString(BudgetShortfall::kNone));
  ASSERT_TRUE(spec.enums.count("BudgetShortfall"));
  for (const NameSet& listed : spec.enums.at("BudgetShortfall")) EXPECT_EQ(listed, shortfalls);
  // `status` is the mission's status in a result, the step's (plus `idle`) in a session step's
  // solver, and `ok` in the health answer; a session's own (SessionStatus) has the mission's names
  // for a fleet that arrived or jammed, and `flying`.
  NameSet step_status = TableNames<SolveStatus>();
  step_status.insert("idle");
  const NameSet session_status = {"flying", AsString(MissionStatus::kCompleted), AsString(MissionStatus::kDeadlock)};
  bool saw_mission = false, saw_step = false;
  ASSERT_TRUE(spec.enums.count("status"));
  for (const NameSet& listed : spec.enums.at("status")) {
    const bool mission = listed == TableNames<MissionStatus>();
    const bool step = listed == step_status;
    saw_mission = saw_mission || mission;
    saw_step = saw_step || step;
    EXPECT_TRUE(mission || step || listed == NameSet{"ok"}) << "an unexpected status enum in the spec";
  }
  EXPECT_TRUE(saw_mission);
  EXPECT_TRUE(saw_step);
  ASSERT_TRUE(spec.enums.count("SessionStatus"));
  for (const NameSet& listed : spec.enums.at("SessionStatus")) EXPECT_EQ(listed, session_status);
  // metrics.solver.status_counts has one key per step status.
  ASSERT_TRUE(spec.required.count("status_counts"));
  for (const NameSet& listed : spec.required.at("status_counts")) EXPECT_EQ(listed, TableNames<SolveStatus>());
}

}  // namespace
}  // namespace ecaso
