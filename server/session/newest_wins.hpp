// A worker thread that runs the newest job submitted to it: a job submitted while another waits
// replaces the waiting one (which is never run), so a slow consumer (rendering a frame, mapping
// a depth frame) always works on the latest state and never delays its producer. The job being
// run is never interrupted. The last job submitted always runs, unless the worker is destroyed
// before it begins.
//
// Destruction stops the worker: a job not yet begun is dropped, the one being run is finished,
// and the thread is joined.
//
// A job that throws is reported: to on_error (on the worker thread) when given, after which the
// worker takes the next job; without on_error the exception leaves the worker thread, which ends
// the process (std::terminate) as any exception escaping a thread does. Never swallowed.
#pragma once

#include <condition_variable>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>
#include <utility>

namespace gpa::session {

template <typename Job>
class NewestWins {
 public:
  using Run = std::function<void(Job&)>;
  using OnError = std::function<void(std::exception_ptr)>;

  // Throws std::invalid_argument without a run function.
  explicit NewestWins(Run run, OnError on_error = {})
      : run_(checked(std::move(run))),
        on_error_(std::move(on_error)),
        thread_([this] { loop(); }) {}
  ~NewestWins() {
    {
      std::lock_guard lock(mutex_);
      quit_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  NewestWins(const NewestWins&) = delete;
  NewestWins& operator=(const NewestWins&) = delete;

  // Any thread. Replaces the job waiting to be run, if any.
  void submit(Job job) {
    {
      std::lock_guard lock(mutex_);
      pending_ = std::move(job);
    }
    wake_.notify_one();
  }

 private:
  static Run checked(Run run) {
    if (!run) throw std::invalid_argument("NewestWins: no run function");
    return run;
  }

  void loop() {
    for (;;) {
      std::optional<Job> job;
      {
        std::unique_lock lock(mutex_);
        wake_.wait(lock, [&] { return quit_ || pending_.has_value(); });
        if (quit_) return;
        job = std::move(pending_);
        pending_.reset();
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

  Run run_;
  OnError on_error_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::optional<Job> pending_;
  bool quit_ = false;
  std::thread thread_;  // last: it starts once everything it uses is made
};

}  // namespace gpa::session
