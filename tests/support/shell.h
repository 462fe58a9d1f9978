// Runs the real ecaso binary (or any shell command) the way a user would.
#pragma once

#include <string>

namespace ecaso::test {

struct ShellOutcome {
  int exit_code = -1;  ///< -1 when the command could not start or did not exit normally
  std::string output;  ///< what the command wrote to stdout (add "2>&1" to the command for stderr)
};

/// Runs `command` through /bin/sh and waits for it.
ShellOutcome RunShell(const std::string& command);

/// The path of the ecaso binary under test (ECASO_BINARY).
std::string EcasoBinary();

}  // namespace ecaso::test
