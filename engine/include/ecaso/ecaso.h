// The whole public API of the engine in one include.
#pragma once

#include "ecaso/chance.h"
#include "ecaso/controller.h"
#include "ecaso/direction_lean.h"
#include "ecaso/enum_names.h"
#include "ecaso/kalman.h"
#include "ecaso/mission.h"
#include "ecaso/paper_variants.h"
#include "ecaso/planner.h"
#include "ecaso/result.h"
#include "ecaso/scenario.h"
#include "ecaso/scenario_generator.h"
#include "ecaso/stall_detector.h"
#include "ecaso/validation.h"
#include "ecaso/version.h"
