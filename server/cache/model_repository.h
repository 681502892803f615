// ModelRepository: where the model cache loads a project's committed model from. The cache knows
// this interface only, never the store or the service; StoreModelRepository is the one over qpriod's
// store. Implementations must be thread-safe: loads of different projects run concurrently.
#pragma once

#include <string_view>

#include "server/service/project_model.h"

namespace qprio::store {
class Store;
}

namespace qprio::server {

class ModelRepository {
 public:
  virtual ~ModelRepository() = default;
  // The committed model of `project`; nullptr when the project does not exist.
  // Throws store::StoreError (busy, corrupt, ...); an implementation may throw tcp::DecodeError for
  // an unreadable blob (StoreModelRepository repairs it instead).
  virtual ProjectModelPtr load(std::string_view project) = 0;
};

// Reads the committed model and the per-test histories from the store and rebuilds the prioritizer.
// A blob that cannot be decoded is repaired (server/service/model_repair.h): the model and histories are
// rebuilt from the stored results and written back, with a warning in the log.
class StoreModelRepository final : public ModelRepository {
 public:
  explicit StoreModelRepository(store::Store& store) : store_(store) {}
  ProjectModelPtr load(std::string_view project) override;

 private:
  store::Store& store_;
};

}  // namespace qprio::server
