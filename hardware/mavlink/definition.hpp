// Internal to gpa_mavlink: the messages' definitions (messages.cpp) as the codec (codec.cpp) uses
// them. Each field is what the XML says (MAVLink type, name, array length, extension or not) and
// how it is copied between its struct and the wire; each message has its fields in XML order, its
// wire order with each field's offset, and what messageInfo() tells, all derived in messages.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "hardware/mavlink/messages.hpp"

namespace gpa::mavlink::detail {

struct FieldDef {
  const char* type =
      "";  // the base type: "uint8_t" (also for uint8_t_mavlink_version), "char", ...
  std::string name;
  std::uint8_t element_size = 0;  // bytes of one element
  std::uint8_t array_length = 0;  // 0: a single value
  bool extension = false;
  // The whole field between the message (the struct, type-erased) and its bytes on the wire,
  // little-endian. put throws std::invalid_argument when the value does not fit (a text too long).
  void (*put)(const void* message, std::uint8_t* wire) = nullptr;
  void (*get)(void* message, const std::uint8_t* wire) = nullptr;
  std::size_t size() const { return std::size_t{element_size} * (array_length ? array_length : 1); }
};

struct WireField {
  std::size_t field;   // index into Definition::fields
  std::size_t offset;  // in the payload
};

struct Definition {
  MessageInfo info;
  std::vector<FieldDef> fields;  // XML order: base fields, then extension fields
  std::vector<WireField> wire;   // wire order
  Message (*make)() = nullptr;   // a default message of this type
};

// nullptr when the id is not one of ours.
const Definition* definition(std::uint32_t id);
// The definition of the message's type.
const Definition& definition(const Message& message);

// Little-endian unsigned integers of n bytes.
inline void storeLE(std::uint64_t value, std::size_t n, std::uint8_t* out) {
  for (std::size_t i = 0; i < n; ++i) out[i] = static_cast<std::uint8_t>(value >> (8 * i));
}
inline std::uint64_t loadLE(const std::uint8_t* in, std::size_t n) {
  std::uint64_t value = 0;
  for (std::size_t i = 0; i < n; ++i) value |= std::uint64_t{in[i]} << (8 * i);
  return value;
}

}  // namespace gpa::mavlink::detail
