#pragma once
// Collector for rigcal-doctor's USB rules: every device of one vendor (Basler) through
// libusb-1.0 — bus/port path, negotiated speed, whether this process can open it — with serial
// and product from sysfs when the device cannot be opened, and usbfs_memory_mb from sysfs.
// The /sys and /dev roots are parameters so that tests read recorded trees.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "rigcal/acquire/doctor_checks.h"

namespace rigcal {

struct UsbProbe {
  bool ok = false;                 // libusb initialised and listed the bus
  std::string error;               // why not
  int devices_on_bus = 0;          // every USB device libusb listed, any vendor
  std::vector<UsbDevice> devices;  // those of the vendor asked for
};

UsbProbe probe_usb(const std::string& sys_root = "/sys", const std::string& dev_root = "/dev",
                   std::uint16_t vendor_id = kBaslerUsbVendorId);

// sys_root/bus/usb/devices/<port_path>/{serial,product,speed,busnum,devnum}: fills what is there.
void read_sysfs_usb_device(const std::string& sys_root, UsbDevice& device);

// Every device of the vendor recorded under sys_root/bus/usb/devices (no libusb: permissions
// unknown, can_open false).
std::vector<UsbDevice> usb_devices_from_sysfs(const std::string& sys_root,
                                              std::uint16_t vendor_id = kBaslerUsbVendorId);

// sys_root/module/usbcore/parameters/usbfs_memory_mb.
std::optional<long> read_usbfs_memory_mb(const std::string& sys_root = "/sys");

}  // namespace rigcal
