// The messages of messages.hpp: each one's definition, written once as the MAVLink XML lists its
// fields, and what the serialisation derives from it: the wire order, the payload lengths and
// CRC_EXTRA. Hand-written from the MAVLink serialisation specification, because no MAVLink library
// is packaged for Debian or npm.
#include "hardware/mavlink/messages.hpp"

#include <algorithm>
#include <bit>
#include <cstring>
#include <numeric>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hardware/mavlink/codec.hpp"
#include "hardware/mavlink/definition.hpp"

namespace gpa::mavlink {
namespace detail {
namespace {

// The MAVLink type of a C++ type (nullptr: none). uint8_t_mavlink_version is a uint8_t here: the
// serialisation (and CRC_EXTRA) know only the base type.
template <class T>
constexpr const char* mavType() {
  if constexpr (std::is_same_v<T, char>) return "char";
  if constexpr (std::is_same_v<T, std::uint8_t>) return "uint8_t";
  if constexpr (std::is_same_v<T, std::int8_t>) return "int8_t";
  if constexpr (std::is_same_v<T, std::uint16_t>) return "uint16_t";
  if constexpr (std::is_same_v<T, std::int16_t>) return "int16_t";
  if constexpr (std::is_same_v<T, std::uint32_t>) return "uint32_t";
  if constexpr (std::is_same_v<T, std::int32_t>) return "int32_t";
  if constexpr (std::is_same_v<T, std::uint64_t>) return "uint64_t";
  if constexpr (std::is_same_v<T, std::int64_t>) return "int64_t";
  if constexpr (std::is_same_v<T, float>) return "float";
  if constexpr (std::is_same_v<T, double>) return "double";
  return nullptr;
}

// One value on the wire: its bytes, little-endian (std::bit_cast: no type punning).
template <std::size_t N>
struct Bits;
template <>
struct Bits<1> {
  using type = std::uint8_t;
};
template <>
struct Bits<2> {
  using type = std::uint16_t;
};
template <>
struct Bits<4> {
  using type = std::uint32_t;
};
template <>
struct Bits<8> {
  using type = std::uint64_t;
};
template <class T>
void putValue(T value, std::uint8_t* wire) {
  storeLE(std::bit_cast<typename Bits<sizeof(T)>::type>(value), sizeof(T), wire);
}
template <class T>
T getValue(const std::uint8_t* wire) {
  using U = typename Bits<sizeof(T)>::type;
  return std::bit_cast<T>(static_cast<U>(loadLE(wire, sizeof(T))));
}

template <class>
struct MemberOf;
template <class C, class V>
struct MemberOf<V C::*> {
  using Class = C;
  using Value = V;
};
template <auto M>
using ClassOf = typename MemberOf<decltype(M)>::Class;
template <auto M>
using ValueOf = typename MemberOf<decltype(M)>::Value;

template <class>
constexpr bool kIsArray = false;
template <class E, std::size_t N>
constexpr bool kIsArray<std::array<E, N>> = true;

// A field that is one member: a number, or an array of numbers (a std::array).
template <auto M>
FieldDef field(std::string name) {
  using C = ClassOf<M>;
  using V = ValueOf<M>;
  if constexpr (kIsArray<V>) {
    using E = typename V::value_type;
    static_assert(mavType<E>() != nullptr, "not a MAVLink type");
    return {mavType<E>(),
            std::move(name),
            sizeof(E),
            std::tuple_size_v<V>,
            false,
            [](const void* m, std::uint8_t* wire) {
              const V& a = static_cast<const C*>(m)->*M;
              for (std::size_t i = 0; i < a.size(); ++i) putValue(a[i], wire + i * sizeof(E));
            },
            [](void* m, const std::uint8_t* wire) {
              V& a = static_cast<C*>(m)->*M;
              for (std::size_t i = 0; i < a.size(); ++i) a[i] = getValue<E>(wire + i * sizeof(E));
            }};
  } else {
    static_assert(mavType<V>() != nullptr, "not a MAVLink type");
    return {mavType<V>(),
            std::move(name),
            sizeof(V),
            0,
            false,
            [](const void* m, std::uint8_t* wire) { putValue(static_cast<const C*>(m)->*M, wire); },
            [](void* m, const std::uint8_t* wire) { static_cast<C*>(m)->*M = getValue<V>(wire); }};
  }
}

// A field of its own in the XML that the struct keeps as element I of an array member
// (RC_CHANNELS' chan1_raw ... chan18_raw).
template <auto M, std::size_t I>
FieldDef element(std::string name) {
  using C = ClassOf<M>;
  using E = typename ValueOf<M>::value_type;
  static_assert(mavType<E>() != nullptr, "not a MAVLink type");
  return {
      mavType<E>(),
      std::move(name),
      sizeof(E),
      0,
      false,
      [](const void* m, std::uint8_t* wire) { putValue((static_cast<const C*>(m)->*M)[I], wire); },
      [](void* m, const std::uint8_t* wire) { (static_cast<C*>(m)->*M)[I] = getValue<E>(wire); }};
}
template <auto M, std::size_t... I>
std::vector<FieldDef> elements(const std::string& prefix, const std::string& suffix,
                               std::index_sequence<I...>) {
  return {element<M, I>(prefix + std::to_string(I + 1) + suffix)...};
}

// A char[N] field kept as a std::string: at most N characters, NUL-padded on the wire (no NUL when
// full); read up to the first NUL.
template <auto M, std::size_t N>
FieldDef text(std::string name) {
  using C = ClassOf<M>;
  static_assert(std::is_same_v<ValueOf<M>, std::string>);
  return {"char",
          std::move(name),
          1,
          N,
          false,
          [](const void* m, std::uint8_t* wire) {
            const std::string& s = static_cast<const C*>(m)->*M;
            if (s.size() > N) {
              throw std::invalid_argument("text of " + std::to_string(s.size()) +
                                          " characters, at most " + std::to_string(N));
            }
            std::memcpy(wire, s.data(), s.size());
            std::fill(wire + s.size(), wire + N, std::uint8_t{0});
          },
          [](void* m, const std::uint8_t* wire) {
            const auto* c = reinterpret_cast<const char*>(wire);
            (static_cast<C*>(m)->*M).assign(c, std::find(c, c + N, '\0'));
          }};
}

// A message as its XML lists it: the base fields, then those after <extensions/>.
struct Spec {
  std::vector<FieldDef> base, extensions = {};
};

Spec describe(std::type_identity<Heartbeat>) {
  using M = Heartbeat;
  return {{field<&M::type>("type"), field<&M::autopilot>("autopilot"),
           field<&M::base_mode>("base_mode"), field<&M::custom_mode>("custom_mode"),
           field<&M::system_status>("system_status"),
           field<&M::mavlink_version>("mavlink_version")}};
}

Spec describe(std::type_identity<SysStatus>) {
  using M = SysStatus;
  return {{field<&M::onboard_control_sensors_present>("onboard_control_sensors_present"),
           field<&M::onboard_control_sensors_enabled>("onboard_control_sensors_enabled"),
           field<&M::onboard_control_sensors_health>("onboard_control_sensors_health"),
           field<&M::load>("load"), field<&M::voltage_battery>("voltage_battery"),
           field<&M::current_battery>("current_battery"),
           field<&M::battery_remaining>("battery_remaining"),
           field<&M::drop_rate_comm>("drop_rate_comm"), field<&M::errors_comm>("errors_comm"),
           field<&M::errors_count1>("errors_count1"), field<&M::errors_count2>("errors_count2"),
           field<&M::errors_count3>("errors_count3"), field<&M::errors_count4>("errors_count4")},
          {field<&M::onboard_control_sensors_present_extended>(
               "onboard_control_sensors_present_extended"),
           field<&M::onboard_control_sensors_enabled_extended>(
               "onboard_control_sensors_enabled_extended"),
           field<&M::onboard_control_sensors_health_extended>(
               "onboard_control_sensors_health_extended")}};
}

Spec describe(std::type_identity<StatusText>) {
  using M = StatusText;
  return {{field<&M::severity>("severity"), text<&M::text, 50>("text")},
          {field<&M::id>("id"), field<&M::chunk_seq>("chunk_seq")}};
}

Spec describe(std::type_identity<CommandLong>) {
  using M = CommandLong;
  return {{field<&M::target_system>("target_system"),
           field<&M::target_component>("target_component"), field<&M::command>("command"),
           field<&M::confirmation>("confirmation"), field<&M::param1>("param1"),
           field<&M::param2>("param2"), field<&M::param3>("param3"), field<&M::param4>("param4"),
           field<&M::param5>("param5"), field<&M::param6>("param6"), field<&M::param7>("param7")}};
}

Spec describe(std::type_identity<CommandAck>) {
  using M = CommandAck;
  return {
      {field<&M::command>("command"), field<&M::result>("result")},
      {field<&M::progress>("progress"), field<&M::result_param2>("result_param2"),
       field<&M::target_system>("target_system"), field<&M::target_component>("target_component")}};
}

// SET_POSITION_TARGET_LOCAL_NED and POSITION_TARGET_LOCAL_NED share their setpoint fields.
template <class M>
std::vector<FieldDef> setpointFields() {
  return {field<&M::x>("x"),
          field<&M::y>("y"),
          field<&M::z>("z"),
          field<&M::vx>("vx"),
          field<&M::vy>("vy"),
          field<&M::vz>("vz"),
          field<&M::afx>("afx"),
          field<&M::afy>("afy"),
          field<&M::afz>("afz"),
          field<&M::yaw>("yaw"),
          field<&M::yaw_rate>("yaw_rate")};
}

Spec describe(std::type_identity<SetPositionTargetLocalNed>) {
  using M = SetPositionTargetLocalNed;
  Spec spec{{field<&M::time_boot_ms>("time_boot_ms"), field<&M::target_system>("target_system"),
             field<&M::target_component>("target_component"),
             field<&M::coordinate_frame>("coordinate_frame"), field<&M::type_mask>("type_mask")}};
  for (auto& f : setpointFields<M>()) spec.base.push_back(std::move(f));
  return spec;
}

Spec describe(std::type_identity<PositionTargetLocalNed>) {
  using M = PositionTargetLocalNed;
  Spec spec{{field<&M::time_boot_ms>("time_boot_ms"),
             field<&M::coordinate_frame>("coordinate_frame"), field<&M::type_mask>("type_mask")}};
  for (auto& f : setpointFields<M>()) spec.base.push_back(std::move(f));
  return spec;
}

Spec describe(std::type_identity<LocalPositionNed>) {
  using M = LocalPositionNed;
  return {{field<&M::time_boot_ms>("time_boot_ms"), field<&M::x>("x"), field<&M::y>("y"),
           field<&M::z>("z"), field<&M::vx>("vx"), field<&M::vy>("vy"), field<&M::vz>("vz")}};
}

Spec describe(std::type_identity<AttitudeQuaternion>) {
  using M = AttitudeQuaternion;
  return {{field<&M::time_boot_ms>("time_boot_ms"), field<&M::q1>("q1"), field<&M::q2>("q2"),
           field<&M::q3>("q3"), field<&M::q4>("q4"), field<&M::rollspeed>("rollspeed"),
           field<&M::pitchspeed>("pitchspeed"), field<&M::yawspeed>("yawspeed")},
          {field<&M::repr_offset_q>("repr_offset_q")}};
}

Spec describe(std::type_identity<Odometry>) {
  using M = Odometry;
  return {
      {field<&M::time_usec>("time_usec"), field<&M::frame_id>("frame_id"),
       field<&M::child_frame_id>("child_frame_id"), field<&M::x>("x"), field<&M::y>("y"),
       field<&M::z>("z"), field<&M::q>("q"), field<&M::vx>("vx"), field<&M::vy>("vy"),
       field<&M::vz>("vz"), field<&M::rollspeed>("rollspeed"), field<&M::pitchspeed>("pitchspeed"),
       field<&M::yawspeed>("yawspeed"), field<&M::pose_covariance>("pose_covariance"),
       field<&M::velocity_covariance>("velocity_covariance")},
      {field<&M::reset_counter>("reset_counter"), field<&M::estimator_type>("estimator_type"),
       field<&M::quality>("quality")}};
}

Spec describe(std::type_identity<RcChannels>) {
  using M = RcChannels;
  Spec spec{{field<&M::time_boot_ms>("time_boot_ms"), field<&M::chancount>("chancount")}};
  for (auto& f : elements<&M::chan>(
           "chan", "_raw", std::make_index_sequence<std::tuple_size_v<decltype(M::chan)>>{}))
    spec.base.push_back(std::move(f));
  spec.base.push_back(field<&M::rssi>("rssi"));
  return spec;
}

Spec describe(std::type_identity<ExtendedSysState>) {
  using M = ExtendedSysState;
  return {{field<&M::vtol_state>("vtol_state"), field<&M::landed_state>("landed_state")}};
}

// What the serialisation specification derives from a definition.
template <class T>
Definition derive() {
  Spec spec = describe(std::type_identity<T>{});
  Definition d;
  d.make = [] { return Message{T{}}; };
  const std::size_t base_count = spec.base.size();
  d.fields = std::move(spec.base);
  for (auto& f : spec.extensions) {
    f.extension = true;
    d.fields.push_back(std::move(f));
  }
  // The wire order: the base fields sorted by the size of their type (of one element, for an
  // array), largest first, fields of equal size in XML order; then the extensions, in XML order.
  std::vector<std::size_t> order(d.fields.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(base_count),
                   [&](std::size_t a, std::size_t b) {
                     return d.fields[a].element_size > d.fields[b].element_size;
                   });
  std::size_t length = 0, base_length = 0;
  for (std::size_t i : order) {
    d.wire.push_back({i, length});
    length += d.fields[i].size();
    if (!d.fields[i].extension) base_length = length;
  }
  if (length > 255) throw std::logic_error(std::string(T::kName) + ": payload over 255 bytes");
  // CRC_EXTRA: the CRC of "NAME " and, for each base field in wire order, "type name " and, for an
  // array, its length as one byte; its two bytes xor-ed.
  std::uint16_t crc = 0xFFFF;
  const auto word = [&crc](std::string_view s) {
    for (char c : s) crc = crcAccumulate(static_cast<std::uint8_t>(c), crc);
    crc = crcAccumulate(' ', crc);
  };
  word(T::kName);
  for (std::size_t k = 0; k < base_count; ++k) {
    const FieldDef& f = d.fields[d.wire[k].field];
    word(f.type);
    word(f.name);
    if (f.array_length) crc = crcAccumulate(f.array_length, crc);
  }
  d.info = {T::kId, T::kName, static_cast<std::uint8_t>((crc & 0xFF) ^ (crc >> 8)),
            static_cast<std::uint8_t>(base_length), static_cast<std::uint8_t>(length)};
  return d;
}

template <class... T>
std::vector<Definition> deriveAll(std::type_identity<std::variant<T...>>) {
  return {derive<T>()...};
}

// In the order of Message's alternatives.
const std::vector<Definition>& registry() {
  static const std::vector<Definition> all = deriveAll(std::type_identity<Message>{});
  return all;
}

}  // namespace

const Definition* definition(std::uint32_t id) {
  for (const Definition& d : registry())
    if (d.info.id == id) return &d;
  return nullptr;
}

const Definition& definition(const Message& message) { return registry()[message.index()]; }

}  // namespace detail

std::uint32_t messageId(const Message& m) {
  return std::visit([](const auto& message) { return std::decay_t<decltype(message)>::kId; }, m);
}

const char* messageName(std::uint32_t id) {
  const detail::Definition* d = detail::definition(id);
  return d ? d->info.name : nullptr;
}

const MessageInfo* messageInfo(std::uint32_t id) {
  const detail::Definition* d = detail::definition(id);
  return d ? &d->info : nullptr;
}

}  // namespace gpa::mavlink
