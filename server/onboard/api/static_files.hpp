// The console's files over HTTP: which file of web/ a request target names, and its MIME type.
// Pure (the filesystem is read, never written): the Beast server asks, then streams the file.
// A target resolves only to a regular file inside the web root, after percent-decoding, with the
// query string dropped and "/" meaning index.html; "..", NUL bytes, backslashes, bad escapes and
// anything whose real path (symlinks followed) leaves the root are refused with the reason.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace gpa::api {

struct StaticFile {
  std::filesystem::path path;  // canonical, inside the root
  std::string error;           // empty when found
  int status = 200;            // 200, or 400 (malformed target) / 403 (outside the root) / 404
};

StaticFile resolveStaticFile(const std::filesystem::path& web_root, std::string_view target);

// "text/html; charset=utf-8", "text/javascript; charset=utf-8", ... by extension;
// application/octet-stream for the rest.
std::string_view mimeType(const std::filesystem::path& file);

}  // namespace gpa::api
