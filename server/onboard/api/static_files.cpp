#include "server/onboard/api/static_files.hpp"

#include <algorithm>
#include <cctype>
#include <system_error>
#include <utility>

namespace gpa::api {
namespace {

namespace fs = std::filesystem;

int hexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

StaticFile refused(int status, std::string why) {
  StaticFile f;
  f.status = status;
  f.error = std::move(why);
  return f;
}

// Whether `p` lies in `root` (both canonical): root is a prefix of p, element by element.
bool inside(const fs::path& root, const fs::path& p) {
  auto r = root.begin(), q = p.begin();
  for (; r != root.end(); ++r, ++q) {
    if (q == p.end() || *r != *q) return false;
  }
  return true;
}

}  // namespace

StaticFile resolveStaticFile(const fs::path& web_root, std::string_view target) {
  if (target.empty() || target.front() != '/') return refused(400, "target must start with /");
  target = target.substr(0, target.find_first_of("?#"));
  std::string path;
  path.reserve(target.size());
  for (std::size_t i = 0; i < target.size(); ++i) {
    char c = target[i];
    if (c == '%') {
      const int hi = i + 2 < target.size() ? hexValue(target[i + 1]) : -1;
      const int lo = hi >= 0 ? hexValue(target[i + 2]) : -1;
      if (lo < 0) return refused(400, "bad percent escape in the target");
      c = static_cast<char>(hi * 16 + lo);
      i += 2;
    }
    if (c == '\0') return refused(400, "NUL byte in the target");
    if (c == '\\') return refused(400, "backslash in the target");
    path.push_back(c);
  }
  // No segment may be "..": refused even where it would stay inside the root.
  for (std::size_t start = 0; start <= path.size();) {
    const std::size_t end = std::min(path.find('/', start), path.size());
    if (path.compare(start, end - start, "..") == 0) return refused(403, "\"..\" in the target");
    start = end + 1;
  }
  if (path.back() == '/') path += "index.html";
  std::error_code ec;
  const fs::path root = fs::canonical(web_root, ec);
  if (ec) return refused(404, "no web root at " + web_root.string());
  const fs::path file = fs::weakly_canonical(root / fs::path(path).relative_path(), ec);
  if (ec || !inside(root, file)) return refused(403, "outside the web root");
  if (!fs::is_regular_file(file, ec)) return refused(404, "no file " + path);
  StaticFile f;
  f.path = file;
  return f;
}

std::string_view mimeType(const fs::path& file) {
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (ext == ".html" || ext == ".htm") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".jpg" || ext == ".jpeg") return "image/jpeg";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".wasm") return "application/wasm";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  if (ext == ".woff2") return "font/woff2";
  return "application/octet-stream";
}

}  // namespace gpa::api
