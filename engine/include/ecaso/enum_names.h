// The one name table of each enum a scenario or result spells out. AsString and FromString read
// it, and so do the JSON reader, the CLI's option checks and the test that holds
// openapi/openapi.yaml's enums to it; a new value is named here once. Tables are in the
// OpenAPI contract's order.
#pragma once

#include "ecaso/controller.h"
#include "ecaso/result.h"

#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace ecaso {

template <class Enum>
struct EnumName {
  Enum value;
  const char* name;
};

// The tag argument only selects the table.
std::span<const EnumName<PlannerMethod>> NameTable(PlannerMethod);
std::span<const EnumName<SeparationForm>> NameTable(SeparationForm);
std::span<const EnumName<MiqpSolver>> NameTable(MiqpSolver);
std::span<const EnumName<UncertaintySource>> NameTable(UncertaintySource);
std::span<const EnumName<ChanceFormula>> NameTable(ChanceFormula);
std::span<const EnumName<DirectionCorrection>> NameTable(DirectionCorrection);
std::span<const EnumName<OnArrival>> NameTable(OnArrival);
std::span<const EnumName<ObstacleShape>> NameTable(ObstacleShape);
std::span<const EnumName<MissionStatus>> NameTable(MissionStatus);
std::span<const EnumName<SolveStatus>> NameTable(SolveStatus);
std::span<const EnumName<RequirementSource>> NameTable(RequirementSource);
std::span<const EnumName<ControllerRule>> NameTable(ControllerRule);
std::span<const EnumName<BudgetShortfall>> NameTable(BudgetShortfall);

/// The value named `name`, or nullopt for a name not in the table.
template <class Enum>
std::optional<Enum> FromString(std::string_view name) {
  for (const EnumName<Enum>& entry : NameTable(Enum{}))
    if (name == entry.name) return entry.value;
  return std::nullopt;
}

/// Every name of the enum, in table order (for CLI::IsMember and error messages).
template <class Enum>
std::vector<std::string> NamesOf() {
  std::vector<std::string> names;
  for (const EnumName<Enum>& entry : NameTable(Enum{})) names.emplace_back(entry.name);
  return names;
}

}  // namespace ecaso
