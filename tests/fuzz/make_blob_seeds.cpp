// Writes the seed blobs of the decoder targets (corpus/agent_model_blob, corpus/model_delta,
// corpus/test_history_blob): real encodings of a fresh and a partly trained model, of the delta from the
// one to the other and of an empty delta, and of histories after a few cycles, so the
// fuzzer starts past the magic, version and checksum. Run by hand after a blob format change:
//   build-asan/bin/make_blob_seeds tests/fuzz/corpus
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <string>
#include <vector>

#include "core/tcp/agent_model.h"
#include "core/tcp/test_history.h"
#include "core/tcp/result.h"

using namespace qprio;

namespace {

void write(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: make_blob_seeds CORPUS_DIR\n";
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir / "agent_model_blob");
  std::filesystem::create_directories(dir / "test_history_blob");
  std::filesystem::create_directories(dir / "model_delta");

  tcp::AgentModel model = tcp::AgentModel::fresh(tcp::AgentConfig{});
  const tcp::AgentModel fresh = model;
  write(dir / "agent_model_blob/fresh.bin", model.to_bytes());
  write(dir / "model_delta/empty.bin", *fresh.delta_bytes(fresh));
  // A few dozen trained states: a realistic sparse blob, small enough for the fuzzer to mutate quickly.
  for (std::size_t s = 0; s < model.states.states(); s += model.states.states() / 24 + 1) {
    rl::StateValues& v = model.states.write(s);
    v.sum[0] = -0.25 * static_cast<double>(s % 5);
    v.sum[1] = 0.5 * static_cast<double>(s % 3);
    v.batches = static_cast<std::uint32_t>(s % 4);
    v.visits = 3 * v.batches;
    v.batch_gain_sq = 0.01 * static_cast<double>(s % 9);
  }
  model.rule_cycles = 12;
  model.rule_diff_sum = 0.75;
  model.rule_diff_sq = 0.3;
  model.first_failure_diff_sum = -0.4;
  model.runs_seen = 4000;
  model.failures_seen = 37;
  model.first_runs_seen = 90;
  model.first_failures_seen = 4;
  model.pairs_trained = 123456;
  model.failing_cycles = 12;
  write(dir / "agent_model_blob/trained.bin", model.to_bytes());
  model.change_cells[5] = {4.0, 1.0};
  model.change_rule_cycles = 3;
  write(dir / "model_delta/trained.bin", *model.delta_bytes(fresh));

  write(dir / "test_history_blob/fresh.bin", tcp::TestHistory{}.to_bytes());
  tcp::TestHistory history;
  const tcp::Verdict verdicts[] = {tcp::Verdict::passed, tcp::Verdict::failed, tcp::Verdict::passed,
                                   tcp::Verdict::skipped, tcp::Verdict::error, tcp::Verdict::passed};
  std::uint64_t cycle = 3;
  for (const tcp::Verdict v : verdicts) {
    tcp::MergedResult r;
    r.test = "t";
    r.verdict = v;
    r.attempts = 1;
    r.duration = 0.5 + static_cast<double>(cycle);
    r.flaky = cycle == 5;
    r.features = {{"churn", static_cast<double>(cycle)}, {"loc", 120.0}};
    history.observe(r, cycle++);
  }
  write(dir / "test_history_blob/observed.bin", history.to_bytes());
  return 0;
}
