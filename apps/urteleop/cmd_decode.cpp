// `urteleop decode realtime|primary|rtde FILE [--json]`: decodes a file of concatenated packets
// (a capture of one stream). A malformed packet is reported with its index and offset and
// skipped by its length field (or, when the length itself is implausible, by scanning to the
// next plausible header); the rest is still decoded and the exit status is 1.
//
// Everything streams: the file goes through the framer's fixed buffer one chunk at a time and
// each packet is printed (text or one JSON array element) before the next is read, so memory
// stays bounded whatever the size of the capture.

#include "command.hpp"

#include "urteleop/ur/primary.hpp"
#include "urteleop/ur/realtime.hpp"
#include "urteleop/ur/rtde.hpp"
#include "urteleop/ur/stream_framer.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace urteleop::app {
namespace {

using Json = nlohmann::ordered_json;

struct DecodeOptions {
  std::string file{};
  bool json{false};
};

template <typename T, std::size_t N>
Json json_array(const std::array<T, N>& values) {
  Json out = Json::array();
  for (const T& v : values) {
    if constexpr (std::is_enum_v<T>) {
      out.push_back(static_cast<std::int64_t>(v));
    } else {
      out.push_back(v);
    }
  }
  return out;
}

std::string numbers(const double* values, std::size_t n, double scale, int decimals) {
  std::string out;
  char buffer[48];
  for (std::size_t i = 0; i < n; ++i) {
    std::snprintf(buffer, sizeof buffer, "%*.*f", decimals + 6, decimals, values[i] * scale);
    out += buffer;
  }
  return out;
}

std::string pose_text(const std::array<double, 6>& pose) {
  return "xyz [mm]" + numbers(pose.data(), 3, 1000.0, 2) + "   rot [rad]" + numbers(pose.data() + 3, 3, 1.0, 4);
}

std::string joints_deg(const std::array<double, 6>& q) { return numbers(q.data(), 6, kDegPerRad, 3); }

// Writes `{"packets": [...]}` one element at a time, laid out exactly as dump(2) of the whole
// document would be (the format decode always printed), without ever holding the document.
class JsonPacketStream {
 public:
  explicit JsonPacketStream(std::FILE* out) : out_{out} {}

  void write(const Json& packet) {
    put(count_ == 0 ? "{\n  \"packets\": [\n" : ",\n");
    ++count_;
    // Invalid UTF-8 in a robot's text becomes U+FFFD rather than aborting a long decode.
    const std::string text = packet.dump(2, ' ', false, Json::error_handler_t::replace);
    // Nest the element two levels deep; JSON strings hold no raw newline, so every '\n' is
    // layout.
    std::string_view rest = text;
    for (;;) {
      put(kElementIndent);
      const std::size_t newline = rest.find('\n');
      if (newline == std::string_view::npos) break;
      put(rest.substr(0, newline + 1));
      rest.remove_prefix(newline + 1);
    }
    put(rest);
  }

  void finish() { put(count_ == 0 ? "{\n  \"packets\": []\n}\n" : "\n  ]\n}\n"); }

 private:
  static constexpr std::string_view kElementIndent = "    ";
  void put(std::string_view s) { std::fwrite(s.data(), 1, s.size(), out_); }

  std::FILE* out_;
  std::size_t count_{0};
};

struct Report {
  std::unique_ptr<JsonPacketStream> json{};  // null for text output
  int errors{0};

  void packet(const Json& j) { json->write(j); }

