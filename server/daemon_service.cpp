#include "server/daemon_service.h"

#include <chrono>
#include <cmath>
#include <unordered_map>

#include "core/taxi/taxi_benchmark.h"
#include "core/tcp/metrics.h"
#include "server/api_error.h"
#include "server/api_requests.h"
#include "server/json_input.h"
#include "server/logging.h"
#include "server/model_cache.h"
#include "server/store/store.h"
#include "server/validation.h"

namespace qprio::server {

namespace {

using nlohmann::json;
constexpr const char* kJson = "application/json";
// GET prioritize ranks the tests seen in this many newest cycles: tests removed from a suite drop out
// after a while, tests skipped now and then stay in.
constexpr std::uint64_t kRecentCycles = 10;

json optional_number(const std::optional<double>& v) { return v ? json(*v) : json(nullptr); }

json to_json(const store::Evaluation& e) {
  return {{"apfd", optional_number(e.apfd)},
          {"apfdc", optional_number(e.apfdc)},
          {"nrpa", optional_number(e.nrpa)},
          {"source", std::string(store::to_string(e.source))}};
}

json cycle_answer(const store::StoredCycle& c) {
  json answer = {{"project", c.project},
                 {"cycle", c.cycle_id},
                 {"tests", c.tests},
                 {"failures", c.failures},
                 {"model_version", c.model_version}};
  answer["evaluation"] = c.evaluation ? to_json(*c.evaluation) : json(nullptr);
  return answer;
}

json counts_json(const store::ProjectCounts& c) {
  return {{"project", c.project},
          {"cycles", c.cycles},
          {"tests", c.tests},
          {"failures", c.failures},
          {"model_version", c.model_version},
          {"last_cycle", c.last_cycle ? json(*c.last_cycle) : json(nullptr)}};
}

json hyperparameters_json(const tcp::AgentConfig& c) {
  return {{"alpha", c.alpha},
          {"gamma", c.gamma},
          {"epsilon", c.epsilon},
          {"tie_reward", c.tie_reward},
          {"step_rule", static_cast<int>(c.step_rule)},
          {"alpha_floor", c.alpha_floor},
          {"update_both_actions", c.update_both_actions},
          {"split_tables", c.split_tables},
          {"ranking", static_cast<int>(c.ranking)},
          {"episodes", c.episodes},
          {"max_pairs", c.max_pairs},
          {"partners_per_failure", c.partners_per_failure},
          {"preference_sum_cap", c.preference_sum_cap},
          {"seed", c.seed}};
}

void send_json(httplib::Response& res, int status, const json& body) {
  res.status = status;
  res.set_content(body.dump(-1, ' ', false, json::error_handler_t::replace), kJson);
}

// What the store's failures mean to a client.
[[noreturn]] void rethrow_store_error(const store::StoreError& e, std::string_view project) {
  log_event(spdlog::level::err, "store error",
            {{"project", project}, {"kind", std::string(store::to_string(e.kind()))}, {"error", e.what()}});
  if (e.kind() == store::StoreErrorKind::busy) {
    throw ApiError(503, std::string(error_code::not_ready), "the database is busy; retry");
  }
  throw ApiError(500, std::string(error_code::internal_error), "database error; see the daemon log");
}

// Per-name verdict of a cycle after merging retries: error only when a run errored and none failed.
class DaemonService final : public Service {
 public:
  DaemonService(const Config& config, Metrics& metrics)
      : store_(config.db_path), metrics_(metrics), cache_([this](std::string_view p) { return load(p); }) {}

