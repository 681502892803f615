// ModelCache over a real store: load once then cached, unknown projects not cached, publish/invalidate/forget, the generation guard, concurrent writers and deletes, per-project locks.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <future>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "server/cache/model_cache.h"
#include "server/cache/model_repository.h"
#include "server/service/project_service.h"
#include "server/service/service_error.h"
#include "server/store/sqlite/sqlite_store.h"
#include "tests/support/server_fixture.h"

namespace qprio::server {
namespace {

using qprio::testing::cycle_name;
using qprio::testing::uniform_cycle;
using namespace std::chrono_literals;

// Generous bound on waits for another thread, only so a deadlock fails instead of hanging.
constexpr auto kDeadlockBound = 30s;

// A real StoreModelRepository that counts loads and can hold one load (after it has read the store)
// until released, to interleave a delete or a write with a load in progress.
class CountingRepository final : public ModelRepository {
 public:
  explicit CountingRepository(store::Store& store) : inner_(store) {}

  ProjectModelPtr load(std::string_view project) override {
    loads_.fetch_add(1);
    ProjectModelPtr loaded = inner_.load(project);
    std::unique_lock lock(mutex_);
    if (hold_next_) {
      hold_next_ = false;
      held_ = true;
      cv_.notify_all();
      cv_.wait(lock, [&] { return !held_; });
    }
    return loaded;
  }

  int loads() const { return loads_.load(); }
  void hold_next_load() {
    std::lock_guard lock(mutex_);
    hold_next_ = true;
  }
  // Waits until a held load has read the store; false when none arrived within the bound.
  bool wait_until_held() {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, kDeadlockBound, [&] { return held_; });
  }
  void release() {
    std::lock_guard lock(mutex_);
    held_ = false;
    hold_next_ = false;
    cv_.notify_all();
  }

 private:
  StoreModelRepository inner_;
  std::atomic<int> loads_{0};
  std::mutex mutex_;
  std::condition_variable cv_;
  bool hold_next_ = false;
  bool held_ = false;
};

class ModelCacheTest : public ::testing::Test {
 protected:
  ModelCacheTest() : store(dir.file("qprio.db"), options()), repository(store), cache(repository), service(store, cache) {}

  static store::StoreOptions options() {
    store::StoreOptions o;
    o.synchronous = store::Synchronous::off;
    return o;
  }

  // Commits `n` cycles of `project` through a separate cache, so this test's cache has not seen them.
  void commit_elsewhere(const std::string& project, std::size_t n) {
    StoreModelRepository other_repository(store);
    ModelCache other_cache(other_repository);
    ProjectService other(store, other_cache);
    for (std::size_t i = 0; i < n; ++i) other.ingest_cycle(project, uniform_cycle(cycle_name(i), 4, {"t1"}));
  }