  void error(std::size_t index, std::size_t packet_offset, const ur::WireError& e, bool absolute) {
    const std::size_t at = absolute ? e.offset : packet_offset + e.offset;
    // Everything decoded before the bad packet is out before the message about it.
    std::fflush(stdout);
    std::fprintf(stderr, "urteleop decode: packet %zu at offset %zu: %.*s (byte %zu)\n", index, packet_offset,
                 static_cast<int>(e.what.size()), e.what.data(), at);
    if (json) {
      json->write(
          Json{{"index", index}, {"offset", packet_offset}, {"error", std::string(e.what)}, {"error_offset", at}});
    }
    ++errors;
  }
};

struct CloseFile {
  void operator()(std::FILE* f) const { std::fclose(f); }
};

// An open capture file and its name for messages.
struct Capture {
  std::FILE* file;
  std::string path;
};

// Walks the file packet by packet through the same framer the live clients use, reading it in
// chunks straight into the framer's fixed buffer: nothing but that buffer holds file bytes.
// Throws (after the packets before it were handed out) when the file cannot be read.
template <typename OnPacket>
void for_each_packet(const Capture& capture, ur::StreamFramer::Protocol protocol, Report& report,
                     OnPacket&& on_packet) {
  auto framer = std::make_unique<ur::StreamFramer>(protocol);
  bool at_end = false;
  // Set while a resync ran out of buffered bytes: the next chunk may continue the same garbage,
  // which is still the one error already reported, so the result does not depend on chunking.
  bool resyncing = false;
  std::size_t index = 0;
  for (;;) {
    if (std::ferror(stdout)) return;  // the output is gone; the caller reports it
    const ur::FramerOutput out = framer->next();
    if (out.event == ur::FramerEvent::packet) {
      resyncing = false;
      on_packet(index++, out.stream_offset, out.packet);
      continue;
    }
    if (out.event == ur::FramerEvent::error) {
      if (!resyncing) report.error(index++, out.stream_offset, out.error, true);
      framer->resync();
      resyncing = framer->buffered() < framer->length_field_size();
      continue;
    }
    if (!at_end) {
      const ur::MutableBytes area = framer->write_area();
      const std::size_t n = std::fread(area.data(), 1, area.size(), capture.file);
      framer->commit(n);
      if (n < area.size()) {
        if (std::ferror(capture.file)) {
          throw std::runtime_error("cannot read '" + capture.path + "' at byte " +
                                   std::to_string(framer->stream_offset() + framer->buffered()) + ": " +
                                   std::strerror(errno));
        }
        at_end = true;
      }
      continue;
    }
    if (framer->buffered() > 0) {
      report.error(index, framer->stream_offset(), {"truncated packet at the end of the file", framer->stream_offset()},
                   true);
    }
    return;
  }
}

// ---- realtime ----------------------------------------------------------------------------

// A packet's fields as ur::visit_fields walks them, named as it names them; reserved fields are
// left out, and a mode comes with its name beside it ("robot_mode_name").
struct RealtimeJsonFields {
  std::vector<std::pair<std::string, Json>> fields;

  void number(std::string_view name, double x) { fields.emplace_back(name, x); }
  template <std::size_t N>
  void numbers(std::string_view name, const std::array<double, N>& xs) {
    fields.emplace_back(name, json_array(xs));
  }
  template <typename T>
  void reserved(std::string_view, const T&) {}
  void bits(std::string_view name, std::uint64_t x, std::string_view) { fields.emplace_back(name, x); }
  template <typename Enum>
  void mode(std::string_view name, Enum m, std::string_view) {
    fields.emplace_back(name, static_cast<int>(m));
    fields.emplace_back(std::string(name) + "_name", std::string(ur::to_string(m)));
  }
  template <typename Enum>
  void modes(std::string_view name, const std::array<Enum, 6>& ms, std::string_view) {
    fields.emplace_back(name, json_array(ms));
  }

