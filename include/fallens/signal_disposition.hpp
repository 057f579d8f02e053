#pragma once

#include <csignal>

namespace fallens {

// A signal the parent set to be ignored (a shell's background job ignores SIGINT) stays
// ignored: a Ctrl-C meant for the parent must not end the child. Under mpirun this changes
// nothing: its ranks start with SIGINT handled, whatever mpirun's own disposition.
inline void handle_unless_ignored(int sig, void (*handler)(int)) {
  if (std::signal(sig, handler) == SIG_IGN) std::signal(sig, SIG_IGN);
}

}  // namespace fallens
