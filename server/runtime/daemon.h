// Daemon: qpriod's parts wired together, each owned once and built in the order they depend on one
// another — store, model repository, model cache, project service, HTTP routes, HTTP app — and torn
// down in reverse, so the database closes only after the last request has been answered. With
// --retain-cycles N > 0 a RetentionPruner runs beside them (stopped before the store closes).
// bind() and serve() are called from one thread; stop() from any thread (see HttpApp).
#pragma once

#include "server/http/api_routes.h"
#include "server/runtime/config.h"
#include "server/http/http_app.h"
#include "server/runtime/metrics.h"
#include "server/cache/model_cache.h"
#include "server/cache/model_repository.h"
#include "server/service/project_service.h"
#include "server/runtime/retention_pruner.h"
#include "server/store/store.h"

#include <memory>

namespace qprio::server {

class Daemon {
 public:
  // Opens (and migrates) the database --db names. Throws store::StoreError when it cannot be opened or
  // is newer than this binary. `config` must outlive the daemon.
  explicit Daemon(const Config& config);
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;

  int bind() { return app_.bind(); }
  void serve() { app_.serve(); }
  void stop() { app_.stop(); }
  bool serving() const { return app_.serving(); }

  ProjectService& service() noexcept { return service_; }

 private:
  Metrics metrics_;
  std::unique_ptr<store::Store> store_;  // SQLite or PostgreSQL, by --db (store::open_store)
  StoreModelRepository repository_;
  ModelCache cache_;
  ProjectService service_;
  std::unique_ptr<RetentionPruner> pruner_;  // null with --retain-cycles 0
  ApiRoutes routes_;
  HttpApp app_;
};

}  // namespace qprio::server
