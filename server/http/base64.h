// Base64 (RFC 4648, with padding) for the PNG embedded in a mission result.
#pragma once

#include <string>
#include <vector>

namespace ecaso::http {

std::string Base64Encode(const std::vector<unsigned char>& bytes);

}  // namespace ecaso::http
