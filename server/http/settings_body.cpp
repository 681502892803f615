// PUT .../settings: the body read into a SettingsRequest (server/http/api_requests.h).
#include <algorithm>
#include <vector>

#include "server/http/api_error.h"
#include "server/http/api_requests.h"
#include "server/http/json_fields.h"

namespace qprio::server {

SettingsRequest parse_settings_body(std::string_view body) {
  JsonReader in(body);
  ondemand::object root = in.root();
  SettingsRequest request;
  bool given = false;
  Refusal refused;
  std::vector<std::string> unknown;
  in.members(root, [&](std::string_view key, ondemand::value& value) {
    if (key == "full_every") {
      given = true;
      refused = read_integer(in, value, "full_every", 2, 0, kMaxFullEvery, request.full_every);
    } else {
      unknown.emplace_back(key);
      in.skip(value, 2);
    }
  });
  in.finish();
  if (!unknown.empty()) {
    // Named as a JSON object holds them: in byte order, each once.
    std::sort(unknown.begin(), unknown.end());
    unknown.erase(std::unique(unknown.begin(), unknown.end()), unknown.end());
    std::string names;
    for (const auto& name : unknown) names.append(names.empty() ? "" : ", ").append(name);
    throw bad_request("unknown settings: " + names + " (known: full_every)");
  }
  if (!given) throw bad_request("full_every is required");
  if (refused) throw bad_request(*refused);
  return request;
}

}  // namespace qprio::server
