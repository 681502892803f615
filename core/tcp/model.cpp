#include "core/tcp/model.h"

#include <cmath>
#include <cstring>

#include "core/tcp/pair_state.h"

namespace qprio::tcp {

namespace {

constexpr std::uint8_t kMagic[4] = {'Q', 'P', 'R', 'M'};
constexpr std::size_t kHeader = 4 + 4 + 8;  // magic, format version, checksum of the body

void write_table(ByteWriter& w, const rl::QTable& t, const std::vector<std::uint32_t>& visits) {
  w.u64(t.states());
  w.u64(t.actions());
  for (double v : t.values()) w.f64(v);
  for (std::uint32_t v : visits) w.u32(v);
}

void read_table(ByteReader& r, std::size_t want_states, rl::QTable& t, std::vector<std::uint32_t>& visits) {
  const std::uint64_t states = r.u64();
  const std::uint64_t actions = r.u64();
  if (states != want_states || actions != 2) r.fail(DecodeError::Kind::corrupt, "table shape does not match encoding");
  t = rl::QTable(states, actions);
  for (double& v : t.values()) {
    v = r.f64();
    if (!std::isfinite(v)) r.fail(DecodeError::Kind::corrupt, "non-finite value");
  }
  visits.assign(states * actions, 0);
  for (auto& v : visits) v = r.u32();
}

}  // namespace

Model Model::fresh(const AgentConfig& config) {
  config.validate();
  Model m;
  m.config = config;
  m.encoding_version = kEncodingVersion;
  if (config.split_tables) {
    m.failure = rl::QTable(failure_states(), 2);
    m.duration = rl::QTable(duration_states(), 2);
  } else {
    m.failure = rl::QTable(failure_states() * duration_states(), 2);
  }
  m.failure_visits.assign(m.failure.values().size(), 0);
  m.duration_visits.assign(m.duration.values().size(), 0);
  return m;
}

std::vector<std::uint8_t> Model::to_bytes() const {
  ByteWriter body;
  const AgentConfig& c = config;
  body.f64(c.alpha);
  body.f64(c.gamma);
  body.f64(c.epsilon);
  body.f64(c.tie_reward);
  body.u8(static_cast<std::uint8_t>(c.step_rule));
  body.f64(c.alpha_floor);
  body.u8(c.update_both_actions);
  body.u8(c.split_tables);
  body.u8(static_cast<std::uint8_t>(c.ranking));
  body.u32(c.min_visits);
  body.u32(c.episodes);
  body.u32(c.max_pairs);
  body.u32(c.partners_per_failure);
  body.u32(c.preference_sum_cap);
  body.u64(c.seed);
  body.u32(encoding_version);
  body.u64(pairs_trained);
  write_table(body, failure, failure_visits);
  write_table(body, duration, duration_visits);

  ByteWriter w;
  w.raw(kMagic);
  w.u32(kFormatVersion);
  w.u64(fnv1a64(body.bytes()));
  w.raw(body.bytes());
  return std::move(w).take();
}

Model Model::from_bytes(std::span<const std::uint8_t> bytes) {
  ByteReader head(bytes, "model");
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    head.fail(DecodeError::Kind::bad_magic, "not a qprio model");
  for (int i = 0; i < 4; ++i) head.u8();
  if (head.u32() != kFormatVersion) head.fail(DecodeError::Kind::wrong_version, "unsupported model format version");
  const std::uint64_t checksum = head.u64();
  const auto body_bytes = bytes.subspan(kHeader);
  if (fnv1a64(body_bytes) != checksum) head.fail(DecodeError::Kind::corrupt, "checksum mismatch");

  ByteReader r(body_bytes, "model");
  Model m;
  AgentConfig& c = m.config;
  c.alpha = r.f64();
  c.gamma = r.f64();
  c.epsilon = r.f64();
  c.tie_reward = r.f64();
  c.step_rule = static_cast<StepRule>(r.u8());
  c.alpha_floor = r.f64();
  c.update_both_actions = r.u8() != 0;
  c.split_tables = r.u8() != 0;
  c.ranking = static_cast<RankingRule>(r.u8());
  c.min_visits = r.u32();
  c.episodes = r.u32();
  c.max_pairs = r.u32();
  c.partners_per_failure = r.u32();
  c.preference_sum_cap = r.u32();
  c.seed = r.u64();
  try {
    c.validate();
  } catch (const ConfigError& e) {
    r.fail(DecodeError::Kind::corrupt, e.what());
  }
  m.encoding_version = r.u32();
  if (m.encoding_version != kEncodingVersion)
    r.fail(DecodeError::Kind::wrong_version, "model was trained on another state encoding");
  m.pairs_trained = r.u64();
  const std::size_t joint = failure_states() * duration_states();
  read_table(r, c.split_tables ? failure_states() : joint, m.failure, m.failure_visits);
  const std::uint64_t dstates = c.split_tables ? duration_states() : 0;
  {
    const std::uint64_t states = r.u64();
    const std::uint64_t actions = r.u64();
    if (states != dstates || (actions != 2 && !(states == 0 && actions == 0)))
      r.fail(DecodeError::Kind::corrupt, "duration table shape does not match encoding");
    m.duration = rl::QTable(states, actions);
    for (double& v : m.duration.values()) {
      v = r.f64();
      if (!std::isfinite(v)) r.fail(DecodeError::Kind::corrupt, "non-finite value");
    }
    m.duration_visits.assign(states * actions, 0);
    for (auto& v : m.duration_visits) v = r.u32();
  }
  r.expect_end();
  return m;
}

}  // namespace qprio::tcp
