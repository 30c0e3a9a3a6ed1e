#pragma once
// The doctor reply of the control protocol (docs/protocol.md, "doctor"), which is also what
// rigcal-doctor --json prints: rigcal-doctor's report as plain structs. Header-only with its
// writer, as rigcal-doctor writes it with the doctor library alone; the reader,
// read_doctor_reply, is with the other messages' (protocol_messages.h).

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace rigcal::protocol {

struct DoctorCheck {
  std::string level;  // ok, warning, error
  std::string area;   // usb, gige, camera, host
  std::string subject;
  std::string check;
  std::string message;
  std::string fix;
  std::string line;  // as rigcal-doctor prints it
};

struct DoctorReply {
  std::vector<DoctorCheck> checks;
  int errors = 0;
  int warnings = 0;
  int exit_code = 0;  // rigcal-doctor's: 0 all ok, 1 warnings, 2 errors
};

inline void to_json(nlohmann::json& j, const DoctorCheck& m) {
  j = nlohmann::json{{"level", m.level},     {"area", m.area}, {"subject", m.subject}, {"check", m.check},
                     {"message", m.message}, {"fix", m.fix},   {"line", m.line}};
}
inline void to_json(nlohmann::json& j, const DoctorReply& m) {
  j = nlohmann::json{
      {"checks", m.checks}, {"errors", m.errors}, {"warnings", m.warnings}, {"exit_code", m.exit_code}};
}

}  // namespace rigcal::protocol
