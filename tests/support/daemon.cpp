#include "tests/support/daemon.h"

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "tests/support/paths.h"
#include "tests/support/postgres_cluster.h"

extern char** environ;

namespace qprio::testing {

namespace {

using namespace std::chrono_literals;

std::filesystem::path make_temp_dir() {
  std::string pattern = (std::filesystem::temp_directory_path() / "qpriod-test-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
  return pattern;
}

std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// The child's environment: ours without QPRIO_* (so the developer's shell cannot leak a token or a
// database into a test), plus the overrides.
std::vector<std::string> child_environment(const std::vector<std::pair<std::string, std::string>>& overrides) {
  std::vector<std::string> env;
  for (char** e = environ; *e != nullptr; ++e) {
    if (std::strncmp(*e, "QPRIO_", 6) != 0) env.emplace_back(*e);
  }
  for (const auto& [key, value] : overrides) env.push_back(key + "=" + value);
  return env;
}

// Everything the child needs is prepared before fork: between fork and exec only async-signal-safe calls.
pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& env,
            const std::filesystem::path& output) {
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<char*> envp;
  for (const auto& e : env) envp.push_back(const_cast<char*>(e.c_str()));
  envp.push_back(nullptr);
  const std::string output_path = output.string();
  const pid_t parent = getpid();

  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // A crashed or killed test must never leave a qpriod behind: the kernel kills the child with its parent.
    // The parent may already have died between fork and prctl; then nobody would signal us, so check.
    if (prctl(PR_SET_PDEATHSIG, SIGKILL) != 0 || getppid() != parent) _exit(127);
    const int out = open(output_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    const int in = open("/dev/null", O_RDONLY | O_CLOEXEC);
    if (out < 0 || in < 0 || dup2(out, 1) < 0 || dup2(out, 2) < 0 || dup2(in, 0) < 0) _exit(127);
    // The test process ignores SIGPIPE and a test thread may block SIGTERM; the daemon gets the defaults.
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(SIGPIPE, &dfl, nullptr);
    sigset_t empty;
    sigemptyset(&empty);
    sigprocmask(SIG_SETMASK, &empty, nullptr);
    execve(argv[0], argv.data(), envp.data());
    _exit(127);
  }
  return pid;
}

int decode_status(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

}  // namespace

Daemon::Daemon(DaemonOptions options) : options_(std::move(options)) {
  if (options_.backend == DaemonBackend::postgres && !options_.db) {
    options_.db = PostgresCluster::shared().create_database();
  }
  if (options_.dir) {
    dir_ = *options_.dir;
    std::filesystem::create_directories(dir_);
  } else {
    dir_ = make_temp_dir();
    owns_dir_ = true;
  }
  try {
    start(0);
  } catch (...) {
    if (owns_dir_) {
      std::error_code ec;
      std::filesystem::remove_all(dir_, ec);
    }
    throw;
  }
}

Daemon::~Daemon() {
  if (pid_ > 0) stop();
  if (owns_dir_) {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
}

void Daemon::start(int port) {
  ++launches_;
  const auto port_file = dir_ / "port";
  std::error_code ec;
  std::filesystem::remove(port_file, ec);
  std::vector<std::string> args = {qpriod_binary().string(),
                                   "--listen",
                                   "127.0.0.1:" + std::to_string(port),
                                   "--db",
                                   db(),
                                   "--port-file",
                                   port_file.string(),
                                   "--threads",
                                   "8"};
  args.insert(args.end(), options_.extra_args.begin(), options_.extra_args.end());
  pid_ = spawn(args, child_environment(options_.env), dir_ / "qpriod.log");

  const auto deadline = std::chrono::steady_clock::now() + options_.start_timeout;
  port_ = 0;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      throw std::runtime_error("qpriod exited with status " + std::to_string(decode_status(status)) +
                               " during start-up:\n" + log());
    }
    if (port_ == 0 && std::filesystem::exists(port_file)) {
      port_ = std::atoi(read_file(port_file).c_str());
    }
    if (port_ > 0) {
      httplib::Client probe("127.0.0.1", port_);
      probe.set_connection_timeout(1s);
      probe.set_read_timeout(2s);
      if (auto res = probe.Get("/healthz"); res && res->status == 200) return;
    }
    std::this_thread::sleep_for(20ms);
  }
  kill9();
  throw std::runtime_error("qpriod did not become healthy in time:\n" + log());
}

httplib::Client Daemon::client(const std::string& token) const {
  httplib::Client c("127.0.0.1", port_);
  c.set_connection_timeout(5s);
  // Headers and body go out in separate writes: without this, Nagle waits for the delayed ACK.
  c.set_tcp_nodelay(true);
  c.set_read_timeout(30s);
  c.set_write_timeout(30s);
  if (!token.empty()) c.set_bearer_token_auth(token.c_str());
  return c;
}

std::string Daemon::log() const { return read_file(dir_ / "qpriod.log"); }

bool Daemon::running() {
  if (pid_ <= 0) return false;
  int status = 0;
  if (waitpid(pid_, &status, WNOHANG) == pid_) {
    pid_ = -1;
    return false;
  }
  return true;
}

int Daemon::wait_exit(std::chrono::milliseconds timeout) {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    const pid_t r = waitpid(pid_, &status, WNOHANG);
    if (r == pid_) {
      pid_ = -1;
      return decode_status(status);
    }
    std::this_thread::sleep_for(10ms);
  }
  return -1;
}

