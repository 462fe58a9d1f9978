// The 3D mission picture (Scenario::dimensions == 3): the top view with altitude as colour along
// each path, and the side panel under it (mission_layout.h gives its place).
//
// Altitude colour: the fraction f = (z - floor) / (ceiling - floor), clamped to [0, 1], of the
// scenario's altitude band, on kAltitudeStops: stop k sits at f = k / 8 and colours between two
// stops are mixed linearly in 8-bit RGB, rounded to the nearest. A segment between two path
// points takes the colour of their mean altitude. The colour bar, right of the side panel, runs
// from the floor to the ceiling on the panel's own altitude axis, labelled in metres.
//
// Detail view: the top view's paths and arrowheads in the altitude colour; starts, targets,
// bodies, GPS fixes and estimates keep each UAV's own colour, and so do its lines in the side
// panel, so that the legend's UAV colours still tell the paths apart. Fleet view: the top view's
// and the side panel's paths in the altitude colour (translucent as in 2D); the extra distance,
// which colours the paths in 2D, is given in the legend as the fleet's total and the largest
// UAV's, with its id (the UAV to --focus on). Focus and window apply to the side panel too. The
// side panel draws the band between the floor and the ceiling in the top view's area colour,
// (245, 247, 250) / (33, 36, 43), the floor and ceiling as lines in (150, 156, 166) / (120, 127,
// 140) (light / dark background); a path outside them widens its altitude axis. Each collision
// is a red ring (6 px at 1024) on both UAVs' side-panel lines at its time, and in the fleet view
// each near miss an orange disc, so that the panel tells where along the paths and at what
// altitude they met.
// The GIF animation stays a top view, in the 2D colours.
#pragma once

#include <array>
#include <cstdint>

namespace ecaso::render {

/// Viridis (van der Walt and Smith, CC0) at nine evenly spaced stops, low to high: perceptually
/// uniform and readable under the common colour-vision deficiencies.
inline constexpr std::array<std::array<std::uint8_t, 3>, 9> kAltitudeStops = {{
    {68, 1, 84},
    {71, 45, 123},
    {59, 82, 139},
    {44, 114, 142},
    {33, 144, 140},
    {39, 173, 129},
    {93, 200, 99},
    {170, 220, 50},
    {253, 231, 37},
}};

}  // namespace ecaso::render
