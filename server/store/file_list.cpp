#include "server/store/file_list.h"

#include <nlohmann/json.hpp>

#include "server/store/store_error.h"

namespace qprio::store {

std::optional<std::string> file_list_column(std::span<const std::string> files, std::string_view what) {
  if (files.empty()) return std::nullopt;
  try {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& file : files) array.push_back(file);
    return array.dump();
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::invalid_argument, std::string(what) + " cannot be stored: " + e.what());
  }
}

std::vector<std::string> file_list_from_column(std::optional<std::string_view> text, std::string_view what) {
  std::vector<std::string> files;
  if (!text) return files;
  try {
    const auto array = nlohmann::json::parse(text->begin(), text->end());
    if (!array.is_array()) throw StoreError(StoreErrorKind::corrupt, std::string(what) + " is not a JSON array");
    files.reserve(array.size());
    for (const auto& file : array) files.push_back(file.get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt, std::string(what) + " is not a JSON array of file names: " + e.what());
  }
  return files;
}

std::string served_order_column(std::span<const std::string> order, std::string_view client_id) {
  try {
    nlohmann::json array = nlohmann::json::array();
    for (const auto& name : order) array.push_back(name);
    return array.dump();
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::invalid_argument,
                     "served order for cycle '" + std::string(client_id) + "' cannot be stored: " + e.what());
  }
}

std::vector<std::string> served_order_from_column(std::string_view text, std::string_view project,
                                                  std::string_view client_id) {
  std::vector<std::string> order;
  try {
    const auto array = nlohmann::json::parse(text.begin(), text.end());
    order.reserve(array.size());
    for (const auto& name : array) order.push_back(name.get<std::string>());
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt, "served order of cycle '" + std::string(client_id) + "' of project '" +
                                                  std::string(project) + "' is not a JSON array of names: " + e.what());
  }
  return order;
}

std::optional<std::string> id_list_column(std::span<const std::uint32_t> ids, bool with_changes) {
  if (!with_changes) return std::nullopt;
  return nlohmann::json(std::vector<std::uint32_t>(ids.begin(), ids.end())).dump();
}

std::vector<std::uint32_t> id_list_from_column(std::optional<std::string_view> text, std::string_view what) {
  std::vector<std::uint32_t> ids;
  if (!text) return ids;
  try {
    const auto array = nlohmann::json::parse(text->begin(), text->end());
    if (!array.is_array()) throw StoreError(StoreErrorKind::corrupt, std::string(what) + " is not a JSON array");
    ids.reserve(array.size());
    for (const auto& id : array) ids.push_back(id.get<std::uint32_t>());
  } catch (const nlohmann::json::exception& e) {
    throw StoreError(StoreErrorKind::corrupt, std::string(what) + " is not a JSON array of test ids: " + e.what());
  }
  return ids;
}

}  // namespace qprio::store