  qprio::testing::TempDir dir;
  store::SqliteStore store;
  CountingRepository repository;
  ModelCache cache;
  ProjectService service;
};

TEST_F(ModelCacheTest, GetOfAnUnknownProjectIsNullAndNotCached) {
  EXPECT_EQ(cache.get("nobody"), nullptr);
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_EQ(repository.loads(), 1);
  // Not cached as absent either: the next get asks the repository again (it may exist by now).
  EXPECT_EQ(cache.get("nobody"), nullptr);
  EXPECT_EQ(repository.loads(), 2);
  EXPECT_EQ(cache.size(), 0u);
}

TEST_F(ModelCacheTest, ACommittedModelIsLoadedOnceThenServedFromMemory) {
  commit_elsewhere("alpha", 3);
  const ProjectModelPtr first = cache.get("alpha");
  ASSERT_NE(first, nullptr);
  EXPECT_EQ(first->version, 3u);
  EXPECT_EQ(first->prioritizer.cycles_seen(), 3u);
  EXPECT_EQ(first->prioritizer.known_tests(), 4u);
  EXPECT_EQ(repository.loads(), 1);
  EXPECT_EQ(cache.size(), 1u);
  const ProjectModelPtr second = cache.get("alpha");
  EXPECT_EQ(second, first);  // the same snapshot, not a reload
  EXPECT_EQ(repository.loads(), 1);
  // The write lock sees the cached snapshot too.
  EXPECT_EQ(cache.lock_for_write("alpha").current(), first);
  EXPECT_EQ(repository.loads(), 1);
}

TEST_F(ModelCacheTest, CurrentOfANewProjectIsAnUntrainedVersionZero) {
  auto lock = cache.lock_for_write("fresh");
  const ProjectModelPtr model = lock.current();
  ASSERT_NE(model, nullptr);
  EXPECT_EQ(model->version, 0u);
  EXPECT_EQ(model->prioritizer.cycles_seen(), 0u);
  EXPECT_EQ(model->prioritizer.known_tests(), 0u);
  EXPECT_EQ(repository.loads(), 1);
  EXPECT_EQ(lock.current(), model);  // loaded once under the lock
  EXPECT_EQ(repository.loads(), 1);
}

TEST_F(ModelCacheTest, CurrentLoadsTheCommittedModelWhenNothingIsCached) {
  commit_elsewhere("alpha", 2);
  auto lock = cache.lock_for_write("alpha");
  const ProjectModelPtr model = lock.current();
  EXPECT_EQ(model->version, 2u);
  EXPECT_EQ(repository.loads(), 1);
}

TEST_F(ModelCacheTest, APublishedModelIsWhatGetReturns) {
  commit_elsewhere("alpha", 1);
  ProjectModelPtr before = cache.get("alpha");
  auto next = std::make_shared<ProjectModel>(*before);
  next->version = 7;
  {
    auto lock = cache.lock_for_write("alpha");
    lock.publish(next);
  }
  EXPECT_EQ(cache.get("alpha"), next);
  EXPECT_EQ(before->version, 1u);  // readers holding the old snapshot keep it unchanged
  EXPECT_EQ(repository.loads(), 1);
}

TEST_F(ModelCacheTest, InvalidateMakesTheNextReadReloadTheCommittedModel) {
  commit_elsewhere("alpha", 2);
  const ProjectModelPtr first = cache.get("alpha");
  {
    auto lock = cache.lock_for_write("alpha");
    auto bogus = std::make_shared<ProjectModel>();
    bogus->version = 99;
    lock.publish(bogus);
    lock.invalidate();
  }
  EXPECT_EQ(cache.size(), 0u);
  const ProjectModelPtr reloaded = cache.get("alpha");
  ASSERT_NE(reloaded, nullptr);
  EXPECT_EQ(reloaded->version, 2u);
  EXPECT_NE(reloaded, first);
  EXPECT_EQ(repository.loads(), 2);
}

TEST_F(ModelCacheTest, ForgetDropsTheModelOfADeletedProject) {
  service.ingest_cycle("alpha", uniform_cycle("c1", 3, {}));
  ASSERT_NE(cache.get("alpha"), nullptr);
  EXPECT_EQ(cache.size(), 1u);
  service.delete_project("alpha");
  EXPECT_EQ(cache.size(), 0u);
  EXPECT_EQ(cache.get("alpha"), nullptr);
  EXPECT_EQ(cache.lock_for_write("alpha").current()->version, 0u);
}

TEST_F(ModelCacheTest, ALoadThatStartedBeforeADeleteDoesNotResurrectTheProject) {
  commit_elsewhere("alpha", 2);
  repository.hold_next_load();
  auto reader = std::async(std::launch::async, [&] { return cache.get("alpha"); });
  ASSERT_TRUE(repository.wait_until_held());  // the reader has read version 2 from the store
  service.delete_project("alpha");            // commits the delete and forgets, while the load is held
  repository.release();
  ASSERT_EQ(reader.wait_for(kDeadlockBound), std::future_status::ready);
  const ProjectModelPtr served = reader.get();
  ASSERT_NE(served, nullptr);  // the reader is answered with what it read...
  EXPECT_EQ(served->version, 2u);
  EXPECT_EQ(cache.size(), 0u);  // ...but it is not cached
  EXPECT_FALSE(store.project_exists("alpha"));
  EXPECT_EQ(cache.get("alpha"), nullptr);
  EXPECT_EQ(cache.lock_for_write("alpha").current()->version, 0u);
}

TEST_F(ModelCacheTest, ALoadThatRacesAWriterKeepsTheNewerPublishedModel) {
  commit_elsewhere("alpha", 2);
  repository.hold_next_load();
  auto reader = std::async(std::launch::async, [&] { return cache.get("alpha"); });
  ASSERT_TRUE(repository.wait_until_held());  // holding version 2
  const auto written = service.ingest_cycle("alpha", uniform_cycle("c9", 4, {"t1"}));
  EXPECT_EQ(written.cycle.model_version, 3u);
  repository.release();
  ASSERT_EQ(reader.wait_for(kDeadlockBound), std::future_status::ready);
  EXPECT_EQ(reader.get()->version, 3u);
  EXPECT_EQ(cache.get("alpha")->version, 3u);
}

TEST_F(ModelCacheTest, ConcurrentWritersAndADeleterLoseNoUpdateAndTrainEachCycleOnce) {
  constexpr int kWriters = 3;
  constexpr int kCyclesPerWriter = 12;
  const std::string project = "shared";
  std::atomic<bool> writers_done{false};
  std::atomic<int> failures{0};
  std::atomic<int> deletes{0};
  std::vector<std::thread> threads;
  for (int w = 0; w < kWriters; ++w) {
    threads.emplace_back([&, w] {
      for (int i = 0; i < kCyclesPerWriter; ++i) {
        std::string id = "w";
        id.append(std::to_string(w)).append("-").append(std::to_string(i));
        try {
          const auto r = service.ingest_cycle(project, uniform_cycle(id, 5, {"t0", "t3"}));
          // seq restarts at 1 with every re-creation: one training per committed cycle, in commit order.
          if (!r.created || r.cycle.model_version != r.cycle.seq) failures.fetch_add(1);
        } catch (const std::exception& e) {
          ADD_FAILURE() << "writer " << w << " cycle " << i << ": " << e.what();
          failures.fetch_add(1);
        }
        std::this_thread::yield();  // give the deleter a chance at the project's lock
      }
    });
  }
  std::thread deleter([&] {
    while (!writers_done.load()) {
      try {
        service.delete_project(project);
        deletes.fetch_add(1);
      } catch (const ServiceError& e) {
        if (e.kind() != ServiceErrorKind::project_not_found) ADD_FAILURE() << e.what();
      }
      std::this_thread::yield();
    }
  });
  std::thread reader([&] {
    PrioritizeRequest request;
    request.tests = {"t0", "t1", "t2", "t3", "t4"};
    while (!writers_done.load()) {
      const auto model = cache.get(project);
      if (model != nullptr && model->prioritizer.cycles_seen() != model->version) failures.fetch_add(1);
      const auto ranked = service.rank(project, request);
      if (ranked.order.size() != 5u) failures.fetch_add(1);
    }
  });
  for (auto& t : threads) t.join();
  writers_done.store(true);
  deleter.join();
  reader.join();
  EXPECT_EQ(failures.load(), 0);
  RecordProperty("deletes", deletes.load());  // how often the delete interleaved (scheduling-dependent)

  const auto summary = store.project_summary(project);
  const ProjectModelPtr cached = cache.get(project);
  if (summary) {
    EXPECT_EQ(summary->counts.model_version, summary->counts.cycles);
    ASSERT_NE(cached, nullptr);
    EXPECT_EQ(cached->version, summary->counts.model_version);
    EXPECT_EQ(cached->prioritizer.cycles_seen(), summary->counts.cycles);
    // The cached model equals a fresh load of what is committed.
    StoreModelRepository fresh(store);
    EXPECT_EQ(fresh.load(project)->version, cached->version);
  } else {
    EXPECT_EQ(cached, nullptr);
  }
  // One more cycle trains exactly once on top of whatever survived.
  const auto last = service.ingest_cycle(project, uniform_cycle("final", 5, {"t0"}));
  EXPECT_EQ(last.cycle.model_version, (summary ? summary->counts.cycles : 0u) + 1u);
  EXPECT_EQ(cache.get(project)->version, last.cycle.model_version);
}

TEST_F(ModelCacheTest, AWriteLockOnOneProjectDoesNotBlockAnotherProject) {
  commit_elsewhere("alpha", 1);
  commit_elsewhere("beta", 1);
  const ProjectModelPtr alpha_before = cache.get("alpha");

  std::promise<void> alpha_locked;
  std::promise<void> release_alpha;
  std::thread holder([&] {
    auto lock = cache.lock_for_write("alpha");
    alpha_locked.set_value();
    release_alpha.get_future().wait();
  });
  alpha_locked.get_future().wait();

  auto work = std::async(std::launch::async, [&] {
    // Readers of the locked project keep reading the published snapshot.
    const bool alpha_readable = cache.get("alpha") == alpha_before;
    const ProjectModelPtr beta = cache.get("beta");
    std::uint64_t beta_version = 0;
    {
      auto lock = cache.lock_for_write("beta");
      beta_version = lock.current()->version;
    }
    const auto written = service.ingest_cycle("beta", uniform_cycle("c9", 4, {}));
    return alpha_readable && beta != nullptr && beta_version == 1u && written.cycle.model_version == 2u;
  });
  const bool finished = work.wait_for(kDeadlockBound) == std::future_status::ready;
  release_alpha.set_value();
  holder.join();
  ASSERT_TRUE(finished) << "work on beta waited for alpha's write lock";
  EXPECT_TRUE(work.get());
}

TEST_F(ModelCacheTest, ASecondWriterOfTheSameProjectWaitsForTheFirst) {
  std::atomic<bool> second_has_lock{false};
  std::promise<void> second_started;
  auto first = std::make_unique<ModelCache::WriteLock>(cache.lock_for_write("alpha"));
  std::thread second([&] {
    second_started.set_value();
    auto lock = cache.lock_for_write("alpha");
    second_has_lock.store(true);
  });
  second_started.get_future().wait();
  std::this_thread::yield();
  // While the first lock is held the second writer cannot have it (this can only fail on a bug).
  EXPECT_FALSE(second_has_lock.load());
  first.reset();
  second.join();
  EXPECT_TRUE(second_has_lock.load());
}

// A served order is a write: a DELETE racing a prioritize-with-cycle must not leave the project re-created
// with an order of the deleted model (rank-then-delete leaves no project; delete-then-rank a cold order).
TEST_F(ModelCacheTest, ARankRacingADeleteDoesNotRecreateTheProjectWithTheDeletedModelsOrder) {
  commit_elsewhere("alpha", 2);
  repository.hold_next_load();
  auto ranker = std::async(std::launch::async, [&] {
    PrioritizeRequest request;
    request.tests = {"t0", "t1", "t2", "t3"};
    request.cycle = "c9";
    return service.rank("alpha", request);
  });
  ASSERT_TRUE(repository.wait_until_held());  // rank is loading version 2 of alpha
  // The delete is issued while the rank is in flight; it must either come entirely after the served
  // order (and remove it with the project) or entirely before the rank read the model.
  auto deleter = std::async(std::launch::async, [&] { service.delete_project("alpha"); });
  repository.release();
  ASSERT_EQ(ranker.wait_for(kDeadlockBound), std::future_status::ready);
  ASSERT_EQ(deleter.wait_for(kDeadlockBound), std::future_status::ready);
  EXPECT_EQ(ranker.get().model_version, 2u);
  deleter.get();
  EXPECT_FALSE(store.project_exists("alpha")) << "the deleted project was re-created by a served order";
  EXPECT_FALSE(store.find_served_order("alpha", "c9"));
}


// The bound: least recently used projects are dropped, and come back from the store on their next use.
class BoundedModelCacheTest : public ModelCacheTest {
 protected:
  // Room for two of the small models commit_elsewhere makes, not three.
  std::size_t two_models() {
    commit_elsewhere("probe", 2);
    ModelCache probe(repository);
    const std::size_t one = probe.get("probe")->prioritizer.memory_bytes() + sizeof(ProjectModel);
    return 2 * one + one / 2;
  }
};

TEST_F(BoundedModelCacheTest, TheLeastRecentlyUsedProjectIsEvictedBeyondTheBound) {
  ModelCache bounded(repository, two_models());
  for (const char* p : {"a", "b", "c"}) commit_elsewhere(p, 2);
  const int loads_before = repository.loads();
  ASSERT_NE(bounded.get("a"), nullptr);
  ASSERT_NE(bounded.get("b"), nullptr);
  ASSERT_NE(bounded.get("a"), nullptr);  // a is now more recent than b
  ASSERT_NE(bounded.get("c"), nullptr);  // evicts b
  EXPECT_EQ(bounded.size(), 2u);
  EXPECT_EQ(bounded.stats().evictions, 1u);
  EXPECT_EQ(repository.loads(), loads_before + 3);
  ASSERT_NE(bounded.get("a"), nullptr);  // still cached
  EXPECT_EQ(repository.loads(), loads_before + 3);
  const ProjectModelPtr b = bounded.get("b");  // reloaded from the store, same committed version
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->version, 2u);
  EXPECT_EQ(repository.loads(), loads_before + 4);
  EXPECT_LE(bounded.stats().bytes, bounded.stats().max_bytes);
}

