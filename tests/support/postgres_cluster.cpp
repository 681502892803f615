#include "tests/support/postgres_cluster.h"

#include <fcntl.h>
#include <libpq-fe.h>
#include <pwd.h>
#include <signal.h>
#include <stdlib.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <system_error>

#include "tests/support/run_command.h"

namespace qprio::testing {

namespace {

const std::filesystem::path kBin = "/usr/lib/postgresql/15/bin";

bool running_as_root() { return ::geteuid() == 0; }

// PostgreSQL refuses to run as root: the server and its tools run as the `postgres` system user then.
std::string as_owner(const std::string& command) {
  return running_as_root() ? "runuser -u postgres -- /bin/sh -c " + shell_quote(command) : command;
}

void run_shell(const std::string& command, const std::string& what, const std::filesystem::path& log) {
  const int status = std::system((command + " >>" + shell_quote(log.string()) + " 2>&1").c_str());
  if (status != 0) {
    std::ifstream in(log);
    std::stringstream text;
    text << in.rdbuf();
    throw std::runtime_error("PostgreSQL test cluster: " + what + " failed (status " + std::to_string(status) +
                             "):\n" + text.str());
  }
}

// Held across the template's creation, so parallel test processes initdb once and copy it afterwards.
class FileLock {
 public:
  explicit FileLock(const std::filesystem::path& path) : fd_(::open(path.c_str(), O_CREAT | O_RDWR, 0644)) {
    if (fd_ < 0 || ::flock(fd_, LOCK_EX) != 0) throw std::runtime_error("cannot lock " + path.string());
  }
  ~FileLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  FileLock(const FileLock&) = delete;
  FileLock& operator=(const FileLock&) = delete;

 private:
  int fd_;
};

void exec_sql(const std::string& conninfo, const std::string& sql) {
  PGconn* conn = PQconnectdb(conninfo.c_str());
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string message = PQerrorMessage(conn);
    PQfinish(conn);
    throw std::runtime_error("PostgreSQL test cluster: cannot connect: " + message);
  }
  PGresult* result = PQexec(conn, sql.c_str());
  const bool ok = PQresultStatus(result) == PGRES_COMMAND_OK || PQresultStatus(result) == PGRES_TUPLES_OK;
  const std::string message = PQerrorMessage(conn);
  PQclear(result);
  PQfinish(conn);
  if (!ok) throw std::runtime_error("PostgreSQL test cluster: " + sql + ": " + message);
}

}  // namespace

PostgresCluster& PostgresCluster::shared() {
  static PostgresCluster cluster;
  return cluster;
}

