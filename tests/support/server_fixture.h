// Helpers for the in-process server tests: a real Store in a TempDir with the model cache and the
// project service over it, and builders of typed cycle requests. One owner; not shared between tests.
#pragma once

#include <cstddef>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "server/cache/model_cache.h"
#include "server/cache/model_repository.h"
#include "server/http/api_error.h"
#include "server/service/project_service.h"
#include "server/service/requests.h"
#include "server/service/service_error.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/temp_dir.h"

namespace qprio::testing {

// Everything the daemon builds in main(), minus the HTTP server.
struct ServerStack {
  TempDir dir;
  std::unique_ptr<store::Store> store;
  std::unique_ptr<server::StoreModelRepository> repository;
  std::unique_ptr<server::ModelCache> cache;
  std::unique_ptr<server::ProjectService> service;

  ServerStack() {
    store::StoreOptions options;
    options.synchronous = store::Synchronous::off;  // durability is the store tests' business
    store = std::make_unique<store::SqliteStore>(dir.file("qprio.db"), options);
    repository = std::make_unique<server::StoreModelRepository>(*store);
    cache = std::make_unique<server::ModelCache>(*repository);
    service = std::make_unique<server::ProjectService>(*store, *cache);
  }
};

inline tcp::TestResult result(std::string test, tcp::Verdict verdict, double duration = 1.0) {
  tcp::TestResult r;
  r.test = std::move(test);
  r.verdict = verdict;
  r.duration = duration;
  return r;
}

// A cycle request of these results (the service hashes its content when it ingests it).
inline server::CycleRequest cycle_request(std::string cycle, std::vector<tcp::TestResult> results) {
  server::CycleRequest request;
  request.cycle = std::move(cycle);
  request.results = std::move(results);
  return request;
}

// Tests t0..t{n-1}, equal durations; the names in `failing` fail, the others pass.
inline server::CycleRequest uniform_cycle(const std::string& cycle, std::size_t n,
                                          const std::vector<std::string>& failing) {
  std::vector<tcp::TestResult> results;
  for (std::size_t i = 0; i < n; ++i) {
    std::string name = "t";
    name.append(std::to_string(i));
    bool fails = false;
    for (const auto& f : failing) fails = fails || f == name;
    results.push_back(result(name, fails ? tcp::Verdict::failed : tcp::Verdict::passed, 1.0));
  }
  return cycle_request(cycle, std::move(results));
}

inline std::string cycle_name(std::size_t i) {
  std::string name = "c";
  name.append(std::to_string(i));
  return name;
}

// Runs `fn`, expects an ApiError and returns it (a default 0/"" one, with a test failure, when nothing
// was thrown).
template <typename Fn>
server::ApiError api_error_of(Fn&& fn) {
  try {
    fn();
  } catch (const server::ApiError& e) {
    return e;
  }
  ADD_FAILURE() << "expected an ApiError";
  return server::ApiError(0, "", "");
}

// The same for the service's refusals: runs `fn`, expects a ServiceError and returns it as the HTTP
// layer answers it (status, code, message).
template <typename Fn>
server::ApiError service_error_of(Fn&& fn) {
  try {
    fn();
  } catch (const server::ServiceError& e) {
    return server::api_error_of(e);
  }
  ADD_FAILURE() << "expected a ServiceError";
  return server::ApiError(0, "", "");
}

}  // namespace qprio::testing
