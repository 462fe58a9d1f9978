// Composes the mission picture on a canvas: area, paths, markers, labels, legend and caption.
#pragma once

#include "mission_canvas.h"

#include "ecaso/render/mission_layout.h"
#include "ecaso/render/mission_png.h"

#include <cstddef>
#include <vector>

namespace ecaso::render {

/// A pair of trajectories (indices into result.trajectories) closer than their required distance.
struct FramePair {
  std::size_t a = 0;
  std::size_t b = 0;
  double distance = 0.0;  ///< m
  double required = 0.0;  ///< m
};

/// What one animation frame shows (mission_animation.h).
struct FrameState {
  std::size_t step = 0;  ///< index into the trajectories' points
  std::size_t last_step = 0;
  double t = 0.0;  ///< s
  int trail_steps = 8;
  double tau = 1.0;  ///< s, how near a collision event's time lights it
  std::vector<FramePair> close;  ///< at this step
  std::size_t near_misses_so_far = 0;
};

/// Submits one animation frame (background included) to the canvas; does not flush it.
void PaintAnimationFrame(Canvas& canvas, const Scenario& scenario, const MissionResult& result,
                         const RenderOptions& options, const MissionLayout& layout, const FrameState& frame);

/// Submits the whole picture (background included) to the canvas; does not flush it.
void PaintMission(Canvas& canvas, const Scenario& scenario, const MissionResult& result,
                  const RenderOptions& options, const MissionLayout& layout);

}  // namespace ecaso::render
