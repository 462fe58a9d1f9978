#include "shell.h"

#include <sys/wait.h>

#include <cstdio>

namespace ecaso::test {

ShellOutcome RunShell(const std::string& command) {
  ShellOutcome outcome;
  FILE* pipe = ::popen(command.c_str(), "r");
  if (!pipe) return outcome;
  char buffer[4096];
  std::size_t n = 0;
  while ((n = std::fread(buffer, 1, sizeof buffer, pipe)) > 0) outcome.output.append(buffer, n);
  const int status = ::pclose(pipe);
  outcome.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return outcome;
}

std::string EcasoBinary() { return ECASO_BINARY; }

}  // namespace ecaso::test
