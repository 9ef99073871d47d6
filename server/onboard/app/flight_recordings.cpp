#include "server/onboard/app/flight_recordings.hpp"

#include <cctype>
#include <ctime>
#include <system_error>
#include <utility>

namespace gpa::app {

std::string utcText(std::uint64_t ns, const char* format) {
  const std::time_t s = static_cast<std::time_t>(ns / 1'000'000'000ull);
  std::tm tm{};
  gmtime_r(&s, &tm);
  char buf[64];
  if (std::strftime(buf, sizeof buf, format, &tm) == 0) return {};
  return buf;
}

namespace {

std::string safeName(const std::string& s) {
  std::string out;
  for (char c : s)
    out.push_back(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_' ? c : '_');
  return out.empty() ? "flight" : out;
}

}  // namespace

FlightRecordings::FlightRecordings(std::filesystem::path dir, record::RecordingOptions options,
                                   std::function<void(const std::string&)> notice)
    : dir_(std::move(dir)), options_(std::move(options)), notice_(std::move(notice)) {}

FlightRecordings::~FlightRecordings() {
  end({});
  std::vector<std::thread> closing;
  {
    std::lock_guard lock(mutex_);
    closing.swap(closing_);
  }
  for (std::thread& t : closing) t.join();
}

std::size_t FlightRecordings::addChannel(record::RecordingChannel channel,
                                         std::optional<std::string> latched) {
  std::lock_guard lock(mutex_);
  if (latched) channel.metadata["latched"] = "true";  // (a replay serves it latched)
  channels_.push_back(std::move(channel));
  is_latched_.push_back(latched.has_value());
  latched_.push_back(std::move(latched));
  return channels_.size() - 1;
}

void FlightRecordings::record(std::size_t channel, std::uint64_t log_time_ns,
                              const std::string& payload) {
  const bool latched = channel < is_latched_.size() && is_latched_[channel];
  if (!active() && !latched) return;
  std::shared_ptr<record::Recording> r;
  {
    std::lock_guard lock(mutex_);
    r = current_;
    if (latched) latched_[channel] = payload;
  }
  if (r) r->record(channel, log_time_ns, payload);
}

void FlightRecordings::begin(int flight, const std::string& scenario, std::uint64_t started_at_ns,
                             std::vector<mcap::Metadata> metadata,
                             std::vector<mcap::Attachment> attachments) {
  end({});
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  if (ec)
    throw mcap::McapError(dir_.string() + ": cannot create the recordings folder: " + ec.message());
  std::string file = utcText(started_at_ns, "%Y%m%d-%H%M%S") + "-" + safeName(scenario) +
                     "-flight" + std::to_string(flight);
  for (int n = 2; std::filesystem::exists(dir_ / (file + ".mcap")); ++n)
    file = file.substr(0, file.rfind("-flight")) + "-flight" + std::to_string(flight) + "-" +
           std::to_string(n);
  file += ".mcap";
  std::vector<record::RecordingChannel> channels;
  std::vector<std::optional<std::string>> latched;
  {
    std::lock_guard lock(mutex_);
    channels = channels_;
    latched = latched_;
  }
  auto r = std::make_shared<record::Recording>(dir_ / file, options_, channels, notice_);
  for (mcap::Attachment& a : attachments) {
    a.log_time = started_at_ns;
    r->attach(std::move(a));
  }
  for (mcap::Metadata& m : metadata) r->addMetadata(std::move(m));
  for (std::size_t i = 0; i < latched.size(); ++i)
    if (latched[i]) r->record(i, started_at_ns, *latched[i]);
  RecordingInfo info;
  info.file = file;
  info.flight = flight;
  info.scenario = scenario;
  info.started_at_ns = started_at_ns;
  info.active = true;
  info.stats = r->stats();
  std::lock_guard lock(mutex_);
  current_ = std::move(r);
  list_.push_back(std::move(info));
  current_index_ = list_.size() - 1;
  active_ = true;
}

void FlightRecordings::end(std::vector<mcap::Metadata> metadata) {
  std::shared_ptr<record::Recording> r;
  std::size_t index = 0;
  {
    std::lock_guard lock(mutex_);
    if (!current_) return;
    r = std::move(current_);
    current_.reset();
    index = current_index_;
    active_ = false;
  }
  for (mcap::Metadata& m : metadata) r->addMetadata(std::move(m));
  std::thread closer([this, r, index] {
    const record::RecordingStats s = r->close();
    std::string file;
    {
      std::lock_guard lock(mutex_);
      list_[index].stats = s;
      list_[index].active = false;
      file = list_[index].file;
    }
    if (!notice_) return;
    std::string message = "recording saved: " + file + " (" + std::to_string(s.messages) +
                          " messages, " + std::to_string(s.bytes / 1024) + " KiB";
    if (s.dropped) message += ", " + std::to_string(s.dropped) + " dropped";
    message += ")";
    if (!s.error.empty()) message = "recording " + file + " incomplete: " + s.error;
    notice_(message);
  });
  std::lock_guard lock(mutex_);
  closing_.push_back(std::move(closer));
}

std::vector<RecordingInfo> FlightRecordings::list() const {
  std::lock_guard lock(mutex_);
  std::vector<RecordingInfo> out = list_;
  if (current_ && current_index_ < out.size()) out[current_index_].stats = current_->stats();
  return out;
}

std::optional<std::filesystem::path> FlightRecordings::find(const std::string& file) const {
  std::lock_guard lock(mutex_);
  for (const RecordingInfo& i : list_)
    if (i.file == file) return dir_ / file;
  return std::nullopt;
}

}  // namespace gpa::app
