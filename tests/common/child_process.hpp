// A program run as a child process for a test: its stdout goes to a file (so it never blocks on a
// reader), which waitFor() reads line by line to wait for what it prints; the test kills it with
// any signal (SIGKILL plays a crash), and so does the destructor if it still runs.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace gpa::test {

class ChildProcess {
 public:
  // Starts `program` with `args`, its stdout into `stdout_file` (stderr inherited); pid() < 0
  // when it could not start.
  ChildProcess(const std::string& program, const std::vector<std::string>& args,
               std::filesystem::path stdout_file)
      : stdout_file_(std::move(stdout_file)) {
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, stdout_file_.c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    std::vector<std::string> all = {program};
    all.insert(all.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : all) argv.push_back(a.data());
    argv.push_back(nullptr);
    if (posix_spawn(&pid_, program.c_str(), &actions, nullptr, argv.data(), environ) != 0)
      pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ~ChildProcess() { kill(SIGKILL); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  pid_t pid() const { return pid_; }
  const std::string& output() const { return output_; }  // the lines read so far

  // Reads its stdout until `pattern` matches a line and returns the match (valid until the next
  // call); none when the time passes first.
  std::optional<std::smatch> waitFor(const std::regex& pattern, std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    while (true) {
      std::ifstream in(stdout_file_, std::ios::binary);
      in.seekg(static_cast<std::streamoff>(read_));
      std::string more((std::istreambuf_iterator<char>(in)), {});
      read_ += more.size();
      buffer_ += more;
      for (std::size_t nl; (nl = buffer_.find('\n')) != std::string::npos;) {
        line_ = buffer_.substr(0, nl);
        buffer_.erase(0, nl + 1);
        output_ += line_ + "\n";
        std::smatch m;
        if (std::regex_search(line_, m, pattern)) return m;
      }
      if (std::chrono::steady_clock::now() >= end) return std::nullopt;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  }

  // Sends `signal` and waits for the exit; its wait status (-1 if it is not running).
  int kill(int signal) {
    if (pid_ <= 0) return -1;
    ::kill(pid_, signal);
    int status = 0;
    waitpid(pid_, &status, 0);
    pid_ = -1;
    return status;
  }

 private:
  std::filesystem::path stdout_file_;
  pid_t pid_ = -1;
  std::size_t read_ = 0;
  std::string buffer_, line_, output_;
};

}  // namespace gpa::test
