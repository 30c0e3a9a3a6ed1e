#include "rigcal/acquire/action_command.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <system_error>

namespace rigcal {

namespace {

constexpr std::uint8_t kGvcpKey = 0x42;
constexpr std::uint8_t kFlagAck = 0x01;
constexpr std::uint8_t kFlagScheduled = 0x80;
constexpr std::uint16_t kActionCmd = 0x0100;

void put16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}
void put32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  put16(out, static_cast<std::uint16_t>(v >> 16));
  put16(out, static_cast<std::uint16_t>(v));
}
std::uint32_t get32(const std::uint8_t* p) {
  return (std::uint32_t{p[0]} << 24) | (std::uint32_t{p[1]} << 16) | (std::uint32_t{p[2]} << 8) | p[3];
}

}  // namespace

std::vector<std::uint8_t> encode_action_command(const ActionCommand& cmd) {
  std::vector<std::uint8_t> out;
  const std::uint16_t payload = cmd.action_time_ns ? 20 : 12;
  out.push_back(kGvcpKey);
  out.push_back(static_cast<std::uint8_t>((cmd.acknowledge ? kFlagAck : 0) |
                                          (cmd.action_time_ns ? kFlagScheduled : 0)));
  put16(out, kActionCmd);
  put16(out, payload);
  put16(out, cmd.request_id);
  put32(out, cmd.device_key);
  put32(out, cmd.group_key);
  put32(out, cmd.group_mask);
  if (cmd.action_time_ns) {
    put32(out, static_cast<std::uint32_t>(*cmd.action_time_ns >> 32));
    put32(out, static_cast<std::uint32_t>(*cmd.action_time_ns));
  }
  return out;
}

std::optional<ActionCommand> decode_action_command(const std::uint8_t* data, std::size_t size) {
  if (size < 20 || data[0] != kGvcpKey) return std::nullopt;
  const std::uint8_t flags = data[1];
  const std::uint16_t command = static_cast<std::uint16_t>((data[2] << 8) | data[3]);
  const std::uint16_t length = static_cast<std::uint16_t>((data[4] << 8) | data[5]);
  const bool scheduled = flags & kFlagScheduled;
  if (command != kActionCmd || length != (scheduled ? 20 : 12) || size != 8u + length) return std::nullopt;
  ActionCommand cmd;
  cmd.acknowledge = flags & kFlagAck;
  cmd.request_id = static_cast<std::uint16_t>((data[6] << 8) | data[7]);
  cmd.device_key = get32(data + 8);
  cmd.group_key = get32(data + 12);
  cmd.group_mask = get32(data + 16);
  if (scheduled) cmd.action_time_ns = (std::uint64_t{get32(data + 20)} << 32) | get32(data + 24);
  return cmd;
}

ActionSender::ActionSender(std::uint16_t port) : port_(port) {
  fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw std::system_error(errno, std::generic_category(), "action command socket");
  const int on = 1;
  if (::setsockopt(fd_, SOL_SOCKET, SO_BROADCAST, &on, sizeof on) != 0) {
    const int saved = errno;
    ::close(fd_);
    throw std::system_error(saved, std::generic_category(), "action command socket SO_BROADCAST");
  }
}

ActionSender::~ActionSender() {
  if (fd_ >= 0) ::close(fd_);
}

void ActionSender::send(ActionCommand cmd, const std::vector<std::string>& addresses) {
  cmd.request_id = next_request_id_;
  next_request_id_ = static_cast<std::uint16_t>(next_request_id_ + 1);
  if (next_request_id_ == 0) next_request_id_ = 1;
  const std::vector<std::uint8_t> packet = encode_action_command(cmd);
  for (const std::string& address : addresses) {
    sockaddr_in to{};
    to.sin_family = AF_INET;
    to.sin_port = htons(port_);
    if (::inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1)
      throw std::system_error(EINVAL, std::generic_category(), "action command: bad address " + address);
    if (::sendto(fd_, packet.data(), packet.size(), 0, reinterpret_cast<const sockaddr*>(&to), sizeof to) !=
        static_cast<ssize_t>(packet.size()))
      throw std::system_error(errno, std::generic_category(), "action command to " + address);
  }
}

}  // namespace rigcal
