// Bytes as lowercase hexadecimal, two digits a byte ("fd09..."), for the MAVLink tests.
#pragma once

#include <cstdint>
#include <cstdio>
#include <span>
#include <string>

namespace gpa::test {

inline std::string toHex(std::span<const std::uint8_t> bytes) {
  std::string s;
  char b[3];
  for (std::uint8_t x : bytes) {
    std::snprintf(b, sizeof b, "%02x", x);
    s += b;
  }
  return s;
}

}  // namespace gpa::test
