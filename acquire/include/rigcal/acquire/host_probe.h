#pragma once
// Collector for rigcal-doctor's host rules: free space under the session storage, the socket
// directory's owner and mode, the service user, this user's groups and the udev rule.

#include <string>
#include <vector>

#include "rigcal/acquire/doctor_checks.h"

namespace rigcal {

// statvfs() of storage_root, or of its nearest existing ancestor when it is not created yet.
StorageFacts probe_storage(const std::string& storage_root);

DirFacts probe_dir(const std::string& path);

ServiceUser probe_service_user(const std::string& name);

// This process's user; whether it has the group rigcal now and in the group database.
UserFacts probe_current_user();

bool group_exists(const std::string& name);

// The rule in etc_root/udev/rules.d or the packaged udev rule directories.
bool udev_rule_installed(const std::string& etc_root = "/etc");

}  // namespace rigcal
