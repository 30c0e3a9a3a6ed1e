#include "rigcal/acquire/network_probe.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <algorithm>
#include <bitset>

#include "rigcal/acquire/sys_value.h"

namespace rigcal {

void read_interface_settings(NetInterface& i, const std::string& sys_root, const std::string& proc_root) {
  const std::string net = sys_root + "/class/net/" + i.name + "/";
  i.mtu = static_cast<int>(read_sys_long(net + "mtu").value_or(0));
  // Reading speed fails (EINVAL) on links that have none: loopback, down or virtual interfaces.
  if (auto s = read_sys_long(net + "speed"); s && *s > 0) i.speed_mbps = static_cast<int>(*s);
  if (auto type = read_sys_long(net + "type"); type && *type == 772) i.loopback = true;  // ARPHRD_LOOPBACK
  const std::string conf = proc_root + "/sys/net/ipv4/conf/";
  const long all = read_sys_long(conf + "all/rp_filter").value_or(0);
  const long own = read_sys_long(conf + i.name + "/rp_filter").value_or(0);
  i.rp_filter = static_cast<int>(std::max(all, own));
}

std::vector<NetInterface> probe_interfaces(const std::string& sys_root, const std::string& proc_root) {
  std::vector<NetInterface> out;
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (ifaddrs* a = list; a; a = a->ifa_next) {
    if (!a->ifa_addr || a->ifa_addr->sa_family != AF_INET || !a->ifa_name) continue;
    auto it =
        std::find_if(out.begin(), out.end(), [&](const NetInterface& i) { return i.name == a->ifa_name; });
    if (it == out.end()) {
      NetInterface i;
      i.name = a->ifa_name;
      i.loopback = (a->ifa_flags & IFF_LOOPBACK) != 0;
      out.push_back(i);
      it = out.end() - 1;
    }
    Ipv4Address addr;
    addr.value = ntohl(reinterpret_cast<const sockaddr_in*>(a->ifa_addr)->sin_addr.s_addr);
    addr.prefix = 32;
    if (a->ifa_netmask) {
      addr.prefix = static_cast<int>(
          std::bitset<32>(ntohl(reinterpret_cast<const sockaddr_in*>(a->ifa_netmask)->sin_addr.s_addr))
              .count());
    }
    it->addresses.push_back(addr);
  }
  freeifaddrs(list);
  for (auto& i : out) {
    const bool loopback = i.loopback;
    read_interface_settings(i, sys_root, proc_root);
    i.loopback = i.loopback || loopback;
  }
  return out;
}

NetSysctls read_net_sysctls(const std::string& proc_root) {
  NetSysctls s;
  s.rmem_max = read_sys_long(proc_root + "/sys/net/core/rmem_max");
  s.rmem_default = read_sys_long(proc_root + "/sys/net/core/rmem_default");
  return s;
}

}  // namespace rigcal
