// Colours: the UAV palette (Okabe-Ito) and the chrome of each background.
#pragma once

#include "mission_canvas.h"

#include "ecaso/render/mission_png.h"

#include <cstddef>

namespace ecaso::render {

struct Theme {
  Rgba background;   ///< the image outside the plot
  Rgba area_fill;    ///< the operating area
  Rgba grid;
  Rgba frame;        ///< the plot rectangle's border and ticks
  Rgba area_outline;
  Rgba text;
  Rgba muted_text;
  Rgba label_box;    ///< behind labels drawn over the paths
  Rgba collision;
  Rgba closest;
  Rgba safety;
  Rgba obstacle_fill;     ///< an obstacle itself (opaque)
  Rgba obstacle_buffer;   ///< the band its buffer adds around it (opaque, between area and fill)
  Rgba obstacle_outline;
  Rgba obstacle_text;     ///< its name
};

const Theme& ThemeFor(Background background);

/// Okabe-Ito, in the order blue, orange, bluish green, reddish purple, sky blue, vermillion,
/// yellow, black; black becomes light grey (224, 224, 224) on the dark background. UAVs 8 to 15
/// get the same hues shaded (60% on light, halfway to white on dark; black as mid grey), so
/// that antipodal pairs in large scenarios differ; from 16 on the cycle repeats.
Rgba UavColour(std::size_t index, Background background);

/// The altitude colour of a fraction of the band (altitude_view.h), opaque.
Rgba AltitudeColour(double fraction);

}  // namespace ecaso::render
