// SimServer: the cycle thread (controller, faults, registers) and the I/O thread (acceptors,
// sessions, publishing), joined by bounded lock-free queues and an eventfd.

#include "server_internal.hpp"
#include "sim/server/script_sockets.hpp"
#include "sim/server/server_compiler.hpp"
#include "state_packets.hpp"

#include "urteleop/runtime/clock.hpp"
#include "urteleop/runtime/cyclic_thread.hpp"
#include "urteleop/runtime/latest_box.hpp"
#include "urteleop/runtime/realtime.hpp"
#include "urteleop/runtime/spsc_queue.hpp"
#include "urteleop/sim/server/sim_controller.hpp"
#include "urteleop/ur/primary.hpp"

#include <sys/eventfd.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <deque>
#include <mutex>
#include <thread>
#include <unordered_map>

namespace urteleop::sim {

using detail::InboxItem;
using detail::PublishCache;
using detail::QueuedMessage;
using detail::Session;
using detail::Snapshot;

namespace {

// CPU time of the calling thread (ns): what its own work cost, whatever else runs.
std::int64_t thread_cpu_ns() noexcept {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<std::int64_t>(t.tv_sec) * 1000000000 + t.tv_nsec;
}

constexpr std::size_t kSnapshotQueue = 256;
constexpr std::size_t kMessageQueue = 256;
constexpr std::size_t kInboxQueue = 1024;
// Requests taken from the inbox per cycle: a flood of scripts is spread over cycles instead of
// making one cycle overrun.
constexpr int kInboxPerCycle = 32;
// When the host stalls the cycle thread (a shared machine or VM; a real controller's real-time
// kernel does not), the controller steps it missed are made up, so that virtual time keeps up
// with the steady clock: at most this many (beyond that virtual time falls behind), ...
constexpr std::uint64_t kMaxCatchUpSteps = 25;
// ... each half a cycle after the one before, not back to back: a client is left half a cycle to
// answer each state package, where a burst would give it none, and a backlog of n steps is made
// up in n cycles. Assumed: no real controller has a backlog to make up.
constexpr double kCatchUpSpacingCycles = 0.5;

runtime::CyclicThreadConfig cycle_thread_config(double cycle_s, int fifo_priority) {
  runtime::CyclicThreadConfig c{"sim-cycle", runtime::s_to_ns(cycle_s), fifo_priority, -1};
  c.catch_up_spacing_ns = runtime::s_to_ns(cycle_s * kCatchUpSpacingCycles);
  c.max_catch_up = kMaxCatchUpSteps;
  return c;
}

// ROBOT_STATE on primary/secondary at 10 Hz.
constexpr double kRobotStatePeriod_s = 0.1;
// The received-script log (SimServer::received_scripts) keeps the newest scripts up to both
// bounds; the oldest go first. Counting goes on (ServerStats::scripts_received).
constexpr std::size_t kScriptLogEntries = 1000;
constexpr std::size_t kScriptLogBytes = 4U * 1024U * 1024U;
// Programs handed back from the cycle per drain, to be destroyed on a compiler thread.
constexpr std::size_t kRetiredQueue = 64;
// Script text waiting to be compiled: beyond either bound the sessions that send more stop
// reading until the compiler catches up (their clients' TCP windows fill), so memory stays
// bounded and the compiler's queue short (it is searched for a job of an idle connection).
constexpr std::size_t kCompileBacklogBytes = 4U * 1024U * 1024U;
constexpr std::size_t kCompileBacklogScripts = 1024;
// Compiled scripts waiting out a script_latency fault.
constexpr std::size_t kMaxDelayedScripts = 1024;
// An accept that fails for want of resources (EMFILE, ENFILE, ENOBUFS, ENOMEM) is retried after
// this long instead of at once: retrying at once spins the I/O thread at a full core.
constexpr auto kAcceptRetry = std::chrono::milliseconds(100);

bool out_of_resources(const asio::error_code& error) {
  const int e = error.value();
  return error.category() == asio::system_category() && (e == EMFILE || e == ENFILE || e == ENOBUFS || e == ENOMEM);
}

struct AtomicPortStats {
  std::atomic<std::uint64_t> accepted{0};
  std::atomic<std::uint64_t> open{0};
  std::atomic<std::uint64_t> bytes_sent{0};
  std::atomic<std::uint64_t> bytes_received{0};
};

// The controller's verdict on a script, sent back to the I/O thread for the log.
struct ScriptOutcome {
  std::uint64_t sequence{0};
  bool accepted{false};
};

asio::ip::address parse_host(const std::string& host) {
  if (host == "localhost") return asio::ip::address_v4::loopback();
  asio::error_code error;
  const asio::ip::address address = asio::ip::make_address(host, error);
  if (error) throw ServerError("host '" + host + "' is not a numeric IPv4 or IPv6 address");
  return address;
}

}  // namespace

struct SimServer::Impl final : detail::ServerCore {
  explicit Impl(ServerConfig c)
      : config_{std::move(c)},
        timing_{series_timing(config_.controller.series)},
        // The server keeps the script log (bounded, readable from any thread); the controller's
        // own would copy every text on the cycle.
        controller_{config_.controller, SimControllerOptions{ScriptLimits{}, 0, 0}},
        faults_{config_.faults, timing_.cycle_s},
        compiler_{ScriptLimits{}, [this](detail::CompiledScript&& done) { from_compiler(std::move(done)); }},
        cycle_thread_{cycle_thread_config(timing_.cycle_s, config_.fifo_priority)} {
    robot_state_every_ =
        std::max<std::uint64_t>(1, static_cast<std::uint64_t>(std::llround(kRobotStatePeriod_s / timing_.cycle_s)));
    controller_.model().set_sockets(&script_sockets_);
  }

