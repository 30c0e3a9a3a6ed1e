#pragma once
// One value of a sysfs or procfs file (/sys/class/net/eth0/mtu, /proc/sys/net/core/rmem_max, ...),
// for rigcal-doctor's collectors, which take the /sys and /proc roots as parameters.

#include <optional>
#include <string>

namespace rigcal {

// The first line, trailing whitespace removed; nullopt when unreadable (missing, or EINVAL as
// /sys/class/net/lo/speed gives).
std::optional<std::string> read_sys_value(const std::string& path);

// That line as an integer in the given base; nullopt when unreadable or not a number.
std::optional<long> read_sys_long(const std::string& path, int base = 10);

}  // namespace rigcal
