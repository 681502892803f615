#include "server/cache/model_repository.h"

#include "core/tcp/byte_codec.h"
#include "server/service/model_mapping.h"
#include "server/service/model_repair.h"
#include "server/store/store.h"

namespace qprio::server {

ProjectModelPtr StoreModelRepository::load(std::string_view project) {
  auto state = store_.load_project_state(project);
  if (!state) return nullptr;
  try {
    return std::make_shared<const ProjectModel>(project_model_from(std::move(*state)));
  } catch (const tcp::DecodeError& e) {
    return repair_project_model(store_, project, e.what());
  }
}

}  // namespace qprio::server
