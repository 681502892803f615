#include "core/tcp/agent_model.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"
#include "core/util/word_checksum.h"

namespace qprio::tcp {

namespace {

constexpr std::uint8_t kMagic[4] = {'Q', 'P', 'R', 'M'};
constexpr std::size_t kHeader = 4 + 4 + 8;  // magic, format version, checksum of the body
// A model's blob after a few hundred cycles (a few thousand reached states of 32 bytes): one buffer
// that rarely grows.
constexpr std::size_t kInitialBlobBytes = 256 * 1024;

// Versions before 4 carried a byte-wise FNV-1a of the body; 4 the word checksum, which a commit of a
// 200 kB model computes in a fifth of the time (body and table unchanged).
std::uint64_t body_checksum(std::uint32_t version, std::span<const std::uint8_t> body) noexcept {
  return version >= 4 ? util::word_checksum64(body) : fnv1a64(body);
}

// Both versions open their body with the same config fields; version 2 appends the fields it added.
void write_config(ByteWriter& w, const AgentConfig& c) {
  w.f64(c.alpha);
  w.f64(c.gamma);
  w.f64(c.epsilon);
  w.f64(c.tie_reward);
  w.u8(static_cast<std::uint8_t>(c.step_rule));
  w.f64(c.alpha_floor);
  w.u8(c.update_both_actions);
  w.u8(c.split_tables);
  w.u8(static_cast<std::uint8_t>(c.ranking));
  w.u32(c.min_failing_cycles);  // version 1: min_visits, read into the same slot
  w.u32(c.episodes);
  w.u32(c.max_pairs);
  w.u32(c.partners_per_failure);
  w.u32(c.preference_sum_cap);
  w.u64(c.seed);
}

AgentConfig read_config(ByteReader& r) {
  AgentConfig c;
  c.alpha = r.f64();
  c.gamma = r.f64();
  c.epsilon = r.f64();
  c.tie_reward = r.f64();
  c.step_rule = static_cast<StepRule>(r.u8());
  c.alpha_floor = r.f64();
  c.update_both_actions = r.u8() != 0;
  c.split_tables = r.u8() != 0;
  c.ranking = static_cast<RankingRule>(r.u8());
  c.min_failing_cycles = r.u32();
  c.episodes = r.u32();
  c.max_pairs = r.u32();
  c.partners_per_failure = r.u32();
  c.preference_sum_cap = r.u32();
  c.seed = r.u64();
  return c;
}

void validate_or_fail(ByteReader& r, const AgentConfig& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    r.fail(DecodeError::Kind::corrupt, e.what());
  }
}

// Version 1 held the seed agent's min_visits (default 1) where min_failing_cycles now is: a count of pair
// visits is no evidence in failing cycles, so an old blob gets the current default.
AgentModel decode_v1(ByteReader& r) {
  AgentConfig c = read_config(r);
  c.min_failing_cycles = AgentConfig{}.min_failing_cycles;
  validate_or_fail(r, c);
  // The rest (encoding version, two tables) is the old kind's learned state: not translatable, not read.
  return AgentModel::fresh(c);
}

}  // namespace

AgentModel AgentModel::fresh(const AgentConfig& config) {
  config.validate();
  AgentModel m;
  m.config = config;
  m.encoding_version = kEncodingVersion;
  m.states = StateTable(pair_states());
  m.refresh_decisions();
  return m;
}

void AgentModel::refresh_decisions() {
  decisions.by_state.assign(states.states(), 0);
  decisions.by_category_pair.assign(categories() * categories(), 0);
  states.for_each_stored([&](std::size_t s, const StateStats&) {
    const auto p = state_preference(*this, static_cast<std::uint32_t>(s));
    if (!p) return;
    decisions.by_state[s] = *p > 0 ? 1 : -1;
    ++decisions.by_category_pair[category_pair(static_cast<std::uint32_t>(s))];
  });
  decisions.stamp = states.writes();
}

void AgentModel::update_decisions(std::span<const std::uint32_t> states_written) {
  // Callers pass every state written since the decisions were last current: only those can have changed
  // their decision (each decision reads its own state).
  if (decisions.by_state.size() == states.states()) {
    for (std::uint32_t s : states_written) {
      const auto p = state_preference(*this, s);
      const std::int8_t now = !p ? 0 : (*p > 0 ? 1 : -1);
      std::int8_t& was = decisions.by_state[s];
      if ((was != 0) != (now != 0)) {
        std::uint32_t& count = decisions.by_category_pair[category_pair(s)];
        count = now != 0 ? count + 1 : count - 1;
      }
      was = now;
    }
    decisions.stamp = states.writes();
    return;
  }
  refresh_decisions();
}

