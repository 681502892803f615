#include "client/subprocess.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

extern char** environ;

namespace qprio::client {

namespace {

constexpr std::size_t kMaxStderrBytes = 64u << 10;

class Fd {
 public:
  Fd() = default;
  explicit Fd(int fd) noexcept : fd_(fd) {}
  ~Fd() { reset(); }
  Fd(Fd&& other) noexcept : fd_(std::exchange(other.fd_, -1)) {}
  Fd& operator=(Fd&& other) noexcept {
    if (this != &other) {
      reset();
      fd_ = std::exchange(other.fd_, -1);
    }
    return *this;
  }
  int get() const noexcept { return fd_; }
  void reset() noexcept {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_ = -1;
};

// Both ends close-on-exec: the child gets only what the file actions dup2 onto 1 and 2, so a
// grandchild git starts cannot hold our pipe open past its own exit.
std::pair<Fd, Fd> make_pipe() {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("pipe: ") + std::strerror(errno));
  return {Fd(fds[0]), Fd(fds[1])};
}

class FileActions {
 public:
  FileActions() {
    if (::posix_spawn_file_actions_init(&actions_) != 0) throw std::runtime_error("posix_spawn_file_actions_init failed");
  }
  ~FileActions() { ::posix_spawn_file_actions_destroy(&actions_); }
  FileActions(const FileActions&) = delete;
  FileActions& operator=(const FileActions&) = delete;
  posix_spawn_file_actions_t* get() noexcept { return &actions_; }

 private:
  posix_spawn_file_actions_t actions_;
};

// A started child that is killed and reaped on every way out, so no early return leaves a zombie
// or a git still running behind the CI job.
class Child {
 public:
  explicit Child(pid_t pid) noexcept : pid_(pid) {}
  ~Child() {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      wait();
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  void kill() noexcept {
    if (pid_ > 0) ::kill(pid_, SIGKILL);
  }
  // Blocks until it exits; the exit code, or -1 for a death by signal.
  int wait() noexcept {
    int status = 0;
    pid_t got;
    do {
      got = ::waitpid(pid_, &status, 0);
    } while (got < 0 && errno == EINTR);
    pid_ = -1;
    if (got < 0) return -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }
  // The exit code once it has exited by `deadline`; nullopt (still running) after it. A program that
  // closed its output but keeps running must not hold the caller past the deadline.
  std::optional<int> wait_until(std::chrono::steady_clock::time_point deadline) noexcept {
    while (true) {
      int status = 0;
      const pid_t got = ::waitpid(pid_, &status, WNOHANG);
      if (got == pid_) {
        pid_ = -1;
        return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
      }
      if (got < 0 && errno != EINTR) {
        pid_ = -1;
        return -1;
      }
      if (std::chrono::steady_clock::now() >= deadline) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }

 private:
  pid_t pid_;
};

SubprocessResult run_or_throw(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                              const SubprocessLimits& limits) {
  SubprocessResult result;
  if (argv.empty()) {
    result.spawn_error = "no program given";
    return result;
  }
  auto [out_read, out_write] = make_pipe();
  auto [err_read, err_write] = make_pipe();
  FileActions actions;
  ::posix_spawn_file_actions_addopen(actions.get(), STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  ::posix_spawn_file_actions_adddup2(actions.get(), out_write.get(), STDOUT_FILENO);
  ::posix_spawn_file_actions_adddup2(actions.get(), err_write.get(), STDERR_FILENO);
  if (!cwd.empty()) ::posix_spawn_file_actions_addchdir_np(actions.get(), cwd.c_str());
  std::vector<char*> args;
  args.reserve(argv.size() + 1);
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  // glibc reports a failed exec (ENOENT for a missing program, a missing cwd) as posix_spawnp's result.
  const int rc = ::posix_spawnp(&pid, args[0], actions.get(), nullptr, args.data(), environ);
  if (rc != 0) {
    result.spawn_error = argv[0] + ": " + std::strerror(rc);
    return result;
  }
  Child child(pid);
  out_write.reset();
  err_write.reset();

  const auto deadline = std::chrono::steady_clock::now() + limits.timeout;
  bool out_open = true, err_open = true;
  char buffer[65536];
  while (out_open || err_open) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      result.timed_out = true;
      break;
    }
    pollfd fds[2];
    nfds_t n = 0;
    if (out_open) fds[n++] = {out_read.get(), POLLIN, 0};
    if (err_open) fds[n++] = {err_read.get(), POLLIN, 0};
    const int ready = ::poll(fds, n, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0) {
      if (errno == EINTR) continue;
      result.spawn_error = std::string("poll: ") + std::strerror(errno);
      break;
    }
    for (nfds_t i = 0; i < n; ++i) {
      if (fds[i].revents == 0) continue;
      const bool is_out = fds[i].fd == out_read.get();
      const ssize_t got = ::read(fds[i].fd, buffer, sizeof buffer);
      if (got < 0 && errno == EINTR) continue;
      if (got <= 0) {
        (is_out ? out_open : err_open) = false;
        continue;
      }
      if (is_out) {
        result.out.append(buffer, static_cast<std::size_t>(got));
        if (result.out.size() > limits.max_stdout_bytes) {
          result.out.resize(limits.max_stdout_bytes);
          result.output_truncated = true;
          out_open = err_open = false;
        }
      } else if (result.err.size() < kMaxStderrBytes) {
        result.err.append(buffer, std::min(static_cast<std::size_t>(got), kMaxStderrBytes - result.err.size()));
      }
    }
  }
  if (!result.timed_out && !result.output_truncated && result.spawn_error.empty()) {
    if (const std::optional<int> code = child.wait_until(deadline)) {
      result.exit_code = *code;
      return result;
    }
    result.timed_out = true;
  }
  child.kill();
  result.exit_code = child.wait();
  return result;
}

}  // namespace

SubprocessResult run_subprocess(const std::vector<std::string>& argv, const std::filesystem::path& cwd,
                                const SubprocessLimits& limits) {
  // Out of descriptors or memory: a result like any other failure, so a caller's "one warning, carry
  // on" rule holds there too (the child, if started, is killed and reaped on the way out).
  try {
    return run_or_throw(argv, cwd, limits);
  } catch (const std::exception& e) {
    SubprocessResult result;
    result.spawn_error = argv.empty() ? std::string(e.what()) : argv[0] + ": " + e.what();
    return result;
  }
}

}  // namespace qprio::client