  void handle(const RouteMatch& route, const httplib::Request& req, httplib::Response& res,
              std::string_view body) override {
    if (route.id != RouteId::projects && route.id != RouteId::taxi) require_project_name(route.project);
    try {
      switch (route.id) {
        case RouteId::cycles: return post_cycle(route.project, body, res);
        case RouteId::cycle: return get_cycle(route.project, route.cycle, res);
        case RouteId::prioritize:
          return req.method == "POST" ? post_prioritize(route.project, body, res)
                                      : get_prioritize(route.project, req, res);
        case RouteId::projects: return list_projects(res);
        case RouteId::project:
          return req.method == "DELETE" ? delete_project(route.project, res) : project_summary(route.project, res);
        case RouteId::evaluation: return evaluation(route.project, req, res);
        case RouteId::taxi: return taxi(req, body, res);
        default: throw ApiError(404, std::string(error_code::not_found), "no such route");
      }
    } catch (const store::StoreError& e) {
      rethrow_store_error(e, route.project);
    }
  }

  bool ready() override {
    try {
      store_.ping();
      return true;
    } catch (const std::exception& e) {
      log_event(spdlog::level::warn, "readiness check failed", {{"error", e.what()}});
      return false;
    }
  }

  std::uint64_t database_bytes() override {
    try {
      return store_.database_size().total();
    } catch (const std::exception&) {
      return 0;
    }
  }

  std::size_t cached_projects() override { return cache_.size(); }

 private:
  SnapshotPtr load(std::string_view project) {
    auto state = store_.load_project_state(project);
    if (!state) return nullptr;
    std::uint64_t version = 0;
    tcp::Model model = tcp::Model::fresh(tcp::AgentConfig{});
    if (state->model) {
      version = state->model->version;
      model = tcp::Model::from_bytes(state->model->q_table);
    }
    std::vector<std::pair<std::string, tcp::TestHistory>> histories;
    histories.reserve(state->histories.size());
    for (auto& record : state->histories) {
      histories.emplace_back(std::move(record.test), tcp::TestHistory::from_bytes(record.history));
    }
    return std::make_shared<const ModelSnapshot>(
        ModelSnapshot{tcp::Prioritizer::restore(std::move(model), std::move(histories), state->cycles_seen), version});
  }

  // The snapshot to rank with: the project's, or an untrained one (cold start) for an unknown project.
  SnapshotPtr snapshot_or_cold(std::string_view project) {
    if (auto s = cache_.get(project)) return s;
    static const SnapshotPtr cold = std::make_shared<const ModelSnapshot>(ModelSnapshot{tcp::Prioritizer{}, 0});
    return cold;
  }

  // The evaluation of a cycle before training on it: the served order when prioritize named the
  // cycle, else the order the current model gives. Skipped tests are neither ranked nor scored.
  store::Evaluation evaluate(std::string_view project, const std::string& cycle_id, const tcp::Prioritizer& model,
                             const std::vector<tcp::MergedResult>& merged) {
    std::vector<std::string> names;
    std::unordered_map<std::string_view, std::size_t> index_of;
    names.reserve(merged.size());
    for (std::size_t i = 0; i < merged.size(); ++i) {
      if (merged[i].skipped) continue;
      names.push_back(merged[i].test);
    }
    for (std::size_t i = 0; i < names.size(); ++i) index_of.emplace(names[i], i);
    std::vector<const tcp::MergedResult*> by_name(names.size());
    for (const auto& m : merged) {
      if (!m.skipped) by_name[index_of.at(m.test)] = &m;
    }

    store::Evaluation evaluation;
    std::vector<std::size_t> order;
    order.reserve(names.size());
    const auto served = store_.find_served_order(project, cycle_id);
    if (served) {
      evaluation.source = store::EvaluationSource::served;
      std::vector<bool> placed(names.size(), false);
      for (const auto& name : served->order) {
        const auto it = index_of.find(name);
        if (it != index_of.end() && !placed[it->second]) {
          placed[it->second] = true;
          order.push_back(it->second);
        }
      }
      // Tests the job ran although prioritize was not asked about them run after the served ones, in
      // the model's order.
      std::vector<std::string> rest;
      std::vector<std::size_t> rest_index;
      for (std::size_t i = 0; i < names.size(); ++i) {
        if (!placed[i]) {
          rest.push_back(names[i]);
          rest_index.push_back(i);
        }
      }
      for (std::size_t k : model.rank(rest)) order.push_back(rest_index[k]);
    } else {
      evaluation.source = store::EvaluationSource::model;
      order = model.rank(names);
    }
    std::vector<tcp::RankedOutcome> ranked;
    ranked.reserve(order.size());
    for (std::size_t i : order) ranked.push_back({by_name[i]->failed, by_name[i]->duration});
    const auto scores = tcp::score(ranked);
    evaluation.apfd = scores.apfd;
    evaluation.apfdc = scores.apfdc;
    evaluation.nrpa = scores.nrpa;
    return evaluation;
  }

