#include "rigcal/acquire/usb_probe.h"

#include <grp.h>
#include <libusb.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>

#include "rigcal/acquire/sys_value.h"
#include "rigcal/calib/formats/string_join.h"

namespace rigcal {

namespace {

namespace fs = std::filesystem;

UsbSpeed from_libusb(int speed) {
  switch (speed) {
    case LIBUSB_SPEED_LOW:
      return UsbSpeed::kLow;
    case LIBUSB_SPEED_FULL:
      return UsbSpeed::kFull;
    case LIBUSB_SPEED_HIGH:
      return UsbSpeed::kHigh;
    case LIBUSB_SPEED_SUPER:
      return UsbSpeed::kSuper;
    default:
      return speed > LIBUSB_SPEED_SUPER ? UsbSpeed::kSuperPlus : UsbSpeed::kUnknown;
  }
}

std::string port_path(libusb_device* dev) {
  std::uint8_t ports[8];
  const int n = libusb_get_port_numbers(dev, ports, sizeof ports);
  std::string path = std::to_string(libusb_get_bus_number(dev)) + "-";
  if (n <= 0) return std::to_string(libusb_get_bus_number(dev)) + "-0";  // a root hub
  return path + join(std::vector<int>(ports, ports + n), ".");
}

std::string string_descriptor(libusb_device_handle* h, std::uint8_t index) {
  if (index == 0) return {};
  unsigned char buf[256];
  const int n = libusb_get_string_descriptor_ascii(h, index, buf, sizeof buf);
  return n > 0 ? std::string(reinterpret_cast<char*>(buf), static_cast<std::size_t>(n)) : std::string();
}

void stat_devnode(UsbDevice& d) {
  struct stat st {};
  if (::stat(d.devnode.c_str(), &st) != 0) return;
  d.devnode_mode = st.st_mode & 07777;
  if (const group* g = getgrgid(st.st_gid))
    d.devnode_group = g->gr_name;
  else
    d.devnode_group = std::to_string(st.st_gid);
}

}  // namespace

void read_sysfs_usb_device(const std::string& sys_root, UsbDevice& d) {
  const std::string dir = sys_root + "/bus/usb/devices/" + d.port_path + "/";
  if (d.serial.empty()) d.serial = read_sys_value(dir + "serial").value_or("");
  if (d.product.empty()) d.product = read_sys_value(dir + "product").value_or("");
  if (d.speed == UsbSpeed::kUnknown) {
    if (auto s = read_sys_value(dir + "speed")) d.speed = usb_speed_from_mbps(*s);
  }
  if (d.bus == 0) d.bus = static_cast<int>(read_sys_long(dir + "busnum").value_or(0));
  if (d.address == 0) d.address = static_cast<int>(read_sys_long(dir + "devnum").value_or(0));
}

std::vector<UsbDevice> usb_devices_from_sysfs(const std::string& sys_root, std::uint16_t vendor_id) {
  std::vector<UsbDevice> out;
  std::error_code ec;
  for (const auto& entry : fs::directory_iterator(sys_root + "/bus/usb/devices", ec)) {
    const std::string name = entry.path().filename().string();
    const auto vendor = read_sys_long(entry.path().string() + "/idVendor", 16);
    if (!vendor || *vendor != vendor_id || name.find(':') != std::string::npos) continue;
    UsbDevice d;
    d.port_path = name;
    d.vendor_id = vendor_id;
    d.product_id =
        static_cast<std::uint16_t>(read_sys_long(entry.path().string() + "/idProduct", 16).value_or(0));
    read_sysfs_usb_device(sys_root, d);
    d.open_error = "not tried (recorded tree)";
    out.push_back(d);
  }
  std::sort(out.begin(), out.end(),
            [](const UsbDevice& a, const UsbDevice& b) { return a.port_path < b.port_path; });
  return out;
}

std::optional<long> read_usbfs_memory_mb(const std::string& sys_root) {
  return read_sys_long(sys_root + "/module/usbcore/parameters/usbfs_memory_mb");
}

UsbProbe probe_usb(const std::string& sys_root, const std::string& dev_root, std::uint16_t vendor_id) {
  UsbProbe out;
  libusb_context* ctx = nullptr;
  if (const int rc = libusb_init(&ctx); rc != 0) {
    out.error = std::string("libusb_init: ") + libusb_error_name(rc);
    return out;
  }
  libusb_device** list = nullptr;
  const ssize_t n = libusb_get_device_list(ctx, &list);
  if (n < 0) {
    out.error = std::string("libusb_get_device_list: ") + libusb_error_name(static_cast<int>(n));
    libusb_exit(ctx);
    return out;
  }
  out.ok = true;
  out.devices_on_bus = static_cast<int>(n);
  for (ssize_t i = 0; i < n; ++i) {
    libusb_device* dev = list[i];
    libusb_device_descriptor desc{};
    if (libusb_get_device_descriptor(dev, &desc) != 0 || desc.idVendor != vendor_id) continue;
    UsbDevice d;
    d.bus = libusb_get_bus_number(dev);
    d.address = libusb_get_device_address(dev);
    d.port_path = port_path(dev);
    d.vendor_id = desc.idVendor;
    d.product_id = desc.idProduct;
    d.speed = from_libusb(libusb_get_device_speed(dev));
    char node[64];
    std::snprintf(node, sizeof node, "%s/bus/usb/%03d/%03d", dev_root.c_str(), d.bus, d.address);
    d.devnode = node;
    libusb_device_handle* handle = nullptr;
    const int rc = libusb_open(dev, &handle);
    if (rc == 0) {
      d.can_open = true;
      d.serial = string_descriptor(handle, desc.iSerialNumber);
      d.product = string_descriptor(handle, desc.iProduct);
      libusb_close(handle);
    } else {
      d.open_error = libusb_error_name(rc);
    }
    read_sysfs_usb_device(sys_root, d);
    stat_devnode(d);
    out.devices.push_back(d);
  }
  libusb_free_device_list(list, 1);
  libusb_exit(ctx);
  return out;
}

}  // namespace rigcal