  ~Impl() override { stop(); }

  // ---- ServerCore (I/O thread) ----------------------------------------------------------------
  const ServerConfig& config() const override { return config_; }
  double cycle_period_s() const override { return timing_.cycle_s; }

  bool to_cycle(InboxItem&& item) override {
    if (inbox_.try_push(std::move(item))) return true;
    inbox_full_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  const Snapshot& latest() const override { return latest_; }

  bool submit_script(Session& session, std::string_view text) override {
    const std::uint64_t sequence = next_sequence_++;
    {
      std::lock_guard lock{scripts_mutex_};
      scripts_.push_back({session.port(), session.id(), latest_.state.time_s, std::string(text), false, false});
      script_log_bytes_ += text.size();
      while (scripts_.size() > kScriptLogEntries || script_log_bytes_ > kScriptLogBytes) {
        script_log_bytes_ -= scripts_.front().text.size();
        scripts_.pop_front();
        ++first_logged_sequence_;
      }
    }
    scripts_received_.fetch_add(1, std::memory_order_relaxed);
    compile_backlog_bytes_ += text.size();
    ++compile_backlog_scripts_;
    compiler_.compile({sequence, session.port(), session.id(), latest_.state.cycle, std::string(text)});
    if (!compile_backlog_full()) return true;
    paused_sessions_.push_back(session.weak_from_this());
    return false;
  }

  void log(const std::string& line) override {
    if (config_.log) {
      config_.log(line);
    } else {
      std::fprintf(stderr, "sim: %s\n", line.c_str());
    }
  }

  std::unordered_map<std::string, std::uint64_t>& rtde_input_claims() override { return rtde_claims_; }
  RtdeInputs& rtde_inputs() override { return rtde_inputs_; }
  void publish_rtde_inputs() override { rtde_inputs_box_.publish(rtde_inputs_); }

  void forget(Session& session) override {
    auto& list = sessions_[static_cast<std::size_t>(session.port())];
    std::erase_if(list, [&](const std::shared_ptr<Session>& s) { return s.get() == &session; });
    ports_[static_cast<std::size_t>(session.port())].open.fetch_sub(1, std::memory_order_relaxed);
  }

  void count_sent(ServerPort port, std::size_t n) override {
    ports_[static_cast<std::size_t>(port)].bytes_sent.fetch_add(n, std::memory_order_relaxed);
  }
  void count_received(ServerPort port, std::size_t n) override {
    ports_[static_cast<std::size_t>(port)].bytes_received.fetch_add(n, std::memory_order_relaxed);
  }
  void count_slow_drop() override { slow_drops_.fetch_add(1, std::memory_order_relaxed); }
  void count_slow_disconnect() override { slow_disconnects_.fetch_add(1, std::memory_order_relaxed); }

  std::vector<std::uint8_t> version_message() const override {
    const SoftwareVersion v = simulated_software(config_.controller.series);
    const ur::VersionInfo info{
        "URControl", static_cast<std::uint8_t>(v.major), static_cast<std::uint8_t>(v.minor), v.bugfix, v.build,
        v.build_date};
    std::vector<std::uint8_t> bytes(256);
    const auto n = ur::encode_robot_message(
        ur::RobotMessage::make_version(static_cast<std::uint64_t>(latest_.state.time_s * 1000.0), info), bytes);
    bytes.resize(n.ok() ? *n : 0);
    return bytes;
  }

  // ---- Start and stop -------------------------------------------------------------------------
  void start() {
    if (started_) throw ServerError("the server was started already");
    if (const std::string problem = validate(config_); !problem.empty()) throw ServerError(problem);
    const asio::ip::address address = parse_host(config_.host);
    if (!address.is_loopback() && !config_.allow_non_loopback) {
      throw ServerError(
          "host '" + config_.host +
          "' is not a loopback address; binding one must be asked for (ServerConfig::allow_non_loopback)");
    }
    for (std::uint8_t i = 0; i < kServerPortCount; ++i) {
      const auto which = static_cast<ServerPort>(i);
      asio::ip::tcp::acceptor& acceptor = acceptors_[i];
      const asio::ip::tcp::endpoint endpoint{address, config_.ports[which]};
      asio::error_code error;
      acceptor.open(endpoint.protocol(), error);
      if (!error) acceptor.set_option(asio::ip::tcp::acceptor::reuse_address(true), error);
      if (!error) acceptor.bind(endpoint, error);
      if (!error) acceptor.listen(asio::socket_base::max_listen_connections, error);
      if (error) {
        close_acceptors();
        throw ServerError(std::string("cannot listen for ") + to_string(which) + " on " + config_.host + ":" +
                          std::to_string(config_.ports[which]) + ": " + error.message());
      }
      bound_[i] = acceptor.local_endpoint().port();
    }
    wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd_ < 0) {
      close_acceptors();
      throw ServerError("eventfd failed");
    }
    wake_.assign(::dup(wake_fd_));
    started_ = true;
    for (std::uint8_t i = 0; i < kServerPortCount; ++i) accept_next(static_cast<ServerPort>(i));
    wait_for_wake();
    schedule_housekeeping();
    io_thread_ = std::thread([this] {
      // Below the cycle: it sends the state packages and takes the set-points the cycle reads.
      if (config_.fifo_priority > 0) {
        io_scheduling_error_.store(runtime::set_this_thread_fifo(std::max(1, config_.fifo_priority - 1)),
                                   std::memory_order_relaxed);
      }
      io_.run();
    });
    start_ns_ = runtime::steady_now_ns();
    cycle_thread_.start([this](const runtime::CycleInfo& info) noexcept { return on_cycle(info); });
    running_.store(true, std::memory_order_release);
  }

