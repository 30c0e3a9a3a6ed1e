#pragma once
// GigE Vision ACTION_CMD (GVCP command 0x0100, spec section 16.1): one UDP datagram to port 3956
// that makes every camera whose device key, group key and group mask match fire at once (or at
// a scheduled camera time). Aravis 0.8 has no API for it, so rigcal builds the packet itself.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace rigcal {

constexpr std::uint16_t kGvcpPort = 3956;

struct ActionCommand {
  std::uint32_t device_key = 0;
  std::uint32_t group_key = 0;
  std::uint32_t group_mask = 0;
  std::optional<std::uint64_t> action_time_ns;  // scheduled action (flag 0x80), camera clock
  bool acknowledge = false;                     // flag 0x01: cameras answer ACTION_ACK
  std::uint16_t request_id = 1;                 // non-zero
};

// Big-endian wire format: 0x42, flags, 0x0100, payload length, request id, keys, mask [, time].
std::vector<std::uint8_t> encode_action_command(const ActionCommand& cmd);
// nullopt when the datagram is not a well-formed ACTION_CMD.
std::optional<ActionCommand> decode_action_command(const std::uint8_t* data, std::size_t size);

// A UDP socket that sends action commands to a list of addresses (unicast, or a broadcast
// address: SO_BROADCAST is set). Throws std::system_error on socket failures.
class ActionSender {
 public:
  explicit ActionSender(std::uint16_t port = kGvcpPort);
  ~ActionSender();
  ActionSender(const ActionSender&) = delete;
  ActionSender& operator=(const ActionSender&) = delete;

  // Sends cmd to each IPv4 address; the request id increments per call (never 0).
  void send(ActionCommand cmd, const std::vector<std::string>& addresses);

 private:
  int fd_ = -1;
  std::uint16_t port_;
  std::uint16_t next_request_id_ = 1;
};

}  // namespace rigcal
