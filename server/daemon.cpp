#include "server/daemon.h"

namespace qprio::server {

Daemon::Daemon(const Config& config)
    : store_(config.db_path),
      repository_(store_),
      cache_(repository_, config.cache_mib * 1024u * 1024u),
      service_(store_, cache_),
      routes_(service_, metrics_),
      app_(config, routes_, metrics_) {}

}  // namespace qprio::server