  void stop() {
    if (!started_ || stopped_) return;
    stopped_ = true;
    cycle_thread_.stop();
    compiler_.stop();
    asio::post(io_, [this] {
      close_acceptors();
      for (auto& timer : accept_retry_) timer.cancel();
      for (auto& list : sessions_) {
        const auto copy = list;
        for (const auto& s : copy) s->close("server stopping");
      }
      script_sockets_.shutdown();
      asio::error_code ignored;
      wake_.close(ignored);
      housekeeping_.cancel();
      io_.stop();
    });
    if (io_thread_.joinable()) io_thread_.join();
    if (wake_fd_ >= 0) ::close(wake_fd_);
    wake_fd_ = -1;
    running_.store(false, std::memory_order_release);
  }

  void close_acceptors() {
    for (auto& acceptor : acceptors_) {
      asio::error_code ignored;
      acceptor.close(ignored);
    }
  }

  // ---- I/O thread: accepting ------------------------------------------------------------------
  void accept_next(ServerPort which) {
    const auto index = static_cast<std::size_t>(which);
    acceptors_[index].async_accept([this, which, index](const asio::error_code& error, asio::ip::tcp::socket socket) {
      if (error) {
        if (error == asio::error::operation_aborted || !acceptors_[index].is_open()) return;
        if (!out_of_resources(error)) {
          accept_next(which);  // that one connection failed (reset before it was taken)
          return;
        }
        accept_failures_.fetch_add(1, std::memory_order_relaxed);
        if (!accept_failing_[index]) {
          accept_failing_[index] = true;
          log(std::string("cannot accept ") + to_string(which) + " connections: " + error.message() +
              "; retrying every " + std::to_string(kAcceptRetry.count()) + " ms");
        }
        accept_retry_[index].expires_after(kAcceptRetry);
        accept_retry_[index].async_wait([this, which](const asio::error_code& e) {
          if (!e) accept_next(which);
        });
        return;
      }
      if (accept_failing_[index]) {
        accept_failing_[index] = false;
        log(std::string("accepting ") + to_string(which) + " connections again");
      }
      const std::uint64_t id = ++next_connection_;
      std::shared_ptr<Session> session;
      switch (which) {
        case ServerPort::dashboard:
          session = detail::make_dashboard_session(*this, std::move(socket), id);
          break;
        case ServerPort::rtde:
          session = detail::make_rtde_session(*this, std::move(socket), id);
          break;
        default:
          session = detail::make_script_session(*this, std::move(socket), which, id);
          break;
      }
      sessions_[index].push_back(session);
      ports_[index].accepted.fetch_add(1, std::memory_order_relaxed);
      ports_[index].open.fetch_add(1, std::memory_order_relaxed);
      session->start();
      accept_next(which);
    });
  }

