#include "server/runtime/daemon.h"

namespace qprio::server {

Daemon::Daemon(const Config& config)
    : store_(store::open_store(config.db_path)),
      repository_(*store_),
      cache_(repository_, config.cache_mib * 1024u * 1024u),
      service_(*store_, cache_),
      routes_(service_, metrics_),
      app_(config, routes_, metrics_) {
  service_.set_default_full_every(config.full_every);
  if (config.retain_cycles > 0) {
    RetentionOptions options;
    options.retain_cycles = config.retain_cycles;
    pruner_ = std::make_unique<RetentionPruner>(*store_, metrics_, options);
    service_.set_commit_listener([pruner = pruner_.get()](const std::string& project) { pruner->notify(project); });
    service_.set_delete_listener([pruner = pruner_.get()](const std::string& project) { pruner->forget(project); });
  }
}

}  // namespace qprio::server
