// SIGINT, SIGTERM, SIGHUP (docs/cli.md "Output files and interruptions"): the output files
// being written are removed (finished ones stay whole), one line goes to stderr, and the
// process exits with 128 + the signal's number (130 for SIGINT).
#include <pthread.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstring>
#include <thread>

#include "common.hpp"
#include "usvs/core/output_file.hpp"

namespace usvs::app {

void handle_interrupts() {
  // The signals are blocked in every thread (they inherit the mask) and taken by one thread of
  // their own with sigwait, where removing files is safe. A signal ignored when usvs starts
  // (nohup, a background job of a non-interactive shell) stays ignored.
  sigset_t set;
  sigemptyset(&set);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (sigaction(sig, nullptr, &old) == 0 && old.sa_handler != SIG_IGN) sigaddset(&set, sig);
  }
  pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set] {
    int sig = 0;
    if (sigwait(&set, &sig) != 0) return;
    core::remove_unfinished_outputs();
    std::fprintf(stderr, "\nusvs: error: interrupted (SIG%s); output files not finished were removed\n", sigabbrev_np(sig));
    std::fflush(stderr);
    _exit(128 + sig);
  }).detach();
}

}  // namespace usvs::app