  // ---- Compiler thread → I/O thread → cycle ---------------------------------------------------
  // Called on a compiler thread: the rest happens on the I/O thread.
  void from_compiler(detail::CompiledScript&& done) {
    auto shared = std::make_shared<detail::CompiledScript>(std::move(done));
    asio::post(io_, [this, shared] { on_compiled(std::move(*shared)); });
  }

  void on_compiled(detail::CompiledScript&& done) {
    compile_backlog_bytes_ -= std::min(compile_backlog_bytes_, done.text_bytes);
    compile_backlog_scripts_ -= std::min<std::size_t>(compile_backlog_scripts_, 1);
    if (!compile_backlog_full()) resume_paused_sessions();
    InboxItem item{};
    item.kind = InboxItem::Kind::script;
    item.port = done.port;
    item.connection = done.connection;
    item.sequence = done.sequence;
    item.compiled = std::move(done.result);
    const std::uint64_t latency = faults_.script_latency_cycles();
    if (latency == 0 && delayed_scripts_.empty()) {
      script_to_cycle(std::move(item));
    } else if (delayed_scripts_.size() < kMaxDelayedScripts) {
      delayed_scripts_.push_back({done.received_cycle + latency, std::move(item)});
    } else {
      inbox_full_.fetch_add(1, std::memory_order_relaxed);
      compiler_.dispose(std::move(item.compiled.program));
    }
  }

  void script_to_cycle(InboxItem&& item) {
    if (inbox_.try_push(std::move(item))) return;
    inbox_full_.fetch_add(1, std::memory_order_relaxed);
    compiler_.dispose(std::move(item.compiled.program));
  }

  bool compile_backlog_full() const {
    return compile_backlog_bytes_ > kCompileBacklogBytes || compile_backlog_scripts_ > kCompileBacklogScripts;
  }

  void resume_paused_sessions() {
    auto paused = std::move(paused_sessions_);
    paused_sessions_.clear();
    for (const auto& weak : paused) {
      if (const auto session = weak.lock()) session->resume_reading();
    }
  }

  // ---- I/O thread: publishing what the cycle produced -----------------------------------------
  void wait_for_wake() {
    wake_.async_wait(asio::posix::stream_descriptor::wait_read, [this](const asio::error_code& error) {
      if (error) return;
      std::uint64_t count = 0;
      while (::read(wake_.native_handle(), &count, sizeof count) > 0) {}
      drain_from_cycle();
      wait_for_wake();
    });
  }

  void drain_from_cycle() {
    script_sockets_.service();  // what the cycle's programs asked of their sockets
    Snapshot snapshot{};
    while (snapshots_.try_pop(snapshot)) {
      latest_ = snapshot;
      if (snapshot.faults.disconnect) disconnect_fault();
      if (snapshot.faults.drop_state) {
        fault_dropped_.fetch_add(1, std::memory_order_relaxed);
      } else if (snapshot.faults.delay_cycles > 0) {
        fault_delayed_.fetch_add(1, std::memory_order_relaxed);
        delayed_.push_back({snapshot.state.cycle + snapshot.faults.delay_cycles, snapshot});
      } else {
        publish(snapshot);
      }
      while (!delayed_.empty() && delayed_.front().release_cycle <= snapshot.state.cycle) {
        const Snapshot held = delayed_.front().snapshot;
        delayed_.pop_front();
        publish(held);
      }
    }
    QueuedMessage message{};
    while (messages_.try_pop(message)) broadcast_message(message);
    std::optional<Program> retired{};
    while (retired_.try_pop(retired)) compiler_.dispose(std::move(retired));
    // A script waiting out script_latency goes to the cycle when its start cycle has come.
    while (!delayed_scripts_.empty() && delayed_scripts_.front().start_cycle <= latest_.state.cycle) {
      script_to_cycle(std::move(delayed_scripts_.front().item));
      delayed_scripts_.pop_front();
    }
    ScriptOutcome outcome{};
    if (outcomes_.empty_approx()) return;
    std::lock_guard lock{scripts_mutex_};
    while (outcomes_.try_pop(outcome)) {
      if (outcome.sequence < first_logged_sequence_) continue;  // no longer in the log
      const std::uint64_t index = outcome.sequence - first_logged_sequence_;
      if (index >= scripts_.size()) continue;
      scripts_[index].handled = true;
      scripts_[index].accepted = outcome.accepted;
    }
  }

