#include "server/offline/eval/trial_pool.hpp"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <mutex>
#include <thread>

namespace gpa::eval {

PoolResult runTrials(const sim::Scenario& scenario, std::vector<TrialJob> jobs, int threads,
                     const std::function<void(const TrialJob&, const TrialResult&)>& done) {
  PoolResult out;
  const int count = static_cast<int>(jobs.size());
  out.results.resize(jobs.size());
  out.errors.resize(jobs.size());
  if (count == 0) return out;
  const int cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  out.jobs = std::clamp(threads > 0 ? threads : cores, 1, count);
  std::atomic<int> next{0};
  std::atomic<int> running{0};
  std::mutex lock;
  // The cores are shared out among the trials in flight.
  auto share = [&running, cores] { return std::max(1, cores / std::max(1, running.load())); };
  const auto wall0 = std::chrono::steady_clock::now();
  auto worker = [&] {
    for (int n = next++; n < count; n = next++) {
      TrialJob& job = jobs[static_cast<std::size_t>(n)];
      job.config.threads = share;
      ++running;
      try {
        out.results[static_cast<std::size_t>(n)] = runTrial(scenario, job.config);
      } catch (const std::exception& e) {
        out.errors[static_cast<std::size_t>(n)] = e.what();
      }
      --running;
      if (done) {
        std::lock_guard guard(lock);
        done(job, out.results[static_cast<std::size_t>(n)]);
      }
    }
  };
  std::vector<std::thread> pool;
  for (int j = 0; j < out.jobs; ++j) pool.emplace_back(worker);
  for (std::thread& t : pool) t.join();
  out.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  return out;
}

}  // namespace gpa::eval
