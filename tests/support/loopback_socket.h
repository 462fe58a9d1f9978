// A raw TCP connection to a server on this machine, for tests that speak HTTP byte by byte.
#pragma once

namespace ecaso::test {

/// A socket connected to 127.0.0.1:`port`, or -1. The caller closes it.
int ConnectTo(int port);

}  // namespace ecaso::test