  void publish(const Snapshot& snapshot) {
    PublishCache& cache = cache_;
    cache.snapshot = &snapshot;
    cache.robot_state.clear();
    cache.first_robot_state.clear();
    cache.robot_state_due = snapshot.state.cycle % robot_state_every_ == 0;
    const ur::RealtimeLayout layout = timing_.realtime_layout;
    const auto written = ur::encode_realtime(detail::realtime_state_of(snapshot.state), layout, cache.realtime);
    cache.realtime_size = written.ok() ? *written : 0;
    for (auto& list : sessions_) {
      // A session may close itself while sending; iterate over a copy.
      const auto copy = list;
      for (const auto& session : copy) {
        if (!session->closed()) session->on_state(cache);
      }
    }
    cache.snapshot = nullptr;
  }

  /// The body of a SAFETY_MODE robot message (after its type byte), big-endian.
  static ur::Bytes safety_payload(std::int32_t code, std::int32_t argument, std::array<std::uint8_t, 17>& out) {
    const auto put32 = [&](std::size_t at, std::uint32_t v) {
      for (std::size_t i = 0; i < 4; ++i) out[at + i] = static_cast<std::uint8_t>(v >> (24U - 8U * i));
    };
    put32(0, static_cast<std::uint32_t>(code));
    put32(4, static_cast<std::uint32_t>(argument));
    out[8] = static_cast<std::uint8_t>(SafetyMode::protective_stop);
    put32(9, 0);
    put32(13, 0);
    return {out.data(), out.size()};
  }

  void broadcast_message(const QueuedMessage& m) {
    std::array<std::uint8_t, 17> safety_bytes{};
    const std::uint64_t ms = static_cast<std::uint64_t>(m.time_s * 1000.0 + 0.5);
    constexpr std::int8_t kControllerSource = -1;
    ur::RobotMessage message{};
    switch (m.kind) {
      case QueuedMessage::Kind::text:
        message = ur::RobotMessage::make_text(ms, kControllerSource, m.text_view());
        break;
      case QueuedMessage::Kind::key:
        message = ur::RobotMessage::make_key(ms, kControllerSource, m.code, 0, m.title_view(), m.text_view());
        break;
      case QueuedMessage::Kind::runtime_exception:
        message = ur::RobotMessage::make_runtime_exception(ms, kControllerSource, m.line, m.column, m.text_view());
        break;
      case QueuedMessage::Kind::safety:
        // SAFETY_MODE: code (the simulator's cause, docs/SIMULATOR.md), argument (the joint or
        // plane), the safety mode the stop put the arm in, report data type and data (none).
        message.timestamp = ms;
        message.source = kControllerSource;
        message.type = ur::RobotMessageType::safety_mode;
        message.payload = safety_payload(m.code, m.argument, safety_bytes);
        break;
    }
    std::array<std::uint8_t, 512> bytes{};
    const auto n = ur::encode_robot_message(message, bytes);
    if (!n.ok()) return;
    const auto copy = sessions_[static_cast<std::size_t>(ServerPort::primary)];
    for (const auto& session : copy) session->on_message({bytes.data(), *n});
  }

  void disconnect_fault() {
    for (std::uint8_t i = 0; i < kServerPortCount; ++i) {
      if ((config_.faults.disconnect_ports & port_bit(static_cast<ServerPort>(i))) == 0) continue;
      const auto copy = sessions_[i];
      for (const auto& s : copy) {
        fault_disconnects_.fetch_add(1, std::memory_order_relaxed);
        s->close("disconnect fault");
      }
    }
  }

  void schedule_housekeeping() {
    housekeeping_.expires_after(std::chrono::milliseconds(100));
    housekeeping_.async_wait([this](const asio::error_code& error) {
      if (error) return;
      const std::int64_t now = runtime::steady_now_ns();
      for (auto& list : sessions_) {
        const auto copy = list;
        for (const auto& s : copy) s->check_stall(now);
      }
      schedule_housekeeping();
    });
  }

