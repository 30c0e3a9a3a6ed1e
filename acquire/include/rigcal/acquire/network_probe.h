#pragma once
// Collector for rigcal-doctor's GigE rules: the host's IPv4 interfaces (getifaddrs) with their
// MTU and link speed (/sys/class/net) and reverse-path filtering (/proc/sys/net/ipv4/conf), and
// the socket receive buffer limits (/proc/sys/net/core). Roots are parameters for recorded trees.

#include <string>
#include <vector>

#include "rigcal/acquire/doctor_checks.h"

namespace rigcal {

// Every interface with an IPv4 address, settings read from the trees.
std::vector<NetInterface> probe_interfaces(const std::string& sys_root = "/sys",
                                           const std::string& proc_root = "/proc");

// MTU, speed and rp_filter of an interface whose name (and addresses) are known.
void read_interface_settings(NetInterface& interface, const std::string& sys_root,
                             const std::string& proc_root);

NetSysctls read_net_sysctls(const std::string& proc_root = "/proc");

}  // namespace rigcal