  // Moves field `name` to just before field `before` (to the end when there is none).
  void move_before(std::string_view name, std::string_view before) {
    const auto is = [](std::string_view n) { return [n](const auto& f) { return f.first == n; }; };
    const auto from = std::find_if(fields.begin(), fields.end(), is(name));
    if (from == fields.end()) return;
    auto field = std::move(*from);
    fields.erase(from);
    fields.insert(std::find_if(fields.begin(), fields.end(), is(before)), std::move(field));
  }
};

Json realtime_json(const ur::RealtimeState& s, std::size_t length) {
  RealtimeJsonFields walk;
  ur::visit_fields(s, s.layout, walk);
  // decode --json has always given every layout the 3.x order: the TCP force after the TCP
  // speed, the tool accelerometer after the joint modes (before the safety mode).
  if (s.layout <= ur::RealtimeLayout::v1_8) walk.move_before("tcp_force", "digital_input_bits");
  walk.move_before("tool_accelerometer", "safety_mode");
  Json j{{"length", length}, {"version", std::string(ur::to_string(s.layout))}};
  for (auto& [name, value] : walk.fields) j[name] = std::move(value);
  return j;
}

void print_realtime(std::size_t index, std::size_t offset, const ur::RealtimeState& s) {
  std::printf("packet %zu  offset %zu  realtime %.*s (%zu bytes)  t = %.3f s\n", index, offset,
              static_cast<int>(ur::to_string(s.layout).size()), ur::to_string(s.layout).data(),
              ur::realtime_packet_length(s.layout), s.time_s);
  std::printf("  q actual [deg]   %s\n", joints_deg(s.q_actual).c_str());
  std::printf("  qd actual [deg/s]%s\n", joints_deg(s.qd_actual).c_str());
  std::printf("  TCP pose   %s\n", pose_text(s.tcp_pose_actual).c_str());
  std::printf("  TCP speed  %s\n", pose_text(s.tcp_speed_actual).c_str());
  if (s.layout >= ur::RealtimeLayout::v1_7) {
    std::printf("  robot %s", std::string(ur::to_string(s.robot_mode)).c_str());
    if (s.layout >= ur::RealtimeLayout::v3_0) {
      std::printf("  safety %s  speed scaling %.2f", std::string(ur::to_string(s.safety_mode)).c_str(),
                  s.speed_scaling);
    }
    if (s.layout >= ur::RealtimeLayout::v3_2) {
      std::printf("  program %s", std::string(ur::to_string(s.program_state)).c_str());
    }
    std::printf("\n");
  }
}

int run_realtime(const Capture& capture, Report& report) {
  ur::RealtimeState state;
  for_each_packet(capture, ur::StreamFramer::Protocol::realtime, report,
                  [&](std::size_t index, std::size_t offset, ur::Bytes packet) {
                    if (ur::Status s = ur::decode_realtime(packet, state); !s) {
                      report.error(index, offset, s.error(), false);
                      return;
                    }
                    if (report.json) {
                      report.packet(realtime_json(state, packet.size()));
                    } else {
                      print_realtime(index, offset, state);
                    }
                  });
  return report.errors;
}

// ---- primary -----------------------------------------------------------------------------

// One sub-package's fields as ur::visit_fields walks them: a name that comes again is the next
// element of that array (per-joint values travel joint by joint); reserved fields are left out.
struct PrimaryJsonFields {
  Json j = Json::object();