  void answer_existing(const store::StoredCycle& stored, const std::string& hash, httplib::Response& res) {
    if (stored.content_hash != hash) {
      throw ApiError(409, std::string(error_code::cycle_conflict),
                     "cycle '" + stored.cycle_id + "' was already recorded with different results");
    }
    send_json(res, 200, cycle_answer(stored));
  }

  void post_cycle(const std::string& project, std::string_view body, httplib::Response& res) {
    using Clock = std::chrono::steady_clock;
    auto ms_since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
    const auto t_parse = Clock::now();
    const CycleRequest request = parse_cycle_request(parse_json_body(body));
    const double parse_ms = ms_since(t_parse);
    auto lock = cache_.lock_for_write(project);
    for (int attempt = 0;; ++attempt) {
      try {
        return ingest(project, request, lock, parse_ms, res);
      } catch (const store::StoreError& e) {
        // The committed model moved under the cached one (a delete raced with this project's writes):
        // drop the cache entry's snapshot, reload what is committed and train again, once.
        if (e.kind() != store::StoreErrorKind::conflict || attempt > 0) throw;
        log_event(spdlog::level::warn, "stale cached model, reloading",
                  {{"project", project}, {"cycle", request.cycle}, {"error", e.what()}});
        lock.invalidate();
      }
    }
  }

  void ingest(const std::string& project, const CycleRequest& request, ModelCache::WriteLock& lock, double parse_ms,
              httplib::Response& res) {
    using Clock = std::chrono::steady_clock;
    auto ms_since = [](Clock::time_point t) { return std::chrono::duration<double, std::milli>(Clock::now() - t).count(); };
    if (auto stored = store_.find_cycle(project, request.cycle)) {
      return answer_existing(*stored, request.content_hash, res);
    }
    const SnapshotPtr base = lock.current();

    const auto merged = tcp::merge_retries(request.results);

    store::NewCycle cycle;
    cycle.project = project;
    cycle.cycle_id = request.cycle;
    cycle.content_hash = request.content_hash;
    const auto t_eval = Clock::now();
    cycle.evaluation = evaluate(project, request.cycle, base->prioritizer, merged);
    const double evaluate_ms = ms_since(t_eval);

    auto next = std::make_shared<ModelSnapshot>(*base);  // learn on a copy: readers keep the committed one
    const auto started = std::chrono::steady_clock::now();
    const tcp::LearnReport report = next->prioritizer.learn(merged);
    const double train_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    next->version = base->version + 1;

    cycle.results.reserve(merged.size());
    cycle.features.reserve(merged.size());
    std::uint32_t tests = 0, failures = 0;
    for (const auto& m : merged) {
      ++tests;
      if (!m.skipped && m.failed) ++failures;
      cycle.results.push_back({m.test, m.verdict, m.duration, m.flaky, std::max<std::uint32_t>(m.runs, 1)});
      store::FeatureRecord feature;
      feature.test = m.test;
      if (const tcp::TestHistory* h = next->prioritizer.history(m.test)) {
        feature.history = h->to_bytes();
        feature.runs = h->runs;
        if (h->known()) feature.last_verdict = h->last_failed() ? tcp::Verdict::failed : tcp::Verdict::passed;
      } else {
        feature.history = tcp::TestHistory{}.to_bytes();
      }
      if (!feature.last_verdict && m.skipped) feature.last_verdict = tcp::Verdict::skipped;
      feature.expected_duration = next->prioritizer.expected_duration(m.test);
      cycle.features.push_back(std::move(feature));
    }
    cycle.tests = tests;
    cycle.failures = failures;
    cycle.model.version = next->version;
    cycle.model.q_table = next->prioritizer.model().to_bytes();
    cycle.model.hyperparameters = hyperparameters_json(next->prioritizer.config()).dump();
    cycle.model.cycles_seen = next->prioritizer.cycles_seen();
    cycle.base_model_version = base->version;

    const auto t_commit = Clock::now();
    const store::CommitOutcome outcome = store_.commit_cycle(cycle);
    const double commit_ms = ms_since(t_commit);
    if (!outcome.committed) return answer_existing(outcome.cycle, request.content_hash, res);
    lock.publish(std::move(next));
    metrics_.record_cycle(train_seconds);
    log_event(spdlog::level::debug, "cycle trained",
              {{"project", project},
               {"cycle", request.cycle},
               {"tests", tests},
               {"failures", failures},
               {"pairs", report.pairs_trained},
               {"parse_ms", parse_ms},
               {"evaluate_ms", evaluate_ms},
               {"train_ms", train_seconds * 1e3},
               {"commit_ms", commit_ms}});
    send_json(res, 201, cycle_answer(outcome.cycle));
  }