FailurePrior AgentModel::failure_prior() const noexcept {
  return {(static_cast<double>(failures_seen) + 0.5) / (static_cast<double>(runs_seen) + 1.0),
          (static_cast<double>(first_failures_seen) + 0.5) / (static_cast<double>(first_runs_seen) + 1.0)};
}

std::array<double, AgentModel::kChangeCells> AgentModel::change_probabilities() const noexcept {
  // A cell's own rate, smoothed (weight 5 runs) toward what its two margins say under independence: the
  // rate of its change part over every recency, times the rate of its recency bucket over every change
  // part, over the project's rate. So a cell seen a handful of times says little until it has evidence,
  // and an empty one combines what its change part and its recency say apart.
  constexpr double kCellWeight = 5.0;
  std::array<double, kChangeParts> part_runs{}, part_failures{};
  std::array<double, kRecencyBuckets> bucket_runs{}, bucket_failures{};
  double all_runs = 0.0, all_failures = 0.0;
  for (std::size_t c = 0; c < kChangeCells; ++c) {
    const ChangeCell& x = change_cells[c];
    all_runs += x.runs;
    all_failures += x.failures;
    part_runs[c / kRecencyBuckets] += x.runs;
    part_failures[c / kRecencyBuckets] += x.failures;
    bucket_runs[c % kRecencyBuckets] += x.runs;
    bucket_failures[c % kRecencyBuckets] += x.failures;
  }
  const double project = (all_failures + 0.5) / (all_runs + 1.0);
  std::array<double, kChangeCells> p{};
  for (std::size_t c = 0; c < kChangeCells; ++c) {
    const std::size_t part = c / kRecencyBuckets, bucket = c % kRecencyBuckets;
    const double by_part = (part_failures[part] + project) / (part_runs[part] + 1.0);
    const double by_bucket = (bucket_failures[bucket] + project) / (bucket_runs[bucket] + 1.0);
    const double margins = std::min(1.0, by_part * by_bucket / project);
    p[c] = (change_cells[c].failures + kCellWeight * margins) / (change_cells[c].runs + kCellWeight);
  }
  return p;
}

std::vector<std::uint8_t> AgentModel::to_bytes() const {
  // One buffer, one pass over the table: the header's checksum and the count of reached states are
  // written as placeholders and patched once known (a model is written at every commit).
  ByteWriter w;
  w.reserve(kInitialBlobBytes);
  w.raw(kMagic);
  w.u32(kFormatVersion);
  const std::size_t checksum_at = w.size();
  w.u64(0);
  write_config(w, config);
  w.f64(config.evidence_z);
  w.u8(static_cast<std::uint8_t>(config.new_tests));
  w.u32(config.recency_horizon);
  w.u8(config.choose_rule);
  w.u32(encoding_version);
  w.u64(pairs_trained);
  w.u64(failing_cycles);
  w.u64(rule_cycles);
  w.f64(rule_diff_sum);
  w.f64(rule_diff_sq);
  w.u64(runs_seen);
  w.u64(failures_seen);
  w.u64(first_runs_seen);
  w.u64(first_failures_seen);
  for (const ChangeCell& c : change_cells) {
    w.f64(c.runs);
    w.f64(c.failures);
  }
  w.u64(change_rule_cycles);
  for (double d : change_rule_sum) w.f64(d);
  w.u64(states.states());
  // Sparse: only states some failing cycle reached (a few thousand of 240,000), so the blob stays small;
  // and of each pair of mirrored states only the lower, since training keeps the table antisymmetric
  // (the mirror's stats are this state's with a_first and b_first swapped: pairwise_agent.cpp).
  const std::size_t used_at = w.size();
  w.u64(0);
  std::uint64_t used = 0;
  states.for_each_reached([&](std::size_t s, const StateStats& st) {
    if (mirror(static_cast<std::uint32_t>(s)) < s) return;
    w.u32(static_cast<std::uint32_t>(s));
    w.u32(st.cycles);
    w.f64(st.b_first);
    w.f64(st.a_first);
    w.f64(st.cycle_sq);
    ++used;
  });
  w.patch_u64(used_at, used);
  std::vector<std::uint8_t> bytes = std::move(w).take();
  const std::uint64_t checksum = body_checksum(kFormatVersion, std::span<const std::uint8_t>(bytes).subspan(kHeader));
  std::memcpy(bytes.data() + checksum_at, &checksum, sizeof checksum);
  return bytes;
}