  // ---- Cycle thread ---------------------------------------------------------------------------
  runtime::CycleControl on_cycle(const runtime::CycleInfo& /*info*/) noexcept {
    const std::int64_t cpu_before = thread_cpu_ns();
    // One step per cycle, late ones included (the thread spaces them out); steps beyond
    // kMaxCatchUpSteps were dropped (info.missed_before) and virtual time falls behind by them.
    step_once();
    const std::int64_t cpu = thread_cpu_ns() - cpu_before;
    if (cpu > longest_cycle_cpu_ns_.load(std::memory_order_relaxed)) {
      longest_cycle_cpu_ns_.store(cpu, std::memory_order_relaxed);
    }
    const std::uint64_t one = 1;
    [[maybe_unused]] const auto written = ::write(wake_fd_, &one, sizeof one);
    return runtime::CycleControl::keep_running;
  }

  void step_once() noexcept {
    const std::uint64_t cycle = cycle_count_;
    take_requests();
    take_rtde_inputs();
    const CycleFaults faults = faults_.step(cycle);
    if (faults.protective_stop) controller_.model().trigger_protective_stop();
    controller_.step();
    hand_back_retired();
    collect_messages();

    Snapshot& s = next_snapshot_;
    s.state = controller_.state();
    s.registers = controller_.model().rtde_registers();
    s.faults = faults;
    s.has_program = controller_.has_playable_program();
    if (s.state.safety_mode == SafetyMode::protective_stop && !in_protective_stop_) {
      protective_stop_since_s_ = s.state.time_s;
    }
    in_protective_stop_ = s.state.safety_mode == SafetyMode::protective_stop;
    s.protective_stop_since_s = protective_stop_since_s_;
    latest_box_.publish(s.state);
    if (!snapshots_.try_push(s)) state_queue_full_.fetch_add(1, std::memory_order_relaxed);
    cycle_count_ = cycle + 1;
    cycles_.store(cycle_count_, std::memory_order_release);
  }

  void take_requests() {
    InboxItem item{};
    for (int n = 0; n < kInboxPerCycle && inbox_.try_pop(item); ++n) {
      switch (item.kind) {
        case InboxItem::Kind::script:
          start_script(item.sequence, std::move(item.compiled));
          break;
        case InboxItem::Kind::dashboard:
          apply(item.action);
          break;
      }
    }
  }

  // RTDE inputs that arrived before this cycle are what its program reads.
  void take_rtde_inputs() {
    const std::uint64_t published = rtde_inputs_box_.published();
    if (published == rtde_inputs_taken_) return;
    if (rtde_inputs_box_.read(cycle_rtde_inputs_) == 0) return;  // torn throughout: next cycle
    rtde_inputs_taken_ = published;
    controller_.model().set_rtde_inputs(cycle_rtde_inputs_);
  }

  // Compiled on a compiler thread: the cycle only starts it (or refuses it).
  void start_script(std::uint64_t sequence, CompileResult&& compiled) {
    const bool accepted = controller_.submit_compiled(std::move(compiled));
    (void)outcomes_.try_push({sequence, accepted});
    hand_back_retired();
  }

  // Programs the controller is done with are destroyed on a compiler thread, not here.
  void hand_back_retired() {
    std::optional<Program> program{};
    while (controller_.take_retired(program)) {
      if (!retired_.try_push(std::move(program))) return;  // full: it dies here (never in practice)
    }
  }

  void apply(DashboardAction action) {
    ControllerModel& model = controller_.model();
    switch (action) {
      case DashboardAction::none:
        break;
      case DashboardAction::power_on:
        model.power_on();
        break;
      case DashboardAction::power_off:
        controller_.stop_program();
        model.power_off();
        break;
      case DashboardAction::brake_release:
        if (controller_.state().robot_mode == RobotMode::power_off) model.power_on();
        model.release_brakes();
        break;
      case DashboardAction::play:
        controller_.play();
        break;
      case DashboardAction::stop:
        controller_.stop_program();
        break;
      case DashboardAction::pause:
        controller_.pause_program();
        break;
      case DashboardAction::unlock_protective_stop:
        model.unlock_protective_stop();
        break;
      case DashboardAction::restart_safety:
        model.unlock_protective_stop();
        controller_.stop_program();
        model.power_off();
        break;
    }
  }

