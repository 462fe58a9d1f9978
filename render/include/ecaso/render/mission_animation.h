// The mission as an animated GIF (giflib), each frame drawn by the mission PNG's OSMesa pipeline.
//
// One frame per trajectory step (the first point to the last), or, past max_frames, max_frames
// steps spread evenly with the first and last kept. A frame shows the area and obstacles, each
// UAV in the air as a dot with a ring of half its required distance (two rings overlap exactly
// when the pair is closer than its required distance, fleet_view.h), a trail of its last
// trail_steps steps, and the time. A pair closer than its required distance is lit in the near-miss
// orange (a line between them, both rings), closer than r_a + r_b in the collision red. Colours:
// UAVs below kFleetViewMinUavs in their palette colour, fleets on the fleet view's ramp. The
// palette is fixed (a 6x6x6 cube plus the picture's own colours), so the bytes depend only on the
// input; the GIF loops forever.
#pragma once

#include "ecaso/render/mission_png.h"

#include <cstddef>
#include <cstdint>
#include <vector>

namespace ecaso::render {

inline constexpr int kMaxAnimationFrames = 3000;
inline constexpr int kMinFrameMs = 20;
inline constexpr int kMaxFrameMs = 5000;
inline constexpr int kMaxTrailSteps = 100;
/// Animations are smaller than pictures: their bytes grow with the frames.
inline constexpr int kMaxAnimationSide = 2048;

struct AnimationOptions {
  int width = 1024;   ///< pixels, kMinImageSide..kMaxAnimationSide
  int height = 1024;  ///< pixels, kMinImageSide..kMaxAnimationSide
  Background background = Background::kLight;
  int max_frames = 600;  ///< 1..kMaxAnimationFrames
  int frame_ms = 100;    ///< shown per frame, kMinFrameMs..kMaxFrameMs (stored in 10 ms units)
  int trail_steps = 8;   ///< 0..kMaxTrailSteps
  bool geodetic = false; ///< as RenderOptions::geodetic
};

/// Every problem, each naming its field ("width", "height", "background", "frames",
/// "frame_ms", "trail"). Empty means valid.
std::vector<ecaso::FieldError> ValidateAnimationOptions(const AnimationOptions& options);

/// The trajectory steps drawn as frames, in order, for a mission whose longest trajectory has
/// `points` points.
std::vector<std::size_t> AnimationSteps(std::size_t points, int max_frames);

/// An upper bound on the GIF's bytes, whatever is drawn: LZW never spends more than 12 bits on a
/// pixel, plus the sub-block lengths and each frame's headers.
std::uint64_t AnimationByteBound(std::size_t frames, int width, int height);

/// The GIF's bytes. Thread-safe as RenderMissionPng. Throws std::invalid_argument for options
/// ValidateAnimationOptions rejects, std::runtime_error when GL, the font or giflib fail.
std::vector<unsigned char> RenderMissionGif(const ecaso::Scenario& scenario, const ecaso::MissionResult& result,
                                            const AnimationOptions& options);

}  // namespace ecaso::render
