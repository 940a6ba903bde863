#pragma once
// SIGINT and SIGTERM as a request to stop: the one handler a process has for them. The
// participants (narrate node), the CLI's long commands (topic echo, bag record|play) and the
// launch supervisor all use it, so a Ctrl-C or the launcher's SIGINT means the same everywhere.

#include <csignal>

namespace narrate {

/// The process's stop requests. install() puts the handler in place once (it stays for the
/// life of the process); the handler only counts, remembers the signal and writes a byte to a
/// pipe, all async-signal-safe, so a thread can ask requested(), block in wait_for(), or poll()
/// fd() beside its other descriptors. A request stays until clear(), so every waiter sees it.
class StopSignal {
 public:
  /// Called from the signal handler with the signal number: must be async-signal-safe.
  using Listener = void (*)(int signo, void* context) noexcept;

  /// While it lives, every request is also handed to a listener, in the signal handler.
  class Forward {
   public:
    ~Forward();
    Forward(const Forward&) = delete;
    Forward& operator=(const Forward&) = delete;

   private:
    friend class StopSignal;
    Forward(Listener listener, void* context);
    Listener listener_;
    void* context_;
  };

  /// Installs the SIGINT and SIGTERM handler on the first call; every call returns the one
  /// instance. Throws std::system_error when the pipe or the handler cannot be set up.
  static StopSignal& install();

  /// True once SIGINT, SIGTERM or request() came since install() or clear().
  bool requested() const noexcept;
  /// How many came since install() or clear().
  int count() const noexcept;
  /// The last signal number that came (0: none since clear()).
  int last() const noexcept;
  /// Blocks until a stop is requested or `timeout_s` passes (0: only looks); true when requested.
  bool wait_for(double timeout_s) const;
  /// Readable while a stop is requested, for a poll() loop; never read it (clear() drains it).
  int fd() const noexcept { return read_; }
  /// As if `signo` had come: another thread wants the process to stop. Async-signal-safe.
  void request(int signo = SIGINT) noexcept;
  /// Forgets the requests so far (a command that starts anew in the same process).
  void clear() noexcept;
  /// Hands every request from now on to `listener(signo, context)` too, until the returned
  /// Forward is destroyed. One at a time: throws std::logic_error while another is active.
  [[nodiscard]] Forward forward(Listener listener, void* context);

  StopSignal(const StopSignal&) = delete;
  StopSignal& operator=(const StopSignal&) = delete;

 private:
  StopSignal();
  static void deliver(int signo) noexcept;  // the handler's work
  int read_ = -1;                           // the pipe's end the handler's bytes come out of
};

}  // namespace narrate
