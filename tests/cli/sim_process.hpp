#pragma once
// `urteleop sim` in a child process, for the command-line tests that need a controller to talk to.

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace urteleop::testing {

// `urteleop sim` in a child process; its printed endpoints ("realtime 127.0.0.1:PORT") are read
// from its standard output. Stopped with SIGTERM.
class SimProcess {
 public:
  explicit SimProcess(std::vector<std::string> extra = {}) {
    std::vector<std::string> args{"sim", "--dashboard-port", "0", "--primary-port", "0", "--secondary-port",
                                  "0",   "--realtime-port",  "0", "--rtde-port",    "0", "--duration",
                                  "120"};
    args.insert(args.end(), extra.begin(), extra.end());
    std::vector<char*> argv{const_cast<char*>(URTELEOP_BINARY)};
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int out[2];
    if (::pipe(out) != 0) return;
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(out[1], STDOUT_FILENO);
      ::close(out[0]);
      ::close(out[1]);
      ::execv(URTELEOP_BINARY, argv.data());
      ::_exit(127);
    }
    ::close(out[1]);
    FILE* in = ::fdopen(out[0], "r");
    char line[256];
    while (in != nullptr && ports_.size() < 5 && std::fgets(line, sizeof line, in) != nullptr) {
      std::istringstream words(line);
      std::string name, endpoint;
      words >> name >> endpoint;
      const auto colon = endpoint.rfind(':');
      if (colon != std::string::npos) ports_[name] = std::stoi(endpoint.substr(colon + 1));
    }
    if (in != nullptr) std::fclose(in);
  }
  ~SimProcess() {
    if (pid_ > 0) {
      ::kill(pid_, SIGTERM);
      int status = 0;
      ::waitpid(pid_, &status, 0);
    }
  }
  int port(const std::string& name) const {
    const auto it = ports_.find(name);
    return it == ports_.end() ? 0 : it->second;
  }

 private:
  pid_t pid_{-1};
  std::map<std::string, int> ports_;
};

}  // namespace urteleop::testing
