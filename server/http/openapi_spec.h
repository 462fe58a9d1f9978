#pragma once

namespace ecaso {

/// openapi/openapi.yaml, embedded at build time.
const char* OpenApiYaml();

}  // namespace ecaso