AgentModel AgentModel::from_bytes(std::span<const std::uint8_t> bytes) {
  ByteReader head(bytes, "model");
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    head.fail(DecodeError::Kind::bad_magic, "not a qprio model");
  for (int i = 0; i < 4; ++i) head.u8();
  const std::uint32_t version = head.u32();
  if (version < 1 || version > kFormatVersion)
    head.fail(DecodeError::Kind::wrong_version, "unsupported model format version");
  const std::uint64_t checksum = head.u64();
  const auto body_bytes = bytes.subspan(kHeader);
  if (body_checksum(version, body_bytes) != checksum) head.fail(DecodeError::Kind::corrupt, "checksum mismatch");

  ByteReader r(body_bytes, "model");
  if (version == 1) return decode_v1(r);

  AgentConfig c = read_config(r);
  c.evidence_z = r.f64();
  c.new_tests = static_cast<NewTestPlacement>(r.u8());
  c.recency_horizon = r.u32();
  c.choose_rule = r.u8() != 0;
  validate_or_fail(r, c);
  AgentModel m = fresh(c);
  m.encoding_version = r.u32();
  if (m.encoding_version != kEncodingVersion)
    r.fail(DecodeError::Kind::wrong_version, "model was trained on another state encoding");
  m.pairs_trained = r.u64();
  m.failing_cycles = r.u64();
  m.rule_cycles = r.u64();
  m.rule_diff_sum = r.f64();
  m.rule_diff_sq = r.f64();
  m.runs_seen = r.u64();
  m.failures_seen = r.u64();
  m.first_runs_seen = r.u64();
  m.first_failures_seen = r.u64();
  if (m.failures_seen > m.runs_seen || m.first_failures_seen > m.first_runs_seen || m.first_runs_seen > m.runs_seen)
    r.fail(DecodeError::Kind::corrupt, "inconsistent failure counts");
  if (!std::isfinite(m.rule_diff_sum) || !std::isfinite(m.rule_diff_sq) || m.rule_diff_sq < 0 ||
      m.rule_cycles > m.failing_cycles)
    r.fail(DecodeError::Kind::corrupt, "inconsistent rule evidence");
  if (version >= 3) {
    for (ChangeCell& c : m.change_cells) {
      c.runs = r.f64();
      c.failures = r.f64();
      if (!std::isfinite(c.runs) || !std::isfinite(c.failures) || c.failures < 0 || c.failures > c.runs)
        r.fail(DecodeError::Kind::corrupt, "inconsistent change evidence");
    }
    m.change_rule_cycles = r.u64();
    for (double& d : m.change_rule_sum) {
      d = r.f64();
      if (!std::isfinite(d)) r.fail(DecodeError::Kind::corrupt, "inconsistent change evidence");
    }
  }
  // A table stored before the change buckets existed holds history states only; they keep their indices.
  const std::uint64_t stored_states = r.u64();
  if (stored_states != pair_states() && stored_states != history_pair_states())
    r.fail(DecodeError::Kind::corrupt, "table shape does not match encoding");
  const std::size_t used = r.count(4 + 4 + 8 + 8 + 8);
  std::uint64_t previous = 0;
  for (std::size_t k = 0; k < used; ++k) {
    const std::uint32_t s = r.u32();
    if (s >= stored_states || (k > 0 && s <= previous)) r.fail(DecodeError::Kind::corrupt, "state index out of order");
    previous = s;
    // From version 4 the lower of each mirrored pair stands for both (see to_bytes).
    const std::uint32_t mirrored = version >= 4 ? mirror(s) : s;
    if (mirrored < s) r.fail(DecodeError::Kind::corrupt, "a state stored in place of its lower mirror");
    StateStats& st = m.states.write(s);
    st.cycles = r.u32();
    st.b_first = r.f64();
    st.a_first = r.f64();
    st.cycle_sq = r.f64();
    if (st.cycles == 0 || !std::isfinite(st.b_first) || !std::isfinite(st.a_first) || !std::isfinite(st.cycle_sq) ||
        st.cycle_sq < 0)
      r.fail(DecodeError::Kind::corrupt, "non-finite or inconsistent value");
    if (mirrored != s) {
      const StateStats lower = st;
      StateStats& upper = m.states.write(mirrored);
      upper.cycles = lower.cycles;
      upper.a_first = lower.b_first;
      upper.b_first = lower.a_first;
      upper.cycle_sq = lower.cycle_sq;
    }
  }
  r.expect_end();
  m.refresh_decisions();
  return m;
}

}  // namespace qprio::tcp