  json rank_answer(const std::string& project, const ModelSnapshot& snapshot, const std::vector<std::string>& tests,
                   const std::optional<std::string>& cycle, const std::optional<double>& time_budget,
                   std::optional<std::size_t> limit, std::vector<std::string>& order_out,
                   std::size_t& selected_out) {
    const auto ranking = snapshot.prioritizer.rank(tests);
    const std::size_t n = limit ? std::min(*limit, ranking.size()) : ranking.size();
    order_out.clear();
    order_out.reserve(n);
    std::size_t unknown = 0;
    for (const auto& t : tests) {
      const tcp::TestHistory* h = snapshot.prioritizer.history(t);
      if (h == nullptr || !h->known()) ++unknown;
    }
    for (std::size_t k = 0; k < n; ++k) order_out.push_back(tests[ranking[k]]);
    selected_out = order_out.size();
    json answer = {{"project", project},
                   {"cycle", cycle ? json(*cycle) : json(nullptr)},
                   {"model_version", snapshot.version}};
    if (time_budget) {
      double used = 0.0;
      std::size_t selected = 0;
      for (const auto& t : order_out) {
        used += snapshot.prioritizer.expected_duration(t);
        if (used > *time_budget) break;
        ++selected;
      }
      selected_out = selected;
    }
    if (cycle) store_.save_served_order(project, *cycle, order_out, snapshot.version);
    answer["order"] = order_out;
    answer["unknown_tests"] = unknown;
    if (time_budget) answer["selected"] = selected_out;
    return answer;
  }

  void post_prioritize(const std::string& project, std::string_view body, httplib::Response& res) {
    const PrioritizeRequest request = parse_prioritize_request(parse_json_body(body));
    const SnapshotPtr snapshot = snapshot_or_cold(project);
    std::vector<std::string> order;
    std::size_t selected = 0;
    send_json(res, 200,
              rank_answer(project, *snapshot, request.tests, request.cycle, request.time_budget, std::nullopt, order,
                          selected));
  }

  void get_prioritize(const std::string& project, const httplib::Request& req, httplib::Response& res) {
    const PrioritizeQuery query = parse_prioritize_query(req.params);
    if (!store_.project_exists(project)) throw not_found(project);
    const SnapshotPtr snapshot = snapshot_or_cold(project);
    const std::vector<std::string> tests = store_.recent_tests(project, kRecentCycles);
    std::vector<std::string> order;
    std::size_t selected = 0;
    json answer = rank_answer(project, *snapshot, tests, query.cycle, query.time_budget, query.limit, order, selected);
    if (query.format == OrderFormat::text) {
      std::string text;
      for (std::size_t k = 0; k < selected; ++k) {
        text += order[k];
        text += '\n';
      }
      res.status = 200;
      res.set_content(std::move(text), "text/plain; charset=utf-8");
      return;
    }
    send_json(res, 200, answer);
  }

