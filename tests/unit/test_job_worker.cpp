// The job worker (server/onboard/session/job_worker.hpp). Newest wins: a job submitted while
// another runs replaces any job still waiting; the last job submitted always runs; destruction
// drops a job not yet begun, finishes the running one and joins. Every job: all run, in order;
// close() runs the backlog first and refuses what comes after. Both: a job's exception reaches
// on_error (and the worker goes on), or without it ends the process. Jobs are held at a gate, so
// the order of events is fixed, not raced; waits are bounded so that a broken worker fails instead
// of hanging.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "server/onboard/session/job_worker.hpp"

namespace gpa::session {
namespace {

using namespace std::chrono_literals;

// What the jobs did, and a gate that holds the jobs that wait at it until it opens.
struct Log {
  std::mutex mutex;
  std::condition_variable changed;
  std::vector<int> started, finished;
  std::vector<std::string> errors;
  bool open = false;

  void run(int job, bool wait_at_gate) {
    std::unique_lock lock(mutex);
    started.push_back(job);
    changed.notify_all();
    if (wait_at_gate) changed.wait(lock, [&] { return open; });
    finished.push_back(job);
    changed.notify_all();
  }
  void openGate() {
    std::lock_guard lock(mutex);
    open = true;
    changed.notify_all();
  }
  template <typename Predicate>
  bool waitFor(Predicate done, std::chrono::milliseconds bound = 10000ms) {
    std::unique_lock lock(mutex);
    return changed.wait_for(lock, bound, [&] { return done(); });
  }
};

TEST(NewestWins, AJobSubmittedWhileAnotherRunsReplacesTheOnesWaiting) {
  Log log;
  JobWorker<int> worker(Backlog::kNewestWins, [&](int& job) { log.run(job, job == 0); });
  worker.submit(0);
  ASSERT_TRUE(log.waitFor([&] { return log.started.size() == 1; }));
  for (int job = 1; job <= 10; ++job) worker.submit(job);  // 0 is held at the gate meanwhile
  log.openGate();
  ASSERT_TRUE(log.waitFor([&] { return log.finished.size() == 2; }));
  std::this_thread::sleep_for(50ms);  // room for a job that should not run
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.finished, (std::vector<int>{0, 10}));
}

TEST(NewestWins, TheLastJobSubmittedAlwaysRuns) {
  Log log;
  JobWorker<int> worker(Backlog::kNewestWins, [&](int& job) { log.run(job, false); });
  constexpr int kJobs = 2000;
  for (int job = 0; job < kJobs; ++job) worker.submit(job);
  ASSERT_TRUE(
      log.waitFor([&] { return !log.finished.empty() && log.finished.back() == kJobs - 1; }));
  std::lock_guard lock(log.mutex);
  for (std::size_t i = 1; i < log.finished.size(); ++i) {
    EXPECT_LT(log.finished[i - 1], log.finished[i]) << "an older job ran after a newer one";
  }
}

TEST(NewestWins, DestructionFinishesTheRunningJobDropsTheWaitingOneAndJoins) {
  Log log;
  auto worker =
      std::make_unique<JobWorker<int>>(Backlog::kNewestWins, [&](int& job) { log.run(job, true); });
  worker->submit(0);
  ASSERT_TRUE(log.waitFor([&] { return log.started.size() == 1; }));
  worker->submit(1);  // waits behind 0
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);  // the destructor is waiting for 0 by then
    log.openGate();
  });
  worker.reset();  // returns once 0 is finished and the thread joined
  opener.join();
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.started, (std::vector<int>{0}));
  EXPECT_EQ(log.finished, (std::vector<int>{0}));
}

TEST(NewestWins, AJobsExceptionReachesOnErrorAndTheWorkerGoesOn) {
  Log log;
  JobWorker<int> worker(
      Backlog::kNewestWins,
      [&](int& job) {
        if (job == 1) throw std::runtime_error("job 1 failed");
        log.run(job, false);
      },
      [&](std::exception_ptr e) {
        try {
          std::rethrow_exception(e);
        } catch (const std::exception& x) {
          std::lock_guard lock(log.mutex);
          log.errors.push_back(x.what());
          log.changed.notify_all();
        }
      });
  worker.submit(1);
  ASSERT_TRUE(log.waitFor([&] { return !log.errors.empty(); }));
  worker.submit(2);
  ASSERT_TRUE(log.waitFor([&] { return log.finished.size() == 1; }));
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.errors, (std::vector<std::string>{"job 1 failed"}));
  EXPECT_EQ(log.finished, (std::vector<int>{2}));
}

TEST(JobWorkerDeathTest, WithoutOnErrorAJobsExceptionEndsTheProcess) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        JobWorker<int> worker(Backlog::kNewestWins, [](int&) {
          throw std::runtime_error("the frame could not be encoded");
        });
        worker.submit(1);
        std::this_thread::sleep_for(10s);  // the worker's exception ends the process long before
      },
      "the frame could not be encoded");
}

TEST(EveryJob, EveryJobRunsInTheOrderSubmitted) {
  Log log;
  JobWorker<int> worker(Backlog::kEveryJob, [&](int& job) { log.run(job, job == 0); });
  worker.submit(0);
  ASSERT_TRUE(log.waitFor([&] { return log.started.size() == 1; }));
  for (int job = 1; job <= 10; ++job) worker.submit(job);  // 0 is held at the gate meanwhile
  log.openGate();
  ASSERT_TRUE(log.waitFor([&] { return log.finished.size() == 11; }));
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.finished, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
}

TEST(EveryJob, CloseRunsTheBacklogThenRefusesNewJobs) {
  Log log;
  JobWorker<int> worker(Backlog::kEveryJob, [&](int& job) { log.run(job, true); });
  worker.submit(0);
  ASSERT_TRUE(log.waitFor([&] { return log.started.size() == 1; }));
  EXPECT_TRUE(worker.submit(1));  // both wait behind 0
  EXPECT_TRUE(worker.submit(2));
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);  // close() is waiting for 0 by then
    log.openGate();
  });
  worker.close();  // returns once 0, 1 and 2 have run and the thread joined
  opener.join();
  EXPECT_FALSE(worker.submit(3));
  worker.close();  // idempotent
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.finished, (std::vector<int>{0, 1, 2}));
}

TEST(NewestWins, CloseDropsTheWaitingJobAndRefusesNewOnes) {
  Log log;
  JobWorker<int> worker(Backlog::kNewestWins, [&](int& job) { log.run(job, true); });
  worker.submit(0);
  ASSERT_TRUE(log.waitFor([&] { return log.started.size() == 1; }));
  worker.submit(1);
  std::thread opener([&] {
    std::this_thread::sleep_for(50ms);
    log.openGate();
  });
  worker.close();
  opener.join();
  EXPECT_FALSE(worker.submit(2));
  std::lock_guard lock(log.mutex);
  EXPECT_EQ(log.finished, (std::vector<int>{0}));
}

TEST(JobWorker, NoRunFunctionIsRefused) {
  EXPECT_THROW(JobWorker<int>(Backlog::kEveryJob, JobWorker<int>::Run{}), std::invalid_argument);
}

}  // namespace
}  // namespace gpa::session
