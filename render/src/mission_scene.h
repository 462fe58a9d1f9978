// Composes the mission picture on a canvas: area, paths, markers, labels, legend and caption.
#pragma once

#include "mission_canvas.h"

#include "ecaso/render/mission_layout.h"
#include "ecaso/render/mission_png.h"

namespace ecaso::render {

/// Submits the whole picture (background included) to the canvas; does not flush it.
void PaintMission(Canvas& canvas, const Scenario& scenario, const MissionResult& result,
                  const RenderOptions& options, const MissionLayout& layout);

}  // namespace ecaso::render
