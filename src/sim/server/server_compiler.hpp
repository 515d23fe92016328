#pragma once
// The simulator server's script compiler: received scripts are compiled here, on worker threads
// of their own, so that neither the cycle thread nor the I/O thread ever spends a script's
// compile time (a 1 MB def takes a few hundred milliseconds) and no client's script delays the
// cycle or another client's packets. Programs the controller is done with come back here to be
// destroyed, for the same reason.
//
// Scripts of one connection are compiled in the order they arrived; scripts of different
// connections may finish in any order (two workers, so one big script does not hold up the
// small ones of another client). The workers run at a lower priority than the cycle and the
// I/O thread.

#include "urteleop/sim/server/faults.hpp"
#include "urteleop/sim/urscript/urscript.hpp"

#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace urteleop::sim::detail {

struct CompileJob {
  std::uint64_t sequence{0};  // the script's number in the server's log
  ServerPort port{ServerPort::primary};
  std::uint64_t connection{0};
  std::uint64_t received_cycle{0};  // the newest published cycle when the script was framed
  std::string text{};
};

struct CompiledScript {
  std::uint64_t sequence{0};
  ServerPort port{ServerPort::primary};
  std::uint64_t connection{0};
  std::uint64_t received_cycle{0};
  std::size_t text_bytes{0};
  CompileResult result{};
};

class ScriptCompiler {
 public:
  /// `done` is called on a worker thread with each compiled script, in per-connection order.
  using Done = std::function<void(CompiledScript&&)>;

  ScriptCompiler(const ScriptLimits& limits, Done done, int threads = 2);
  ~ScriptCompiler();  // stop()
  ScriptCompiler(const ScriptCompiler&) = delete;
  ScriptCompiler& operator=(const ScriptCompiler&) = delete;

  /// Queues a script (takes a lock for a moment, never waits for a compile).
  void compile(CompileJob job);
  /// Queues a program to be destroyed on a worker thread.
  void dispose(std::optional<Program> program);
  /// Stops the workers after the compile they are in; queued jobs are dropped. Idempotent.
  void stop();

 private:
  void work();
  /// The first queued job whose connection no worker is compiling; end() when none.
  std::deque<CompileJob>::iterator next_job();

  ScriptLimits limits_;
  Done done_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<CompileJob> jobs_{};
  std::vector<std::optional<Program>> garbage_{};
  std::vector<std::uint64_t> busy_connections_{};
  bool stopping_{false};
  std::vector<std::thread> threads_{};
};

}  // namespace urteleop::sim::detail
