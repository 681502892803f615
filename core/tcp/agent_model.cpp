#include "core/tcp/agent_model.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "core/tcp/pair_state.h"
#include "core/tcp/pairwise_agent.h"
#include "core/util/word_checksum.h"

namespace qprio::tcp {

namespace {

constexpr std::uint8_t kMagic[4] = {'Q', 'P', 'R', 'M'};
// A delta (AgentModel::delta_bytes): same header, its own format version; body checksummed by words.
constexpr std::uint8_t kDeltaMagic[4] = {'Q', 'P', 'R', 'D'};
// 2 adds first_failure_diff_sum after the change rules' sums; a version-1 delta leaves the base's.
constexpr std::uint32_t kDeltaFormatVersion = 2;
constexpr std::size_t kHeader = 4 + 4 + 8;  // magic, format version, checksum of the body
// A model's blob after a few hundred cycles (a few thousand reached states of 36 bytes): one buffer
// that rarely grows.
constexpr std::size_t kInitialBlobBytes = 256 * 1024;
// One stored state: index, batches, visits, the two sums, the batch gains squared (from version 5).
constexpr std::size_t kStateBytes = 4 + 4 + 4 + 8 + 8 + 8;
// Versions before 5: index, cycles, the two sums, the cycle gains squared.
constexpr std::size_t kLegacyStateBytes = 4 + 4 + 8 + 8 + 8;

// Versions before 4 carried a byte-wise FNV-1a of the body; 4 the word checksum, which a commit of a
// 200 kB model computes in a fifth of the time (body and table unchanged). A delta has the word checksum.
std::uint64_t body_checksum(bool words, std::span<const std::uint8_t> body) noexcept {
  return words ? util::word_checksum64(body) : fnv1a64(body);
}
bool model_checksum_is_words(std::uint32_t version) noexcept { return version >= 4; }

void write_config(ByteWriter& w, const AgentConfig& c) {
  w.u32(c.min_failing_cycles);
  w.f64(c.evidence_z);
  w.u32(c.recency_horizon);
  w.u8(c.choose_rule);
  w.u32(c.max_pairs);
  w.u64(c.seed);
}

AgentConfig read_config(ByteReader& r) {
  AgentConfig c;
  c.min_failing_cycles = r.u32();
  c.evidence_z = r.f64();
  c.recency_horizon = r.u32();
  c.choose_rule = r.u8() != 0;
  c.max_pairs = r.u32();
  c.seed = r.u64();
  return c;
}

// Versions 1 to 4 opened with the seed agent's settings, which the agent no longer has (alpha, gamma,
// epsilon, tie_reward, step_rule, alpha_floor, update_both_actions, split_tables, ranking, episodes,
// partners_per_failure, preference_sum_cap; from version 2 also new_tests): read past and dropped.
AgentConfig read_legacy_config(ByteReader& r, std::uint32_t version) {
  AgentConfig c;
  for (int k = 0; k < 4; ++k) r.f64();  // alpha, gamma, epsilon, tie_reward
  r.u8();                               // step_rule
  r.f64();                              // alpha_floor
  for (int k = 0; k < 3; ++k) r.u8();   // update_both_actions, split_tables, ranking
  const std::uint32_t min_failing_cycles = r.u32();
  r.u32();  // episodes
  c.max_pairs = r.u32();
  r.u32();  // partners_per_failure
  r.u32();  // preference_sum_cap
  c.seed = r.u64();
  // Version 1 held the seed agent's min_visits in this slot: a count of pair visits is no evidence in
  // failing cycles, so such a blob gets the current default.
  if (version == 1) return c;
  c.min_failing_cycles = min_failing_cycles;
  c.evidence_z = r.f64();
  r.u8();  // new_tests
  c.recency_horizon = r.u32();
  c.choose_rule = r.u8() != 0;
  return c;
}

void validate_or_fail(ByteReader& r, const AgentConfig& c) {
  try {
    c.validate();
  } catch (const ConfigError& e) {
    r.fail(DecodeError::Kind::corrupt, e.what());
  }
}

// The body of a blob (a model: kMagic; a delta: kDeltaMagic) whose magic, version and checksum hold.
std::span<const std::uint8_t> checked_body(std::span<const std::uint8_t> bytes, const std::uint8_t (&magic)[4],
                                           std::uint32_t newest_version, std::string_view what,
                                           std::uint32_t& version, bool (*words)(std::uint32_t)) {
  ByteReader head(bytes, what);
  if (bytes.size() < 4 || std::memcmp(bytes.data(), magic, 4) != 0)
    head.fail(DecodeError::Kind::bad_magic, std::string("not a qprio ").append(what));
  for (int i = 0; i < 4; ++i) head.u8();
  version = head.u32();
  if (version < 1 || version > newest_version)
    head.fail(DecodeError::Kind::wrong_version, std::string("unsupported ").append(what).append(" format version"));
  const std::uint64_t checksum = head.u64();
  const auto body = bytes.subspan(kHeader);
  if (body_checksum(words(version), body) != checksum) head.fail(DecodeError::Kind::corrupt, "checksum mismatch");
  return body;
}
std::span<const std::uint8_t> checked_body(std::span<const std::uint8_t> bytes, std::uint32_t& version) {
  return checked_body(bytes, kMagic, AgentModel::kFormatVersion, "model", version, model_checksum_is_words);
}

// A blob's header: magic, format version and the body's checksum, which is known only once the body is
// written, so it is written as zero here and set by seal() (the word checksum: the model's from version 4,
// the delta's from its first).
void write_header(ByteWriter& w, const std::uint8_t (&magic)[4], std::uint32_t version) {
  w.raw(magic);
  w.u32(version);
  w.u64(0);
}
std::vector<std::uint8_t> seal(ByteWriter&& w) {
  std::vector<std::uint8_t> bytes = std::move(w).take();
  const std::uint64_t checksum = body_checksum(true, std::span<const std::uint8_t>(bytes).subspan(kHeader));
  std::memcpy(bytes.data() + kHeader - sizeof checksum, &checksum, sizeof checksum);
  return bytes;
}

void write_counters(ByteWriter& w, const AgentModel& m) {
  w.u32(m.encoding_version);
  w.u64(m.pairs_trained);
  w.u64(m.failing_cycles);
  w.u64(m.rule_cycles);
  w.f64(m.rule_diff_sum);
  w.f64(m.rule_diff_sq);
  w.u64(m.runs_seen);
  w.u64(m.failures_seen);
  w.u64(m.first_runs_seen);
  w.u64(m.first_failures_seen);
}

void write_change_evidence(ByteWriter& w, const AgentModel& m) {
  for (const AgentModel::ChangeCell& c : m.change_cells) {
    w.f64(c.runs);
    w.f64(c.failures);
  }
  w.u64(m.change_rule_cycles);
  for (double d : m.change_rule_sum) w.f64(d);
}

void read_counters(ByteReader& r, AgentModel& m) {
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
}

void read_change_cell(ByteReader& r, AgentModel::ChangeCell& c) {
  c.runs = r.f64();
  c.failures = r.f64();
  if (!std::isfinite(c.runs) || !std::isfinite(c.failures) || c.failures < 0 || c.failures > c.runs)
    r.fail(DecodeError::Kind::corrupt, "inconsistent change evidence");
}

void read_change_rule(ByteReader& r, AgentModel& m) {
  m.change_rule_cycles = r.u64();
  for (double& d : m.change_rule_sum) {
    d = r.f64();
    if (!std::isfinite(d)) r.fail(DecodeError::Kind::corrupt, "inconsistent change evidence");
  }
}

// The first-failure rule comparison (from model version 6, delta version 2): finite, and no larger in size
// than the cycles it sums (each term is a difference of two shares).
void read_first_failure_rule(ByteReader& r, AgentModel& m) {
  m.first_failure_diff_sum = r.f64();
  if (!std::isfinite(m.first_failure_diff_sum) ||
      std::fabs(m.first_failure_diff_sum) > static_cast<double>(m.rule_cycles) + 1e-9 * static_cast<double>(m.rule_cycles + 1))
    r.fail(DecodeError::Kind::corrupt, "inconsistent rule evidence");
}

// The change prior's evidence (from version 3; an older blob has none).
void read_change_evidence(ByteReader& r, AgentModel& m) {
  for (AgentModel::ChangeCell& c : m.change_cells) read_change_cell(r, c);
  read_change_rule(r, m);
}

// Sparse: only states some failing cycle reached (a few thousand of 240,000), so the blob stays small; and
// of each pair of mirrored states only the lower, since training keeps the table antisymmetric (the
// mirror's values are this state's with the two actions swapped: pairwise_agent.cpp).
// One stored state, as the blob and the delta lay it out (kStateBytes).
void write_state(ByteWriter& w, std::uint32_t s, const rl::StateValues& v) {
  w.record(s, std::uint32_t{v.batches}, std::uint32_t{v.visits}, v.sum[0], v.sum[1], v.batch_gain_sq);
}

void write_table(ByteWriter& w, const rl::PagedQTable& states) {
  w.u64(states.states());
  const std::size_t used_at = w.size();
  w.u64(0);
  std::uint64_t used = 0;
  states.for_each_reached([&](std::size_t s, const rl::StateValues& v) {
    if (mirror(static_cast<std::uint32_t>(s)) < s) return;
    write_state(w, static_cast<std::uint32_t>(s), v);
    ++used;
  });
  w.patch_u64(used_at, used);
}

// One stored state's values, in the layout of `version`.
rl::StateValues read_state(ByteReader& r, std::uint32_t version) {
  rl::StateValues v;
  v.batches = r.u32();
  v.visits = version >= 5 ? r.u32() : v.batches;  // before 5: no visit count, the fewest it can have had
  v.sum[0] = r.f64();
  v.sum[1] = r.f64();
  v.batch_gain_sq = r.f64();
  if (v.batches == 0 || v.visits < v.batches || !std::isfinite(v.sum[0]) || !std::isfinite(v.sum[1]) ||
      !std::isfinite(v.batch_gain_sq) || v.batch_gain_sq < 0)
    r.fail(DecodeError::Kind::corrupt, "non-finite or inconsistent value");
  return v;
}

// A stored state and, when it stands for a mirrored pair, its mirror: the same values with the two
// actions swapped.
void store_state(rl::PagedQTable& states, std::uint32_t s, std::uint32_t mirrored, const rl::StateValues& v) {
  states.write(s) = v;
  if (mirrored != s) {
    rl::StateValues& upper = states.write(mirrored);
    upper = v;
    upper.sum = {v.sum[1], v.sum[0]};
  }
}

// The stored states after a table's shape (`stored_states` of them in the table): a count, then each
// state ascending with its values, into `states`; each state written (with its mirror) is appended to
// `written` when given. The blob and the delta share this layout and its checks.
void read_states(ByteReader& r, rl::PagedQTable& states, std::uint64_t stored_states, std::uint32_t version,
                 std::vector<std::uint32_t>* written) {
  const std::size_t used = r.count(version >= 5 ? kStateBytes : kLegacyStateBytes);
  if (written != nullptr) written->reserve(written->size() + 2 * used);
  std::uint64_t previous = 0;
  for (std::size_t k = 0; k < used; ++k) {
    const std::uint32_t s = r.u32();
    if (s >= stored_states || (k > 0 && s <= previous)) r.fail(DecodeError::Kind::corrupt, "state index out of order");
    previous = s;
    // From version 4 the lower of each mirrored pair stands for both (see write_table).
    const std::uint32_t mirrored = version >= 4 ? mirror(s) : s;
    if (mirrored < s) r.fail(DecodeError::Kind::corrupt, "a state stored in place of its lower mirror");
    store_state(states, s, mirrored, read_state(r, version));
    if (written != nullptr) {
      written->push_back(s);
      if (mirrored != s) written->push_back(mirrored);
    }
  }
}

void read_table(ByteReader& r, AgentModel& m, std::uint32_t version) {
  // A table stored before the change buckets existed holds history states only; they keep their indices.
  const std::uint64_t stored_states = r.u64();
  if (stored_states != pair_states() && stored_states != history_pair_states())
    r.fail(DecodeError::Kind::corrupt, "table shape does not match encoding");
  read_states(r, m.states, stored_states, version, nullptr);
}

}  // namespace

AgentModel AgentModel::fresh(const AgentConfig& config) {
  config.validate();
  AgentModel m;
  m.config = config;
  m.encoding_version = kEncodingVersion;
  m.states = rl::PagedQTable(pair_states());
  m.refresh_decisions();
  return m;
}

void AgentModel::refresh_decisions() {
  decisions.by_state.assign(states.states(), 0);
  decisions.by_category_pair.assign(categories() * categories(), 0);
  states.for_each_stored([&](std::size_t s, const rl::StateValues&) {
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
  // One buffer, one pass over the table: the header's checksum and the count of reached states are known
  // only after the pass, so each is written as zero first and overwritten then.
  ByteWriter w;
  w.reserve(kInitialBlobBytes);
  write_header(w, kMagic, kFormatVersion);
  write_config(w, config);
  write_counters(w, *this);
  write_change_evidence(w, *this);
  w.f64(first_failure_diff_sum);
  write_table(w, states);
  return seal(std::move(w));
}

std::optional<std::vector<std::uint8_t>> AgentModel::delta_bytes(const AgentModel& base, std::size_t max_bytes) const {
  if (base.states.states() != states.states() || base.encoding_version != encoding_version) return std::nullopt;
  ByteWriter w;
  write_header(w, kDeltaMagic, kDeltaFormatVersion);
  write_config(w, config);
  write_counters(w, *this);
  const std::size_t cells_at = w.size();
  w.u64(0);
  std::uint64_t cells = 0;
  for (std::size_t c = 0; c < kChangeCells; ++c) {
    if (change_cells[c] == base.change_cells[c]) continue;
    w.record(static_cast<std::uint32_t>(c), change_cells[c].runs, change_cells[c].failures);
    ++cells;
  }
  w.patch_u64(cells_at, cells);
  w.u64(change_rule_cycles);
  for (double d : change_rule_sum) w.f64(d);
  w.f64(first_failure_diff_sum);
  // The lower state of every mirrored pair one of whose states changed, each once, ascending.
  std::vector<std::uint32_t> changed;
  states.for_each_reached_changed_since(base.states, [&](std::size_t s, const rl::StateValues&) {
    changed.push_back(std::min(static_cast<std::uint32_t>(s), mirror(static_cast<std::uint32_t>(s))));
  });
  std::sort(changed.begin(), changed.end());
  changed.erase(std::unique(changed.begin(), changed.end()), changed.end());
  if (w.size() + 16 + changed.size() * kStateBytes > max_bytes) return std::nullopt;
  w.u64(states.states());
  w.u64(changed.size());
  w.reserve(w.size() + changed.size() * kStateBytes);
  for (const std::uint32_t s : changed) write_state(w, s, states.at(s));
  return seal(std::move(w));
}

void AgentModel::apply_delta(std::span<const std::uint8_t> delta) {
  std::uint32_t version = 0;
  ByteReader r(checked_body(delta, kDeltaMagic, kDeltaFormatVersion, "model delta", version,
                            [](std::uint32_t) { return true; }),
               "model delta");
  // Decoded onto a copy (its pages shared until written), which replaces this model only once all holds.
  AgentModel next = *this;
  next.config = read_config(r);
  validate_or_fail(r, next.config);
  read_counters(r, next);
  const std::size_t cells = r.count(4 + 8 + 8);
  for (std::size_t k = 0, previous = 0; k < cells; ++k) {
    const std::uint32_t c = r.u32();
    if (c >= kChangeCells || (k > 0 && c <= previous)) r.fail(DecodeError::Kind::corrupt, "change cell out of order");
    previous = c;
    read_change_cell(r, next.change_cells[c]);
  }
  read_change_rule(r, next);
  if (version >= 2) read_first_failure_rule(r, next);
  if (r.u64() != next.states.states()) r.fail(DecodeError::Kind::corrupt, "table shape does not match the model");
  std::vector<std::uint32_t> written;
  read_states(r, next.states, next.states.states(), kFormatVersion, &written);
  r.expect_end();
  if (decisions_current()) next.update_decisions(written);
  *this = std::move(next);
}

AgentModel AgentModel::from_bytes(std::span<const std::uint8_t> bytes) {
  std::uint32_t version = 0;
  ByteReader r(checked_body(bytes, version), "model");
  const AgentConfig config = version >= 5 ? read_config(r) : read_legacy_config(r, version);
  validate_or_fail(r, config);
  // Version 1's learned state (the seed agent's two tables) is of another kind: not translatable, not read.
  if (version == 1) return fresh(config);
  AgentModel m = fresh(config);
  read_counters(r, m);
  if (version >= 3) read_change_evidence(r, m);
  if (version >= 6) read_first_failure_rule(r, m);
  read_table(r, m, version);
  r.expect_end();
  m.refresh_decisions();
  return m;
}

}  // namespace qprio::tcp
