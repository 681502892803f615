#include "client/api_client.h"

#include <httplib.h>

#include <chrono>
#include <cmath>
#include <cstdio>

namespace qprio::client {

namespace {

std::string format_seconds_text(double seconds) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", seconds);
  return buffer;
}

std::string project_path(const std::string& project, const char* tail) {
  return "/api/v1/projects/" + url_encode(project) + tail;
}

std::string describe_error_body(const nlohmann::json& body, const std::string& raw) {
  if (body.is_object() && body.contains("error") && body["error"].is_object()) {
    const nlohmann::json& error = body["error"];
    std::string text = error.value("code", std::string("error"));
    if (error.contains("message") && error["message"].is_string()) text += ": " + error["message"].get<std::string>();
    return text;
  }
  std::string snippet = raw.substr(0, 200);
  for (char& c : snippet)
    if (c == '\n' || c == '\r') c = ' ';
  return snippet.empty() ? "empty body" : snippet;
}

std::string describe_transport_error(httplib::Error error, double timeout) {
  switch (error) {
    case httplib::Error::Connection: return "could not connect";
    case httplib::Error::ConnectionTimeout: return "no connection within " + format_seconds_text(timeout) + " s";
    case httplib::Error::Read: return "no complete answer within " + format_seconds_text(timeout) + " s (or the connection dropped)";
    case httplib::Error::Write: return "sending the request failed";
    case httplib::Error::SSLConnection: return "TLS handshake failed";
    case httplib::Error::SSLServerVerification: return "the server's TLS certificate did not verify";
    default: return httplib::to_string(error);
  }
}

}  // namespace

std::string url_encode(const std::string& text) {
  static constexpr char hex[] = "0123456789ABCDEF";
  std::string out;
  for (const unsigned char c : text) {
    if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '-' || c == '.' ||
        c == '_' || c == '~') {
      out += static_cast<char>(c);
    } else {
      out += '%';
      out += hex[c >> 4];
      out += hex[c & 15];
    }
  }
  return out;
}

ApiClient::ApiClient(const ServerConfig& config) {
  std::string url = config.url;
  if (url.empty()) throw std::invalid_argument("no server URL (use --server or QPRIO_SERVER)");
  if (url.find("://") == std::string::npos) url = "http://" + url;
  const std::size_t authority = url.find("://") + 3;
  const std::size_t slash = url.find('/', authority);
  std::string origin = url.substr(0, slash);
  if (slash != std::string::npos) {
    prefix_ = url.substr(slash);
    while (!prefix_.empty() && prefix_.back() == '/') prefix_.pop_back();
  }
  const std::string scheme = origin.substr(0, authority - 3);
  if (scheme != "http" && scheme != "https")
    throw std::invalid_argument("server URL must start with http:// or https://: " + config.url);
  if (origin.size() <= authority) throw std::invalid_argument("server URL has no host: " + config.url);
  http_ = std::make_unique<httplib::Client>(origin);
  if (!http_->is_valid()) throw std::invalid_argument("cannot use server URL: " + config.url);
  const double timeout = config.timeout_seconds > 0 && std::isfinite(config.timeout_seconds) ? config.timeout_seconds : 5.0;
  const auto duration = std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::duration<double>(timeout));
  http_->set_connection_timeout(duration);
  http_->set_read_timeout(duration);
  http_->set_write_timeout(duration);
  if (!config.token.empty()) http_->set_bearer_token_auth(config.token);
  timeout_ = timeout;
  display_url_ = origin + prefix_;
}

ApiClient::~ApiClient() = default;

ApiAnswer ApiClient::send(const std::string& method, const std::string& path, const std::string* body) {
  const std::string target = prefix_ + path;
  httplib::Result result = method == "POST" ? http_->Post(target, *body, "application/json") : http_->Get(target);
  if (!result) {
    throw ApiCallError("qprio server " + display_url_ + " did not answer " + method + " " + path + ": " +
                       describe_transport_error(result.error(), timeout_),
                   0);
  }
  ApiAnswer answer;
  answer.status = result->status;
  nlohmann::json parsed = nlohmann::json::parse(result->body, nullptr, false);
  if (answer.status < 200 || answer.status >= 300) {
    throw ApiCallError("qprio server " + display_url_ + " answered " + std::to_string(answer.status) + " to " + method +
                       " " + path + ": " + describe_error_body(parsed, result->body),
                   answer.status);
  }
  if (parsed.is_discarded())
    throw ApiCallError("qprio server " + display_url_ + " sent a body that is not JSON for " + method + " " + path,
                   answer.status);
  answer.body = std::move(parsed);
  return answer;
}

ApiAnswer ApiClient::post_cycle(const std::string& project, const nlohmann::json& body) {
  // Invalid UTF-8 in a report becomes U+FFFD rather than an exception: the id stays stable.
  const std::string text = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return send("POST", project_path(project, "/cycles"), &text);
}

ApiAnswer ApiClient::prioritize(const std::string& project, const std::vector<std::string>& tests,
                                const std::optional<std::string>& cycle, const nlohmann::json& fields,
                                std::optional<std::size_t> shards,
                                const std::optional<std::vector<std::string>>& changed_files) {
  nlohmann::json body = {{"tests", tests}};
  if (cycle) body["cycle"] = *cycle;
  if (fields.is_object()) body.update(fields);
  if (shards) body["shards"] = *shards;
  if (changed_files) body["changed_files"] = *changed_files;
  // Invalid UTF-8 in a report becomes U+FFFD rather than an exception: the id stays stable.
  const std::string text = body.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
  return send("POST", project_path(project, "/prioritize"), &text);
}

ApiAnswer ApiClient::prioritize_known(const std::string& project, const std::optional<std::string>& cycle,
                                      const nlohmann::json& fields, std::optional<std::size_t> shards) {
  std::string path = project_path(project, "/prioritize") + "?format=json";
  if (cycle) path += "&cycle=" + url_encode(*cycle);
  if (fields.is_object())
    for (const auto& [key, value] : fields.items()) {
      path += '&';
      path += url_encode(key);
      path += '=';
      // Numbers and booleans as JSON writes them (shortest round-trip digits).
      path += url_encode(value.is_string() ? value.get<std::string>() : value.dump());
    }
  if (shards) path += "&shards=" + std::to_string(*shards);
  return send("GET", path, nullptr);
}

ApiAnswer ApiClient::get(const std::string& path) { return send("GET", path, nullptr); }

}  // namespace qprio::client
