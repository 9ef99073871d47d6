// A worker thread that runs the jobs submitted to it, one at a time, in the order submitted, with
// one of two backlogs:
//   kNewestWins: a job submitted while another waits replaces the waiting one (which is never
//     run), so a slow consumer (rendering a frame, mapping a depth frame) always works on the
//     latest state and never delays its producer. The last job submitted always runs, unless the
//     worker is destroyed before it begins; destruction drops the job waiting.
//   kEveryJob: every job runs (a service call whose caller waits for its reply); destruction runs
//     the jobs already submitted before it returns.

// The job being run is never interrupted; close() and destruction finish it and join the thread.
//
// A job that throws is reported: to on_error (on the worker thread) when given, after which the
// worker takes the next job; without on_error the exception leaves the worker thread, which ends
// the process (std::terminate) as any exception escaping a thread does. Never swallowed.
#pragma once

#include <condition_variable>
#include <deque>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

namespace gpa::session {

enum class Backlog { kNewestWins, kEveryJob };

template <typename Job>
class JobWorker {
 public:
  using Run = std::function<void(Job&)>;
  using OnError = std::function<void(std::exception_ptr)>;

  // Throws std::invalid_argument without a run function.
  JobWorker(Backlog backlog, Run run, OnError on_error = {})
      : backlog_(backlog),
        run_(checked(std::move(run))),
        on_error_(std::move(on_error)),
        thread_([this] { loop(); }) {}
  ~JobWorker() { close(); }
  JobWorker(const JobWorker&) = delete;
  JobWorker& operator=(const JobWorker&) = delete;

  // Any thread. kNewestWins: replaces the job waiting to be run, if any. Returns false, and drops
  // the job, once the worker is closed.
  bool submit(Job job) {
    {
      std::lock_guard lock(mutex_);
      if (quit_) return false;
      if (backlog_ == Backlog::kNewestWins) waiting_.clear();
      waiting_.push_back(std::move(job));
    }
    wake_.notify_one();
    return true;
  }

  // Any thread but the worker's (idempotent): refuses new jobs, lets the backlog run or drops it
  // (see Backlog), finishes the running job and joins the thread.
  void close() {
    {
      std::lock_guard lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    std::lock_guard join(join_mutex_);
    if (thread_.joinable()) thread_.join();
  }

 private:
  static Run checked(Run run) {
    if (!run) throw std::invalid_argument("JobWorker: no run function");
    return run;
  }

  void loop() {
    for (;;) {
      std::optional<Job> job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || !waiting_.empty(); });
        if (quit_ && (backlog_ == Backlog::kNewestWins || waiting_.empty())) return;
        job.emplace(std::move(waiting_.front()));
        waiting_.pop_front();
      }
      if (!on_error_) {
        run_(*job);
        continue;
      }
      try {
        run_(*job);
      } catch (...) {
        on_error_(std::current_exception());
      }
    }
  }

  const Backlog backlog_;
  Run run_;
  OnError on_error_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job> waiting_;
  bool quit_ = false;
  std::mutex join_mutex_;
  std::thread thread_;  // last: it starts once everything it uses is made
};

}  // namespace gpa::session