  void collect_messages() {
    ControllerMessage m{};
    while (controller_.pop_message(m)) {
      QueuedMessage q{};
      q.time_s = controller_.state().time_s;
      switch (m.kind) {
        case ControllerMessage::Kind::text:
          q.kind = QueuedMessage::Kind::text;
          break;
        case ControllerMessage::Kind::program_started:
          q.kind = QueuedMessage::Kind::key;
          q.set_title(ur::kProgramStartedTitle);
          break;
        case ControllerMessage::Kind::program_stopped:
          q.kind = QueuedMessage::Kind::key;
          q.set_title(ur::kProgramStoppedTitle);
          break;
        case ControllerMessage::Kind::error:
          q.kind = QueuedMessage::Kind::runtime_exception;
          q.line = m.line;
          q.column = m.column;
          break;
        case ControllerMessage::Kind::safety:
          q.kind = QueuedMessage::Kind::safety;
          q.code = m.code;
          q.argument = m.argument;
          break;
      }
      q.set_text(m.text());
      (void)messages_.try_push(q);
    }
  }

  // ---- Members: SimServer reads some of them directly (a pimpl of its own) ------------------
 private:
  friend class SimServer;

  ServerConfig config_;
  SeriesTiming timing_;

  // Cycle thread only.
  SimController controller_;
  FaultInjector faults_;
  RtdeInputs cycle_rtde_inputs_{};
  std::uint64_t rtde_inputs_taken_{0};
  std::uint64_t cycle_count_{0};
  bool in_protective_stop_{false};
  double protective_stop_since_s_{0.0};
  Snapshot next_snapshot_{};

  // Between the threads.
  runtime::SpscQueue<Snapshot, kSnapshotQueue> snapshots_{};
  runtime::SpscQueue<QueuedMessage, kMessageQueue> messages_{};
  runtime::SpscQueue<InboxItem, kInboxQueue> inbox_{};
  runtime::SpscQueue<ScriptOutcome, kInboxQueue> outcomes_{};
  runtime::SpscQueue<std::optional<Program>, kRetiredQueue> retired_{};
  runtime::LatestBox<ControllerState> latest_box_{};
  runtime::LatestBox<RtdeInputs> rtde_inputs_box_{};
  int wake_fd_{-1};
  std::atomic<std::uint64_t> cycles_{0};
  std::atomic<std::uint64_t> state_queue_full_{0};
  std::atomic<std::uint64_t> inbox_full_{0};
  std::atomic<std::uint64_t> slow_drops_{0};
  std::atomic<std::uint64_t> slow_disconnects_{0};
  std::atomic<std::uint64_t> fault_dropped_{0};
  std::atomic<std::uint64_t> fault_delayed_{0};
  std::atomic<std::uint64_t> fault_disconnects_{0};
  std::atomic<std::uint64_t> scripts_received_{0};
  std::atomic<std::uint64_t> accept_failures_{0};
  std::array<AtomicPortStats, kServerPortCount> ports_{};
  std::array<std::atomic<std::uint16_t>, kServerPortCount> bound_{};
  std::atomic<bool> running_{false};
  mutable std::mutex scripts_mutex_;
  std::deque<ReceivedScript> scripts_{};  // the newest kScriptLogEntries / kScriptLogBytes
  std::size_t script_log_bytes_{0};
  std::uint64_t first_logged_sequence_{0};  // sequence number of scripts_.front()

  // I/O thread only (after start()).
  asio::io_context io_{1};
  std::array<asio::ip::tcp::acceptor, kServerPortCount> acceptors_{
      asio::ip::tcp::acceptor{io_}, asio::ip::tcp::acceptor{io_}, asio::ip::tcp::acceptor{io_},
      asio::ip::tcp::acceptor{io_}, asio::ip::tcp::acceptor{io_}};
  asio::posix::stream_descriptor wake_{io_};
  asio::steady_timer housekeeping_{io_};
  std::array<std::vector<std::shared_ptr<Session>>, kServerPortCount> sessions_{};
  Snapshot latest_{};
  PublishCache cache_{};
  struct Delayed {
    std::uint64_t release_cycle;
    Snapshot snapshot;
  };
  std::deque<Delayed> delayed_{};
  std::uint64_t next_connection_{0};
  std::unordered_map<std::string, std::uint64_t> rtde_claims_{};
  RtdeInputs rtde_inputs_{};  // what RTDE clients have written (rtde_inputs_box_ hands it over)
  std::uint64_t robot_state_every_{12};
  std::array<asio::steady_timer, kServerPortCount> accept_retry_{asio::steady_timer{io_}, asio::steady_timer{io_},
                                                                 asio::steady_timer{io_}, asio::steady_timer{io_},
                                                                 asio::steady_timer{io_}};
  std::array<bool, kServerPortCount> accept_failing_{};
  std::uint64_t next_sequence_{0};
  std::size_t compile_backlog_bytes_{0};
  std::size_t compile_backlog_scripts_{0};
  std::vector<std::weak_ptr<Session>> paused_sessions_{};
  struct DelayedScript {
    std::uint64_t start_cycle;
    InboxItem item;
  };
  std::deque<DelayedScript> delayed_scripts_{};
  // Script sockets: ScriptSockets calls on the cycle thread, connections on this one.
  detail::ScriptSocketPool script_sockets_{io_, config_.allow_non_loopback,
                                           [this](const std::string& line) { log(line); }};