PostgresCluster::PostgresCluster() {
  std::string pattern = (std::filesystem::temp_directory_path() / "qprio-pg-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed for " + pattern);
  dir_ = pattern;
  if (running_as_root()) {
    const passwd* owner = ::getpwnam("postgres");
    if (owner == nullptr) throw std::runtime_error("PostgreSQL test cluster: no `postgres` system user (install postgresql)");
    if (::chown(dir_.c_str(), owner->pw_uid, owner->pw_gid) != 0) throw std::runtime_error("cannot chown " + dir_.string());
  }
  const std::filesystem::path log = dir_ / "setup.log";
  const std::filesystem::path data = dir_ / "data";
  const std::filesystem::path template_dir = QPRIO_PG_TEMPLATE_DIR;
  {
    std::filesystem::create_directories(template_dir.parent_path());
    FileLock lock(template_dir.string() + ".lock");
    if (!std::filesystem::exists(template_dir / "PG_VERSION")) {
      run_as_owner((kBin / "initdb").string() + " -D " + shell_quote(data.string()) +
                       " -U postgres -A trust -E UTF8 --locale=C --no-sync --no-instructions",
                   "initdb");
      std::error_code ec;
      std::filesystem::remove_all(template_dir, ec);
      run_shell("cp -a " + shell_quote(data.string()) + " " + shell_quote(template_dir.string()), "saving the template", log);
    } else {
      run_shell("cp -a " + shell_quote(template_dir.string()) + " " + shell_quote(data.string()), "copying the template", log);
    }
  }
  // When this process dies without running destructors (kill -9, a ctest timeout), the watchdog stops
  // the server and removes the directory.
  const std::string cleanup = as_owner((kBin / "pg_ctl").string() + " -D " + shell_quote(data.string()) +
                                       " -m immediate stop") +
                              " >/dev/null 2>&1; rm -rf " + shell_quote(dir_.string());
  const std::string script = "while kill -0 " + std::to_string(::getpid()) + " 2>/dev/null; do sleep 1; done; " + cleanup;
  const pid_t child = ::fork();
  if (child == 0) {
    ::setsid();
    ::execl("/bin/sh", "sh", "-c", script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  watchdog_pid_ = child;
  start();
}

PostgresCluster::~PostgresCluster() {
  try {
    if (running_) run_as_owner((kBin / "pg_ctl").string() + " -D " + shell_quote((dir_ / "data").string()) +
                                   " -m immediate -w stop",
                               "pg_ctl stop");
  } catch (...) {
  }
  if (watchdog_pid_ > 0) {
    ::kill(watchdog_pid_, SIGKILL);
    ::waitpid(watchdog_pid_, nullptr, 0);
  }
  std::error_code ec;
  std::filesystem::remove_all(dir_, ec);
}

void PostgresCluster::run_as_owner(const std::string& command, const std::string& what) const {
  // From the cluster's directory: the postgres user may not be allowed into the test's working directory.
  run_shell("cd " + shell_quote(dir_.string()) + " && " + as_owner(command), what, dir_ / "setup.log");
}

void PostgresCluster::start() {
  std::lock_guard lock(mutex_);
  if (running_) return;
  const std::string options = "-c listen_addresses='' -c unix_socket_directories='" + dir_.string() +
                              "' -c port=" + std::to_string(port_) +
                              " -c fsync=off -c full_page_writes=off -c shared_buffers=32MB -c max_connections=200";
  run_as_owner((kBin / "pg_ctl").string() + " -D " + shell_quote((dir_ / "data").string()) + " -l " +
                   shell_quote((dir_ / "server.log").string()) + " -w -t 60 -o " + shell_quote(options) + " start",
               "pg_ctl start");
  running_ = true;
}

void PostgresCluster::stop() {
  std::lock_guard lock(mutex_);
  if (!running_) return;
  run_as_owner((kBin / "pg_ctl").string() + " -D " + shell_quote((dir_ / "data").string()) + " -m fast -w stop",
               "pg_ctl stop");
  running_ = false;
}

bool PostgresCluster::running() const {
  std::lock_guard lock(mutex_);
  return running_;
}

std::string PostgresCluster::uri(const std::string& database) const {
  return "postgresql://postgres@/" + database + "?host=" + dir_.string() + "&port=" + std::to_string(port_);
}

std::string PostgresCluster::create_database() {
  std::string name;
  {
    std::lock_guard lock(mutex_);
    name = "qprio_test_" + std::to_string(++databases_);
  }
  exec_sql(uri("postgres"), "CREATE DATABASE " + name);
  return uri(name);
}

void PostgresCluster::add_password_role(const std::string& role, const std::string& password,
                                        const std::string& database) {
  exec_sql(uri("postgres"), "CREATE ROLE " + role + " LOGIN PASSWORD '" + password + "'");
  exec_sql(uri("postgres"), "ALTER DATABASE " + database + " OWNER TO " + role);
  exec_sql(uri(database), "ALTER SCHEMA public OWNER TO " + role);
  std::lock_guard lock(mutex_);
  const std::filesystem::path hba = dir_ / "data" / "pg_hba.conf";
  std::string rules;
  {
    std::ifstream in(hba);
    std::stringstream text;
    text << in.rdbuf();
    rules = text.str();
  }
  // The first matching line decides: the role's line goes before the trust lines.
  std::ofstream(hba, std::ios::trunc) << "local all " << role << " scram-sha-256\n" << rules;
  exec_sql(uri("postgres"), "SELECT pg_reload_conf()");
}

std::string PostgresCluster::log() const {
  std::ifstream in(dir_ / "server.log");
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

}  // namespace qprio::testing
