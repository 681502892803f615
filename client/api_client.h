// ApiClient: qpriod's HTTP API as the CLI uses it (post a cycle, ask for an order), with the
// timeout and token applied to every request. One instance per thread; not thread-safe.
#pragma once

#include <nlohmann/json.hpp>

#include <memory>
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

namespace httplib {
class Client;
}

namespace qprio::client {

// ApiCallError (the client side; the daemon's refusals are server::ApiError): anything that keeps an answer from being usable: no connection, a timeout, a non-2xx status
// (with the server's error code and message), or a body that is not the expected JSON.
class ApiCallError : public std::runtime_error {
 public:
  ApiCallError(const std::string& message, int status) : std::runtime_error(message), status_(status) {}
  int status() const noexcept { return status_; }  // 0 when no HTTP answer arrived

 private:
  int status_;
};

struct ServerConfig {
  std::string url;    // http[s]://host[:port][/prefix]; "host:port" means http
  std::string token;  // sent as "Authorization: Bearer" when non-empty
  double timeout_seconds = 5.0;  // applies to connecting, sending and each wait for data
};

struct ApiAnswer {
  int status = 0;
  nlohmann::json body;
};

class ApiClient {
 public:
  // Throws std::invalid_argument for a URL it cannot use.
  explicit ApiClient(const ServerConfig& config);
  ~ApiClient();
  ApiClient(const ApiClient&) = delete;
  ApiClient& operator=(const ApiClient&) = delete;

  // POST /api/v1/projects/{project}/cycles
  ApiAnswer post_cycle(const std::string& project, const nlohmann::json& body);
  // POST /api/v1/projects/{project}/prioritize
  // `fields`: further request fields (an object: the subset's "time_budget", "time_share", "confidence",
  // "full_every", "full", "full_reason"). `shards`: also ask for the order dealt out to that many
  // parallel jobs. `changed_files`: the cycle's change (repository-relative paths), when given.
  ApiAnswer prioritize(const std::string& project, const std::vector<std::string>& tests,
                       const std::optional<std::string>& cycle, const nlohmann::json& fields,
                       std::optional<std::size_t> shards = std::nullopt,
                       const std::optional<std::vector<std::string>>& changed_files = std::nullopt);
  // GET /api/v1/projects/{project}/prioritize: every test the project has seen recently; `fields` as
  // above, sent as query parameters of the same names.
  ApiAnswer prioritize_known(const std::string& project, const std::optional<std::string>& cycle,
                             const nlohmann::json& fields, std::optional<std::size_t> shards = std::nullopt);
  // Any GET below the server's prefix, e.g. "/api/v1/projects/p/evaluation".
  ApiAnswer get(const std::string& path);

  const std::string& url() const noexcept { return display_url_; }

 private:
  ApiAnswer send(const std::string& method, const std::string& path, const std::string* body);

  std::unique_ptr<httplib::Client> http_;
  std::string prefix_;
  std::string display_url_;
  double timeout_ = 5.0;
};

// Percent-encodes everything but RFC 3986 unreserved characters (for path segments and queries).
std::string url_encode(const std::string& text);

}  // namespace qprio::client
