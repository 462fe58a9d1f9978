# Writes the OpenAPI document into a C++ source as a raw string, so the binary serves the spec
# it was built with.
file(READ ${INPUT} spec)
file(WRITE ${OUTPUT} "// Generated from openapi/openapi.yaml; do not edit.\n#include \"openapi_spec.h\"\n"
  "namespace ecaso {\nconst char* OpenApiYaml() {\n  return R\"ecaso_spec(${spec})ecaso_spec\";\n}\n}  // namespace ecaso\n")