  template <typename T>
  void operator()(std::string_view name, const T& x) {
    if (name == "reserved") return;
    const std::string key(name);
    Json value;
    if constexpr (requires {
                    x.size();
                    x[0];
                  }) {
      value = json_array(x);
    } else {
      value = x;
    }
    if (!j.contains(key)) {
      j[key] = std::move(value);
      // The robot mode's name beside its number.
      if (name == "robot_mode") {
        j["robot_mode_name"] = std::string(ur::to_string(static_cast<ur::RobotMode>(j[key].template get<int>())));
      }
      return;
    }
    if (!j[key].is_array()) j[key] = Json::array({j[key]});
    j[key].push_back(std::move(value));
  }
};

// Every field of the struct, whatever the packet's generation (fields it lacks read 0), as
// decode --json always printed them: the list walked for the newest layout.
template <typename Data>
Json fields_json(const Data& data) {
  PrimaryJsonFields walk;
  ur::visit_layout(data, ur::PrimaryVersion::v3_5_plus, walk);
  return std::move(walk.j);
}

Json robot_state_json(const ur::RobotStatePacket& s, std::size_t length) {
  Json j{{"type", 16}, {"length", length}, {"version", std::string(ur::to_string(s.version))}};
  ur::visit_sub_packages(s, [&](ur::RobotStateSubtype, std::string_view name, const auto& sub_package) {
    if (sub_package) j[std::string(name)] = fields_json(*sub_package);
  });
  Json sub = Json::array();
  for (std::size_t i = 0; i < s.sub_package_count; ++i) {
    sub.push_back(Json{{"type", s.order[i].subtype}, {"opaque_bytes", s.order[i].opaque_length}});
  }
  j["sub_packages"] = sub;
  return j;
}

Json robot_message_json(const ur::RobotMessage& m, std::size_t length) {
  Json j{{"type", 20},
         {"length", length},
         {"timestamp", m.timestamp},
         {"source", m.source},
         {"message_type", static_cast<int>(m.type)},
         {"message_type_name", std::string(ur::to_string(m.type))}};
  switch (m.type) {
    case ur::RobotMessageType::version:
      j["project_name"] = std::string(m.version.project_name);
      j["major"] = m.version.major;
      j["minor"] = m.version.minor;
      j["bugfix"] = m.version.bugfix;
      j["build"] = m.version.build;
      j["build_date"] = std::string(m.version.build_date);
      break;
    case ur::RobotMessageType::key:
      j["code"] = m.code;
      j["argument"] = m.argument;
      j["title"] = std::string(m.title);
      j["text"] = std::string(m.text);
      break;
    case ur::RobotMessageType::error_code:
      j["code"] = m.code;
      j["argument"] = m.argument;
      j["report_level"] = m.report_level;
      j["data_type"] = m.data_type;
      j["data"] = m.data;
      j["text"] = std::string(m.text);
      break;
    case ur::RobotMessageType::runtime_exception:
      j["line"] = m.line;
      j["column"] = m.column;
      j["text"] = std::string(m.text);
      break;
    case ur::RobotMessageType::text:
      j["text"] = std::string(m.text);
      break;
    default:
      j["payload_bytes"] = m.payload.size();
      break;
  }
  return j;
}

void print_robot_state(std::size_t index, std::size_t offset, const ur::RobotStatePacket& s, std::size_t length) {
  std::printf("packet %zu  offset %zu  ROBOT_STATE (%zu bytes, %zu sub-packages, %s)\n", index, offset, length,
              s.sub_package_count, std::string(ur::to_string(s.version)).c_str());
  if (const auto& m = s.robot_mode_data) {
    std::printf("  robot %s%s%s%s%s  speed fraction %.2f\n",
                std::string(ur::to_string(static_cast<ur::RobotMode>(m->robot_mode))).c_str(),
                m->power_on ? "  power on" : "  power off", m->protective_stopped ? "  PROTECTIVE STOP" : "",
                m->emergency_stopped ? "  EMERGENCY STOP" : "",
                m->program_running ? "  program running" : "  no program", m->target_speed_fraction);
  }
  if (const auto& d = s.joint_data) {
    std::printf("  q actual [deg] %s\n", joints_deg(d->q_actual).c_str());
  }
  if (const auto& c = s.cartesian_info) {
    std::printf("  TCP pose   %s\n", pose_text(c->tcp_pose).c_str());
    std::printf("  TCP offset %s\n", pose_text(c->tcp_offset).c_str());
  }
  if (const auto& k = s.kinematics_info) {
    std::printf("  kinematics DH a [m]%s  d [m]%s\n", numbers(k->dh_a.data(), 6, 1, 4).c_str(),
                numbers(k->dh_d.data(), 6, 1, 4).c_str());
  }
  if (const auto& c = s.configuration_data) {
    std::printf("  configuration: robot type %d, subtype %d, joint limits ±%.4f rad\n", c->robot_type, c->robot_subtype,
                c->joint_max_rad[0]);
  }
  if (const auto& m = s.masterboard_data) {
    std::printf("  masterboard: %.1f °C, %.1f V, %.3f A, safety mode %u\n",
                static_cast<double>(m->masterboard_temperature_C), static_cast<double>(m->robot_voltage_48V),
                static_cast<double>(m->robot_current_A), unsigned{m->safety_mode});
  }
  if (const auto& t = s.tool_communication_info) {
    std::printf("  tool communication: %s, %d baud\n", t->enabled ? "on" : "off", t->baud_rate);
  }
  std::string others;
  for (std::size_t i = 0; i < s.sub_package_count; ++i) {
    const auto& sub = s.order[i];
    if (sub.opaque_length == 0) continue;
    others += " " + std::to_string(sub.subtype) + " (" + std::to_string(sub.opaque_length) + " bytes)";
  }
  if (!others.empty()) std::printf("  kept opaque:%s\n", others.c_str());
}

void print_robot_message(std::size_t index, std::size_t offset, const ur::RobotMessage& m, std::size_t length) {
  std::printf("packet %zu  offset %zu  ROBOT_MESSAGE %s (%zu bytes, source %d)\n", index, offset,
              std::string(ur::to_string(m.type)).c_str(), length, m.source);
  switch (m.type) {
    case ur::RobotMessageType::version:
      std::printf("  %.*s %u.%u.%d.%d built %.*s\n", static_cast<int>(m.version.project_name.size()),
                  m.version.project_name.data(), m.version.major, m.version.minor, m.version.bugfix, m.version.build,
                  static_cast<int>(m.version.build_date.size()), m.version.build_date.data());
      break;
    case ur::RobotMessageType::runtime_exception:
      std::printf("  line %d column %d: %.*s\n", m.line, m.column, static_cast<int>(m.text.size()), m.text.data());
      break;
    case ur::RobotMessageType::key:
      std::printf("  %.*s %.*s\n", static_cast<int>(m.title.size()), m.title.data(), static_cast<int>(m.text.size()),
                  m.text.data());
      break;
    default:
      if (!m.text.empty()) std::printf("  %.*s\n", static_cast<int>(m.text.size()), m.text.data());
      break;
  }
}

int run_primary(const Capture& capture, Report& report) {
  auto state = std::make_unique<ur::RobotStatePacket>();
  for_each_packet(capture, ur::StreamFramer::Protocol::primary, report,
                  [&](std::size_t index, std::size_t offset, ur::Bytes packet) {
                    const std::uint8_t type = packet.size() > 4 ? packet[4] : 0;
                    if (type == static_cast<std::uint8_t>(ur::PrimaryPacketType::robot_state)) {
                      if (ur::Status s = ur::decode_robot_state(packet, *state); !s) {
                        return report.error(index, offset, s.error(), false);
                      }
                      if (report.json) {
                        report.packet(robot_state_json(*state, packet.size()));
                      } else {
                        print_robot_state(index, offset, *state, packet.size());
                      }
                    } else if (type == static_cast<std::uint8_t>(ur::PrimaryPacketType::robot_message)) {
                      ur::RobotMessage m;
                      if (ur::Status s = ur::decode_robot_message(packet, m); !s) {
                        return report.error(index, offset, s.error(), false);
                      }
                      if (report.json) {
                        report.packet(robot_message_json(m, packet.size()));
                      } else {
                        print_robot_message(index, offset, m, packet.size());
                      }
                    } else if (report.json) {
                      report.packet(Json{{"type", type}, {"length", packet.size()}});
                    } else {
                      std::printf("packet %zu  offset %zu  type %u (%zu bytes, not decoded)\n", index, offset, type,
                                  packet.size());
                    }
                  });
  return report.errors;
}

// ---- RTDE --------------------------------------------------------------------------------

// A capture holds one direction or both; requests and replies share type bytes, so the shape
// of the payload tells them apart where it must (setup: a reply's text is a list of type names).
int run_rtde(const Capture& capture, Report& report) {
  std::uint16_t protocol = ur::kRtdeProtocolV2;
  auto output_recipe = std::make_unique<ur::RtdeRecipe>();
  bool have_recipe = false;
  auto data = std::make_unique<ur::RtdeDataPackage>();
  for_each_packet(capture, ur::StreamFramer::Protocol::rtde, report,
                  [&](std::size_t index, std::size_t offset, ur::Bytes packet) {
                    ur::Bytes payload;
                    const auto header = ur::decode_rtde_header(packet, &payload);
                    if (!header) return report.error(index, offset, header.error(), false);
                    Json j{{"type", std::string(1, static_cast<char>(header->type))},
                           {"name", std::string(ur::to_string(header->type))},
                           {"length", packet.size()}};
                    std::string line;
                    switch (header->type) {
                      case ur::RtdeMessageType::request_protocol_version:
                        if (payload.size() == 2) {
                          const auto v = ur::decode_request_protocol_version(packet);
                          if (!v) return report.error(index, offset, v.error(), false);
                          protocol = *v;
                          j["direction"] = "request";
                          j["version"] = *v;
                          line = "version " + std::to_string(*v);
                        } else {
                          const auto accepted = ur::decode_accepted_reply(packet, header->type);
                          if (!accepted) return report.error(index, offset, accepted.error(), false);
                          j["direction"] = "reply";
                          j["accepted"] = *accepted;
                          line = *accepted ? "accepted" : "refused";
                        }
                        break;
                      case ur::RtdeMessageType::get_urcontrol_version:
                        if (payload.empty()) {
                          j["direction"] = "request";
                        } else {
                          const auto v = ur::decode_urcontrol_version_reply(packet);
                          if (!v) return report.error(index, offset, v.error(), false);
                          j["direction"] = "reply";
                          j["major"] = v->major;
                          j["minor"] = v->minor;
                          j["bugfix"] = v->bugfix;
                          j["build"] = v->build;
                          line = std::to_string(v->major) + "." + std::to_string(v->minor) + "." +
                                 std::to_string(v->bugfix) + "." + std::to_string(v->build);
                        }
                        break;
                      case ur::RtdeMessageType::start:
                      case ur::RtdeMessageType::pause:
                        if (payload.empty()) {
                          j["direction"] = "request";
                        } else {
                          const auto accepted = ur::decode_accepted_reply(packet, header->type);
                          if (!accepted) return report.error(index, offset, accepted.error(), false);
                          j["direction"] = "reply";
                          j["accepted"] = *accepted;
                          line = *accepted ? "accepted" : "refused";
                        }
                        break;
                      case ur::RtdeMessageType::setup_outputs:
                      case ur::RtdeMessageType::setup_inputs: {
                        const auto reply = ur::decode_setup_reply(packet, header->type, protocol);
                        const bool is_reply =
                            reply.ok() && !reply->types.empty() &&
                            ur::for_each_csv_item(reply->types, [](std::size_t, std::string_view) {}) > 0 && [&] {
                              bool all_types = true;
                              ur::for_each_csv_item(reply->types, [&](std::size_t, std::string_view t) {
                                all_types = all_types && (ur::parse_rtde_type(t) || t == "NOT_FOUND" || t == "IN_USE");
                              });
                              return all_types;
                            }();
                        if (is_reply) {
                          j["direction"] = "reply";
                          j["recipe_id"] = reply->recipe_id;
                          j["types"] = std::string(reply->types);
                          line = "recipe " + std::to_string(reply->recipe_id) + ": " + std::string(reply->types);
                          if (header->type == ur::RtdeMessageType::setup_outputs) {
                            const auto recipe = ur::recipe_from_types(reply->recipe_id, reply->types);
                            have_recipe = recipe.ok();
                            if (have_recipe) *output_recipe = *recipe;
                          }
                        } else if (header->type == ur::RtdeMessageType::setup_outputs) {
                          const auto request = ur::decode_setup_outputs(packet, protocol);
                          if (!request) return report.error(index, offset, request.error(), false);
                          j["direction"] = "request";
                          if (protocol >= ur::kRtdeProtocolV2) j["frequency"] = request->frequency_hz;
                          j["names"] = std::string(request->names);
                          line = std::string(request->names);
                        } else {
                          const auto names = ur::decode_setup_inputs(packet);
                          if (!names) return report.error(index, offset, names.error(), false);
                          j["direction"] = "request";
                          j["names"] = std::string(*names);
                          line = std::string(*names);
                        }
                        break;
                      }
                      case ur::RtdeMessageType::text_message: {
                        const auto m = ur::decode_text_message(packet, protocol);
                        if (!m) return report.error(index, offset, m.error(), false);
                        j["message"] = std::string(m->message);
                        j["source"] = std::string(m->source);
                        j["level"] = static_cast<int>(m->level);
                        line = std::string(m->source) + ": " + std::string(m->message);
                        break;
                      }
                      case ur::RtdeMessageType::data_package: {
                        if (!have_recipe) {
                          j["decoded"] = false;
                          line = "(no output recipe seen yet: not decoded)";
                          break;
                        }
                        if (ur::Status s = ur::decode_data_package(packet, *output_recipe, protocol, *data); !s) {
                          return report.error(index, offset, s.error(), false);
                        }
                        Json values = Json::array();
                        for (std::size_t i = 0; i < data->count; ++i) {
                          const ur::RtdeType t = output_recipe->types[i];
                          const std::size_t n = ur::element_count(t);
                          const bool real =
                              t == ur::RtdeType::double_ || t == ur::RtdeType::vector3d || t == ur::RtdeType::vector6d;
                          const bool is_signed = t == ur::RtdeType::int32 || t == ur::RtdeType::vector6int32;
                          Json v = Json::array();
                          for (std::size_t k = 0; k < n; ++k) {
                            if (real) {
                              v.push_back(data->values[i].real[k]);
                            } else if (is_signed) {
                              v.push_back(data->values[i].as_int32(k));
                            } else {
                              v.push_back(data->values[i].integer[k]);
                            }
                          }
                          values.push_back(n == 1 ? v[0] : v);
                        }
                        j["recipe_id"] = data->recipe_id;
                        j["values"] = values;
                        line = "recipe " + std::to_string(data->recipe_id) + ": " + values.dump();
                        break;
                      }
                    }
                    if (report.json) {
                      report.packet(j);
                    } else {
                      std::printf("packet %zu  offset %zu  %s %s (%zu bytes)%s%s\n", index, offset,
                                  std::string(ur::to_string(header->type)).c_str(),
                                  j.contains("direction") ? j["direction"].get<std::string>().c_str() : "",
                                  packet.size(), line.empty() ? "" : "  ", line.c_str());
                    }
                  });
  return report.errors;
}

Runner setup_decode(CLI::App& top) {
  auto options = std::make_shared<DecodeOptions>();
  CLI::App* decode = top.add_subcommand("decode", "Decode captured UR packets (realtime, primary or RTDE) from a file");
  decode->require_subcommand(1);
  std::vector<CLI::App*> subs;
  for (const char* name : {"realtime", "primary", "rtde"}) {
    const std::string help = std::string("Decode a file of concatenated ") + name + " packets";
    CLI::App* sub = decode->add_subcommand(name, help);
    sub->add_option("FILE", options->file, "capture file (one or more packets back to back)")->required();
    sub->add_flag("--json", options->json, "print {\"packets\": [...]} instead of text");
    subs.push_back(sub);
  }
  return [options, subs]() {
    const std::unique_ptr<std::FILE, CloseFile> file{std::fopen(options->file.c_str(), "rb")};
    if (!file) {
      throw std::runtime_error("cannot open '" + options->file + "': " + std::strerror(errno));
    }
    const Capture capture{file.get(), options->file};
    Report report;
    if (options->json) report.json = std::make_unique<JsonPacketStream>(stdout);
    try {
      if (subs[0]->parsed()) {
        run_realtime(capture, report);
      } else if (subs[1]->parsed()) {
        run_primary(capture, report);
      } else {
        run_rtde(capture, report);
      }
    } catch (const std::exception&) {
      // A read failure part-way: what was decoded stays a complete document, then the error.
      if (report.json) report.json->finish();
      std::fflush(stdout);
      throw;
    }
    if (report.json) report.json->finish();
    if (std::fflush(stdout) != 0 || std::ferror(stdout)) {
      std::fprintf(stderr, "urteleop decode: error: cannot write the output: %s\n", std::strerror(errno));
      return static_cast<int>(exit_failure);
    }
    if (report.errors > 0) {
      std::fprintf(stderr, "urteleop decode: %d malformed packet%s\n", report.errors, report.errors == 1 ? "" : "s");
      return static_cast<int>(exit_failure);
    }
    return static_cast<int>(exit_ok);
  };
}

const CommandRegistration kDecodeRegistration{45, setup_decode};

}  // namespace
}  // namespace urteleop::app
