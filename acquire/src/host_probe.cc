#include "rigcal/acquire/host_probe.h"

#include <grp.h>
#include <pwd.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <filesystem>

namespace rigcal {

namespace {
namespace fs = std::filesystem;

std::string user_name(uid_t uid) {
  if (const passwd* p = getpwuid(uid)) return p->pw_name;
  return "uid " + std::to_string(uid);
}

std::string group_name(gid_t gid) {
  if (const group* g = getgrgid(gid)) return g->gr_name;
  return "gid " + std::to_string(gid);
}
}  // namespace

StorageFacts probe_storage(const std::string& root) {
  StorageFacts s;
  s.root = root;
  fs::path p = fs::absolute(root);
  std::error_code ec;
  while (!fs::exists(p, ec) && p.has_parent_path() && p != p.parent_path()) p = p.parent_path();
  s.probed = p.string();
  struct statvfs st {};
  if (::statvfs(s.probed.c_str(), &st) != 0) {
    s.error = std::strerror(errno);
    return s;
  }
  s.available_bytes = std::uint64_t(st.f_bavail) * st.f_frsize;
  return s;
}

DirFacts probe_dir(const std::string& path) {
  DirFacts d;
  d.path = path;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) return d;
  d.exists = true;
  d.is_dir = S_ISDIR(st.st_mode);
  d.uid = st.st_uid;
  d.gid = st.st_gid;
  d.mode = st.st_mode & 07777;
  d.owner = user_name(st.st_uid);
  d.group = group_name(st.st_gid);
  return d;
}

ServiceUser probe_service_user(const std::string& name) {
  ServiceUser u;
  u.name = name;
  const passwd* p = getpwnam(name.c_str());
  if (!p) return u;
  u.exists = true;
  u.uid = p->pw_uid;
  const gid_t primary = p->pw_gid;
  int n = 64;
  std::vector<gid_t> groups(static_cast<std::size_t>(n));
  if (getgrouplist(name.c_str(), primary, groups.data(), &n) < 0) {
    groups.resize(static_cast<std::size_t>(n));
    getgrouplist(name.c_str(), primary, groups.data(), &n);
  }
  groups.resize(static_cast<std::size_t>(std::max(n, 0)));
  u.gids.assign(groups.begin(), groups.end());
  return u;
}

UserFacts probe_current_user() {
  UserFacts u;
  u.name = user_name(geteuid());
  u.root = geteuid() == 0;
  const group* g = getgrnam(kRigcalGroup);
  if (!g) return u;
  const gid_t rigcal = g->gr_gid;
  std::vector<gid_t> now(static_cast<std::size_t>(std::max(getgroups(0, nullptr), 0)));
  if (!now.empty())
    now.resize(static_cast<std::size_t>(std::max(getgroups(static_cast<int>(now.size()), now.data()), 0)));
  u.in_rigcal_group = getegid() == rigcal || std::find(now.begin(), now.end(), rigcal) != now.end();
  for (char** m = g->gr_mem; m && *m; ++m) {
    if (u.name == *m) u.listed_in_rigcal_group = true;
  }
  if (const passwd* p = getpwuid(geteuid()); p && p->pw_gid == rigcal) u.listed_in_rigcal_group = true;
  return u;
}

bool group_exists(const std::string& name) { return getgrnam(name.c_str()) != nullptr; }

bool udev_rule_installed(const std::string& etc_root) {
  std::error_code ec;
  for (const std::string& dir :
       {etc_root + "/udev/rules.d", std::string("/lib/udev/rules.d"), std::string("/usr/lib/udev/rules.d")}) {
    if (fs::exists(dir + "/" + kUdevRuleName, ec)) return true;
  }
  return false;
}

}  // namespace rigcal