  // Compiler threads (after the I/O members: destroyed, and so stopped, before them).
  detail::ScriptCompiler compiler_;

  // Owner thread.
  runtime::CyclicThread cycle_thread_;
  std::atomic<std::int64_t> longest_cycle_cpu_ns_{0};  // written by the cycle thread only
  std::atomic<int> io_scheduling_error_{0};            // written by the I/O thread only
  std::thread io_thread_{};
  std::int64_t start_ns_{0};
  bool started_{false};
  bool stopped_{false};
};

// ---- SimServer ---------------------------------------------------------------------------------

SimServer::SimServer(ServerConfig config) : impl_{std::make_unique<Impl>(std::move(config))} {}
SimServer::~SimServer() = default;

void SimServer::start() { impl_->start(); }
void SimServer::stop() { impl_->stop(); }
bool SimServer::running() const { return impl_->running_.load(std::memory_order_acquire); }
const ServerConfig& SimServer::config() const { return impl_->config_; }
double SimServer::cycle_period_s() const { return impl_->timing_.cycle_s; }

std::uint16_t SimServer::port(ServerPort which) const {
  return impl_->bound_[static_cast<std::size_t>(which)].load(std::memory_order_acquire);
}

std::string SimServer::endpoint(ServerPort which) const {
  const std::string& host = impl_->config_.host;
  const bool v6 = host.find(':') != std::string::npos;
  return (v6 ? "[" + host + "]" : host) + ":" + std::to_string(port(which));
}

std::uint64_t SimServer::cycles() const { return impl_->cycles_.load(std::memory_order_acquire); }

ServerStats SimServer::stats() const {
  const Impl& i = *impl_;
  ServerStats s{};
  s.cycles = i.cycles_.load(std::memory_order_acquire);
  s.overruns = i.cycle_thread_.overruns();
  s.missed_deadlines = i.cycle_thread_.missed_deadlines();
  s.state_queue_full = i.state_queue_full_.load(std::memory_order_relaxed);
  s.inbox_full = i.inbox_full_.load(std::memory_order_relaxed);
  s.slow_client_drops = i.slow_drops_.load(std::memory_order_relaxed);
  s.slow_client_disconnects = i.slow_disconnects_.load(std::memory_order_relaxed);
  s.fault_dropped_cycles = i.fault_dropped_.load(std::memory_order_relaxed);
  s.fault_delayed_cycles = i.fault_delayed_.load(std::memory_order_relaxed);
  s.fault_disconnects = i.fault_disconnects_.load(std::memory_order_relaxed);
  s.scripts_received = i.scripts_received_.load(std::memory_order_relaxed);
  s.accept_failures = i.accept_failures_.load(std::memory_order_relaxed);
  s.longest_cycle_cpu_s = runtime::ns_to_s(i.longest_cycle_cpu_ns_.load(std::memory_order_relaxed));
  const runtime::CyclicThreadReport cycle = i.cycle_thread_.report();
  s.longest_wake_delay_s = std::max(0.0, cycle.wake_latency.max_s);
  s.cycle_scheduling = cycle.scheduling;
  s.cycle_scheduling_error = cycle.scheduling_error;
  s.io_scheduling_error = i.io_scheduling_error_.load(std::memory_order_relaxed);
  for (std::size_t p = 0; p < kServerPortCount; ++p) {
    s.ports[p].accepted = i.ports_[p].accepted.load(std::memory_order_relaxed);
    s.ports[p].open = i.ports_[p].open.load(std::memory_order_relaxed);
    s.ports[p].bytes_sent = i.ports_[p].bytes_sent.load(std::memory_order_relaxed);
    s.ports[p].bytes_received = i.ports_[p].bytes_received.load(std::memory_order_relaxed);
  }
  return s;
}

ControllerState SimServer::latest_state() const {
  ControllerState out{};
  (void)impl_->latest_box_.read(out);
  return out;
}

std::vector<ReceivedScript> SimServer::received_scripts() const {
  std::lock_guard lock{impl_->scripts_mutex_};
  return {impl_->scripts_.begin(), impl_->scripts_.end()};
}

}  // namespace urteleop::sim
