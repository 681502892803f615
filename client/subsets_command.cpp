// `qprio subsets`: the observation report (GET .../subsets) as a small table, or the server's JSON:
// what a share of the expected time, or a confidence target, would have caught over the project's last
// failing cycles, before a team relies on a subset. A report, not a CI step: qpriod unreachable or
// failing is an error (exit 1).
#include <iostream>
#include <string>

#include "client/api_client.h"
#include "client/command.h"
#include "client/subsets_report.h"

namespace qprio::client {

namespace {

struct SubsetsOptions {
  std::string server;
  std::string project;
  std::string token;
  std::string shares;      // empty: the server's default (0.1,0.2,0.3,0.5)
  std::size_t cycles = 0;  // 0: the server's default (50)
  bool json = false;
  double timeout = 5.0;
};

std::string query_number(double value) { return nlohmann::json(value).dump(); }

int run_subsets(const SubsetsOptions& options) {
  if (options.server.empty()) throw UsageError("no server given (--server or QPRIO_SERVER)");
  if (options.project.empty()) throw UsageError("no project given (--project or QPRIO_PROJECT)");
  std::string path = "/api/v1/projects/" + url_encode(options.project) + "/subsets";
  std::string query;
  if (!options.shares.empty()) {
    query += "shares=";
    const std::vector<double> shares = parse_share_list(options.shares).value_or(std::vector<double>{});
    for (std::size_t i = 0; i < shares.size(); ++i) query += (i ? "," : "") + query_number(shares[i]);
  }
  if (options.cycles > 0) query += (query.empty() ? "" : "&") + std::string("cycles=") + std::to_string(options.cycles);
  if (!query.empty()) path += "?" + query;
  try {
    ApiClient api(ServerConfig{options.server, options.token, options.timeout});
    const nlohmann::json answer = api.get(path).body;
    if (options.json)
      std::cout << answer.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) << "\n";
    else
      std::cout << subsets_table(answer);
  } catch (const ApiCallError& e) {
    std::cerr << "qprio: error: " << e.what() << "\n";
    return 1;
  } catch (const std::invalid_argument& e) {
    std::cerr << "qprio: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}

}  // namespace

Command add_subsets_command(CLI::App& parent) {
  auto options = std::make_shared<SubsetsOptions>();
  Command command;
  CLI::App* app = parent.add_subcommand(
      "subsets", "Print what subsets of the expected time would have caught over the project's recent failing cycles");
  app->add_option("--server", options->server, "qpriod URL, e.g. http://qprio.internal:8080")->envname("QPRIO_SERVER");
  app->add_option("--project", options->project, "Project name")->envname("QPRIO_PROJECT");
  app->add_option("--shares", options->shares, "Shares of the expected time, e.g. 0.1,0.2,50% (at most 20)")
      ->check(CLI::Validator(
          [](std::string& text) -> std::string {
            if (parse_share_list(text)) return {};
            return "must be a comma-separated list of at most 20 shares in (0, 1] (0.1 or 10%), not '" + text + "'";
          },
          "SHARES"));
  app->add_option("--cycles", options->cycles, "Look at the project's last N failing cycles (1..1000; default 50)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{1000}));
  app->add_flag("--json", options->json, "Print the server's answer (JSON) instead of the table");
  app->add_option("--timeout", options->timeout, "Seconds to wait for the server")
      ->capture_default_str()
      ->check(CLI::PositiveNumber);
  app->add_option("--token", options->token, "API token")->envname("QPRIO_TOKEN");
  command.app = app;
  command.run = [options] { return run_subsets(*options); };
  return command;
}

}  // namespace qprio::client