int Daemon::stop(std::chrono::milliseconds timeout) {
  if (pid_ <= 0) return -1;
  ::kill(pid_, SIGTERM);
  const int code = wait_exit(timeout);
  if (code != -1) return code;
  kill9();
  return -1;
}

void Daemon::kill9() {
  if (pid_ <= 0) return;
  ::kill(pid_, SIGKILL);
  int status = 0;
  waitpid(pid_, &status, 0);
  pid_ = -1;
}

void Daemon::restart() {
  if (pid_ > 0) stop();
  try {
    start(port_);
  } catch (const std::runtime_error&) {
    // The old port was taken in the meantime: any free one will do.
    start(0);
  }
}

ProcessResult run_qpriod(const std::vector<std::string>& args,
                         const std::vector<std::pair<std::string, std::string>>& env,
                         std::chrono::milliseconds timeout) {
  const auto dir = make_temp_dir();
  const auto output = dir / "out.txt";
  std::vector<std::string> argv = {qpriod_binary().string()};
  argv.insert(argv.end(), args.begin(), args.end());
  ProcessResult result;
  const pid_t pid = spawn(argv, child_environment(env), output);
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  while (true) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      result.exit_code = decode_status(status);
      break;
    }
    if (std::chrono::steady_clock::now() >= deadline) {
      ::kill(pid, SIGKILL);
      waitpid(pid, &status, 0);
      result.exit_code = -1;
      break;
    }
    std::this_thread::sleep_for(10ms);
  }
  result.output = read_file(output);
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  return result;
}

double metric_value(httplib::Client& cli, const std::string& name) {
  auto res = cli.Get("/metrics");
  if (!res) {
    ADD_FAILURE() << "GET /metrics: no answer";
    return -1;
  }
  if (res->status != 200) {
    ADD_FAILURE() << "GET /metrics: " << res->status << " " << res->body;
    return -1;
  }
  const std::string& text = res->body;
  const std::string prefix = name + " ";
  for (std::size_t at = 0; (at = text.find(prefix, at)) != std::string::npos; at += prefix.size()) {
    if (at == 0 || text[at - 1] == '\n') return std::stod(text.substr(at + prefix.size()));
  }
  ADD_FAILURE() << "no metric " << name << " in\n" << text;
  return -1;
}

}  // namespace qprio::testing
