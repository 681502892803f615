#include "server/model_repository.h"

#include "server/model_mapping.h"
#include "server/store/store.h"

namespace qprio::server {

ProjectModelPtr StoreModelRepository::load(std::string_view project) {
  auto state = store_.load_project_state(project);
  if (!state) return nullptr;
  return std::make_shared<const ProjectModel>(project_model_from(std::move(*state)));
}

}  // namespace qprio::server