  static ApiError not_found(const std::string& project) {
    return ApiError(404, std::string(error_code::project_not_found), "no project named '" + project + "'");
  }

  void get_cycle(const std::string& project, const std::string& cycle_id, httplib::Response& res) {
    if (!valid_cycle_id(cycle_id)) {
      throw bad_request("cycle must be 1 to " + std::to_string(kMaxCycleIdBytes) +
                        " bytes of valid UTF-8 without control characters");
    }
    const auto found = store_.cycle_results(project, cycle_id);
    if (!found) {
      if (!store_.project_exists(project)) throw not_found(project);
      throw ApiError(404, std::string(error_code::cycle_not_found),
                     "project '" + project + "' has no cycle '" + cycle_id + "'");
    }
    json results = json::array();
    for (const auto& r : found->results) {
      results.push_back({{"test", r.test},
                         {"verdict", std::string(tcp::to_string(r.verdict))},
                         {"duration", r.duration},
                         {"flaky", r.flaky},
                         {"runs", r.runs}});
    }
    const auto& c = found->cycle;
    send_json(res, 200,
              {{"project", c.project},
               {"cycle", c.cycle_id},
               {"tests", c.tests},
               {"failures", c.failures},
               {"model_version", c.model_version},
               {"results", std::move(results)}});
  }

  void list_projects(httplib::Response& res) {
    json projects = json::array();
    for (const auto& p : store_.list_projects()) projects.push_back(counts_json(p));
    send_json(res, 200, {{"projects", std::move(projects)}});
  }

  void project_summary(const std::string& project, httplib::Response& res) {
    const auto summary = store_.project_summary(project);
    if (!summary) throw not_found(project);
    json answer = counts_json(summary->counts);
    answer["evaluation"] = {{"cycles", summary->evaluation.cycles},
                            {"mean_apfd", optional_number(summary->evaluation.mean_apfd)},
                            {"mean_apfdc", optional_number(summary->evaluation.mean_apfdc)},
                            {"mean_nrpa", optional_number(summary->evaluation.mean_nrpa)}};
    send_json(res, 200, answer);
  }

  void evaluation(const std::string& project, const httplib::Request& req, httplib::Response& res) {
    const std::size_t limit = parse_evaluation_limit(req.params);
    const auto rows = store_.evaluations(project, limit);
    if (!rows) throw not_found(project);
    json cycles = json::array();
    for (const auto& row : *rows) {
      json item = {{"cycle", row.cycle}, {"tests", row.tests}, {"failures", row.failures}};
      item.update(to_json(row.evaluation));
      cycles.push_back(std::move(item));
    }
    send_json(res, 200, {{"cycles", std::move(cycles)}});
  }

  void delete_project(const std::string& project, httplib::Response& res) {
    auto lock = cache_.lock_for_write(project);
    const bool deleted = store_.delete_project(project);
    lock.forget();
    if (!deleted) throw not_found(project);
    send_json(res, 200, {{"project", project}, {"deleted", true}});
  }

  void taxi(const httplib::Request& req, std::string_view body, httplib::Response& res) {
    taxi::TaxiParamsResult parsed;
    if (req.method == "POST") {
      const bool empty = body.find_first_not_of(" \t\r\n") == std::string_view::npos;
      parsed = taxi::parse_taxi_params(empty ? json::object() : parse_json_body(body));
    } else {
      std::vector<std::pair<std::string, std::string>> pairs(req.params.begin(), req.params.end());
      parsed = taxi::parse_taxi_params(pairs);
    }
    if (!parsed.ok()) throw bad_request(parsed.error->message());
    const taxi::TaxiReport report = taxi::run_taxi_benchmark(parsed.params);
    send_json(res, 200, taxi::to_json(report));
  }

  store::Store store_;
  Metrics& metrics_;
  ModelCache cache_;
};

}  // namespace

std::unique_ptr<Service> open_daemon_service(const Config& config, Metrics& metrics) {
  return std::make_unique<DaemonService>(config, metrics);
}

}  // namespace qprio::server
