// PostgresCluster: a throwaway PostgreSQL 15 server for the tests of one test process, created with
// initdb in a temporary directory (copied from a template initialised once per build tree), listening
// only on a unix socket in that directory, run as the `postgres` system user when the tests run as
// root, and removed when the process ends (a watchdog process removes it even when the test process
// is killed). Each test gets a fresh database of its own (create_database), so tests are independent.
// Thread-safe: shared() and every method may be called from any thread (one internal mutex).
#pragma once

#include <filesystem>
#include <mutex>
#include <string>

namespace qprio::testing {

class PostgresCluster {
 public:
  // The process's cluster, started on first use. Throws std::runtime_error (with the server's log)
  // when PostgreSQL cannot be initialised or started.
  static PostgresCluster& shared();

  ~PostgresCluster();
  PostgresCluster(const PostgresCluster&) = delete;
  PostgresCluster& operator=(const PostgresCluster&) = delete;

  // CREATE DATABASE with a new name; returns its libpq URI (postgresql://postgres@/NAME?host=DIR&port=N).
  std::string create_database();
  // The URI of an existing database.
  std::string uri(const std::string& database) const;
  // A login role that must authenticate with `password` (scram-sha-256) over the socket, owning
  // `database`; every other role keeps trust authentication.
  void add_password_role(const std::string& role, const std::string& password, const std::string& database);

  // Stops the server (fast shutdown: sessions are cut off, as in an outage) and starts it again on
  // the same data; both wait until done.
  void stop();
  void start();
  bool running() const;

  std::filesystem::path socket_dir() const { return dir_; }
  std::string log() const;

 private:
  PostgresCluster();
  void run_as_owner(const std::string& command, const std::string& what) const;

  mutable std::mutex mutex_;
  std::filesystem::path dir_;  // data/ and the socket inside
  int port_ = 5432;
  int databases_ = 0;
  bool running_ = false;
  int watchdog_pid_ = -1;
};

}  // namespace qprio::testing