TEST_F(BoundedModelCacheTest, HitsMissesAndBytesAreCounted) {
  ModelCache bounded(repository, two_models());
  commit_elsewhere("a", 2);
  ASSERT_NE(bounded.get("a"), nullptr);
  ASSERT_NE(bounded.get("a"), nullptr);
  EXPECT_EQ(bounded.get("unknown"), nullptr);
  const ModelCacheStats s = bounded.stats();
  EXPECT_EQ(s.hits, 1u);
  EXPECT_EQ(s.misses, 2u);
  EXPECT_EQ(s.projects, 1u);
  EXPECT_GT(s.bytes, 0u);
  EXPECT_EQ(s.evictions, 0u);
}

TEST_F(BoundedModelCacheTest, AModelLargerThanTheBoundIsStillServedAlone) {
  ModelCache tiny(repository, 1);
  commit_elsewhere("a", 2);
  commit_elsewhere("b", 2);
  ASSERT_NE(tiny.get("a"), nullptr);
  EXPECT_EQ(tiny.size(), 1u);
  ASSERT_NE(tiny.get("b"), nullptr);
  EXPECT_EQ(tiny.size(), 1u);  // a made room for b
  EXPECT_EQ(tiny.stats().evictions, 1u);
}

TEST_F(BoundedModelCacheTest, APublishedModelEvictsOthersNotItself) {
  ModelCache tiny(repository, 1);
  ProjectService writer(store, tiny);
  commit_elsewhere("a", 1);
  ASSERT_NE(tiny.get("a"), nullptr);
  writer.ingest_cycle("b", uniform_cycle(cycle_name(0), 4, {"t1"}));
  EXPECT_EQ(tiny.size(), 1u);
  const ProjectModelPtr b = tiny.get("b");
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->version, 1u);
  EXPECT_EQ(tiny.stats().hits, 1u);  // b was the one kept
}

}  // namespace
}  // namespace qprio::server
