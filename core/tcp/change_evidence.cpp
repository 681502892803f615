#include "core/tcp/change_evidence.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>

#include "core/tcp/byte_codec.h"
#include "core/util/fnv1a.h"

namespace qprio::tcp {

namespace {
constexpr std::uint8_t kMagic[4] = {'Q', 'P', 'C', 'E'};
}  // namespace

const ChangeEvidence::Links ChangeEvidence::kNoLinks;

namespace {
// kDecay^age for the ages a link's count can have; beyond the table the weight is below 1e-45: none.
constexpr std::size_t kDecayTable = 2048;
const std::array<double, kDecayTable>& decay_powers() {
  static const std::array<double, kDecayTable> table = [] {
    std::array<double, kDecayTable> t{};
    double w = 1.0;
    for (double& x : t) {
      x = w;
      w *= ChangeEvidence::kDecay;
    }
    return t;
  }();
  return table;
}
}  // namespace

double ChangeEvidence::current_failed(const KeyStats& key, const Link& link) const noexcept {
  const std::uint32_t age = key.occurrences - link.stamp;
  return age < kDecayTable ? link.failed * decay_powers()[age] : 0.0;
}

void ChangeEvidence::learn(const ChangeSet& changes, std::span<const std::uint32_t> failing) {
  if (changes.keys().empty()) return;
  const double w = changes.evidence_weight();
  std::vector<std::uint32_t> tests(failing.begin(), failing.end());
  std::sort(tests.begin(), tests.end());
  tests.erase(std::unique(tests.begin(), tests.end()), tests.end());
  for (const std::string& key : changes.keys()) {
    const std::size_t before = keys_.size();
    const std::uint32_t id = keys_.intern(key);
    if (keys_.size() > before) {
      stats_.emplace_back();
      links_.emplace_back();
    }
    KeyStats& k = stats_[id];
    k.changed = k.changed * kDecay + w;
    ++k.occurrences;
    if (tests.empty()) continue;
    links_[id] = std::make_shared<const Links>(links_with_failures(id, tests, w));
  }
  ++cycles_;
  if (keys_.size() > kMaxKeys || link_count_ > kMaxLinks) prune();
}

ChangeEvidence::Links ChangeEvidence::links_with_failures(std::uint32_t id, std::span<const std::uint32_t> tests,
                                                          double weight) {
  const KeyStats& k = stats_[id];  // its occurrences already count this change
  const Links& list = links_of(id);
  Links merged;
  merged.reserve(list.size() + tests.size());
  std::size_t i = 0;
  for (std::uint32_t t : tests) {
    while (i < list.size() && list[i].test < t) merged.push_back(list[i++]);
    if (i < list.size() && list[i].test == t) {
      Link link = list[i++];
      // current_failed at the previous occurrence clock, then one more decay step for this change.
      link.failed = current_failed(k, link) + weight;
      link.stamp = k.occurrences;
      ++link.failures;
      merged.push_back(link);
    } else {
      merged.push_back(Link{t, k.occurrences, 1, weight});
      ++link_count_;
    }
  }
  while (i < list.size()) merged.push_back(list[i++]);
  return merged;
}

namespace {
// The strength below which prune drops links so that at most `target` stay, and how many links exactly at
// it may stay (ties at the floor are dropped only as far as needed). No floor (-1) when all fit.
struct LinkFloor {
  double floor = -1.0;
  std::size_t at_floor_allowed = 0;
};
LinkFloor link_floor(std::vector<double> strengths, std::size_t target) {
  LinkFloor f;
  f.at_floor_allowed = strengths.size();
  if (strengths.size() <= target) return f;
  const std::size_t drop = strengths.size() - target;
  std::nth_element(strengths.begin(), strengths.begin() + static_cast<std::ptrdiff_t>(drop - 1), strengths.end());
  f.floor = strengths[drop - 1];
  const auto at_floor = std::count_if(strengths.begin(), strengths.end(), [&](double s) { return s == f.floor; });
  const auto below = std::count_if(strengths.begin(), strengths.end(), [&](double s) { return s < f.floor; });
  f.at_floor_allowed = static_cast<std::size_t>(at_floor) - (drop - static_cast<std::size_t>(below));
  return f;
}
}  // namespace

ChangeEvidence::Links ChangeEvidence::links_kept(std::uint32_t id, double floor, std::size_t& at_floor_allowed) const {
  Links kept;
  for (const Link& l : links_of(id)) {
    const double s = current_failed(stats_[id], l);
    if (s < floor) continue;
    if (s == floor) {
      if (at_floor_allowed == 0) continue;
      --at_floor_allowed;
    }
    kept.push_back(l);
  }
  return kept;
}

void ChangeEvidence::prune() {
  // Down to 90% of each bound, so pruning runs once per many cycles, not on every one.
  const std::size_t key_target = std::min(keys_.size(), kMaxKeys * 9 / 10);
  std::vector<std::uint32_t> by_use(keys_.size());
  for (std::uint32_t i = 0; i < by_use.size(); ++i) by_use[i] = i;
  // Keys changed most (decayed) stay; ties by id, so the result is deterministic.
  std::sort(by_use.begin(), by_use.end(), [&](std::uint32_t a, std::uint32_t b) {
    if (stats_[a].changed != stats_[b].changed) return stats_[a].changed > stats_[b].changed;
    return a < b;
  });
  by_use.resize(key_target);
  std::sort(by_use.begin(), by_use.end());
  // Links: the lowest decayed failure counts go once the kept keys still hold too many.
  std::vector<double> strengths;
  for (std::uint32_t id : by_use)
    for (const Link& l : links_of(id)) strengths.push_back(current_failed(stats_[id], l));
  LinkFloor floor = link_floor(std::move(strengths), kMaxLinks * 9 / 10);
  util::InternedNames keys;
  std::vector<KeyStats> stats;
  std::vector<std::shared_ptr<const Links>> links;
  std::size_t count = 0;
  for (std::uint32_t id : by_use) {
    keys.intern(keys_.name(id));
    stats.push_back(stats_[id]);
    Links kept = links_kept(id, floor.floor, floor.at_floor_allowed);
    count += kept.size();
    links.push_back(kept.empty() ? nullptr : std::make_shared<const Links>(std::move(kept)));
  }
  keys_ = std::move(keys);
  stats_ = std::move(stats);
  links_ = std::move(links);
  link_count_ = count;
}

ChangeEvidence::Rate ChangeEvidence::rate(std::string_view key, std::uint32_t test) const noexcept {
  const std::uint32_t id = keys_.find(key);
  if (id == util::InternedNames::kAbsent) return {};
  const Links& list = links_of(id);
  auto it = std::lower_bound(list.begin(), list.end(), test, [](const Link& l, std::uint32_t t) { return l.test < t; });
  if (it == list.end() || it->test != test) return Rate{0.0, stats_[id].changed, 0, stats_[id].occurrences};
  return Rate{current_failed(stats_[id], *it), stats_[id].changed, it->failures, stats_[id].occurrences};
}

std::size_t ChangeEvidence::memory_bytes() const noexcept {
  // Shared lists are counted in full by every copy, as the state table's pages are.
  std::size_t bytes = keys_.memory_bytes() + stats_.capacity() * sizeof(KeyStats) +
                      links_.capacity() * sizeof(std::shared_ptr<const Links>);
  for (const auto& l : links_)
    if (l) bytes += sizeof(Links) + l->capacity() * sizeof(Link);
  return bytes;
}

std::vector<std::uint8_t> ChangeEvidence::to_bytes() const {
  ByteWriter body;
  body.u64(cycles_);
  body.u64(keys_.size());
  for (std::uint32_t id = 0; id < keys_.size(); ++id) {
    body.str(keys_.name(id));
    body.f64(stats_[id].changed);
    body.u32(stats_[id].occurrences);
    const Links& list = links_of(id);
    body.u64(list.size());
    for (const Link& l : list) {
      // One append per link (u32 test, stamp, failures, f64 failed): a checkpoint writes up to a million.
      body.record(std::uint32_t{l.test}, std::uint32_t{l.stamp}, std::uint32_t{l.failures}, double{l.failed});
    }
  }
  ByteWriter w;
  w.raw(kMagic);
  w.u32(kFormatVersion);
  w.u64(util::fnv1a64(body.bytes()));
  w.raw(body.bytes());
  return std::move(w).take();
}

ChangeEvidence ChangeEvidence::from_bytes(std::span<const std::uint8_t> bytes) {
  ByteReader head(bytes, "change evidence");
  if (bytes.size() < 4 || std::memcmp(bytes.data(), kMagic, 4) != 0)
    head.fail(DecodeError::Kind::bad_magic, "not qprio change evidence");
  for (int i = 0; i < 4; ++i) head.u8();
  const std::uint32_t version = head.u32();
  if (version != kFormatVersion) head.fail(DecodeError::Kind::wrong_version, "unsupported version");
  const std::uint64_t checksum = head.u64();
  const auto body_bytes = bytes.subspan(16);
  if (util::fnv1a64(body_bytes) != checksum) head.fail(DecodeError::Kind::corrupt, "checksum mismatch");
  ByteReader r(body_bytes, "change evidence");
  ChangeEvidence e;
  e.cycles_ = r.u64();
  const std::size_t n = r.count(4 + 8 + 4 + 8);
  if (n > kMaxKeys * 2) r.fail(DecodeError::Kind::corrupt, "too many keys");
  for (std::size_t i = 0; i < n; ++i) {
    const std::string key = r.str();
    const std::size_t before = e.keys_.size();
    e.keys_.intern(key);
    if (e.keys_.size() == before) r.fail(DecodeError::Kind::corrupt, "duplicate key");
    KeyStats k;
    k.changed = r.f64();
    k.occurrences = r.u32();
    if (!std::isfinite(k.changed) || k.changed < 0.0) r.fail(DecodeError::Kind::corrupt, "bad change count");
    const std::size_t m = r.count(20);
    Links links;
    links.reserve(m);
    for (std::size_t j = 0; j < m; ++j) {
      Link l;
      l.test = r.u32();
      l.stamp = r.u32();
      l.failures = r.u32();
      l.failed = r.f64();
      if ((j > 0 && l.test <= links.back().test) || l.stamp > k.occurrences || l.failures > k.occurrences ||
          l.failures == 0 || !std::isfinite(l.failed) ||
          l.failed < 0.0)
        r.fail(DecodeError::Kind::corrupt, "inconsistent link");
      links.push_back(l);
    }
    e.link_count_ += links.size();
    e.stats_.push_back(k);
    e.links_.push_back(links.empty() ? nullptr : std::make_shared<const Links>(std::move(links)));
  }
  r.expect_end();
  return e;
}

bool operator==(const ChangeEvidence& x, const ChangeEvidence& y) noexcept {
  if (x.keys_.size() != y.keys_.size() || x.cycles_ != y.cycles_) return false;
  for (std::uint32_t id = 0; id < x.keys_.size(); ++id)
    if (x.keys_.name(id) != y.keys_.name(id)) return false;
  if (x.stats_ != y.stats_) return false;
  for (std::uint32_t id = 0; id < x.keys_.size(); ++id)
    if (x.links_of(id) != y.links_of(id)) return false;
  return true;
}

}  // namespace qprio::tcp
