// Media types of requests and responses: the Accept header of the mission endpoint and JSON
// Content-Type checks.
#pragma once

#include <string_view>

namespace ecaso::http {

/// What the client's Accept header lets the mission endpoint answer with.
enum class MissionRepresentation { kJson, kPng, kGeoJson, kGif, kHtml, kNotAcceptable };
/// Absent or empty Accept means JSON. Among equal q-values an explicitly named type beats a
/// wildcard, and JSON beats PNG, which beats GeoJSON (application/geo+json), which beats the
/// animated GIF (image/gif), which beats the replay page (text/html).
MissionRepresentation NegotiateMissionRepresentation(std::string_view accept);

/// True for application/json and any application/*+json, with or without parameters.
bool IsJsonMediaType(std::string_view content_type);

}  // namespace ecaso::http
