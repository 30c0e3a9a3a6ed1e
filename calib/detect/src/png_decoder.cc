#include "rigcal/calib/detect/png_decoder.h"

#include <libdeflate.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <limits>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <vector>

namespace rigcal {
namespace {

using Status = PngDecoding::Status;

// cv::imdecode's default limits (OPENCV_IO_MAX_IMAGE_WIDTH, _HEIGHT, _PIXELS): a larger image is
// left to it, so that its limits, which the environment can change, decide as before.
constexpr std::uint64_t kMaxSide = 1u << 20;
constexpr std::uint64_t kMaxPixels = 1u << 30;
// Deflate codes at most 258 bytes in 2 bits: no stream inflates to more than 1032 times its size.
constexpr std::uint64_t kMaxInflateRatio = 1032;

struct Header {
  std::uint32_t width = 0, height = 0;
  int depth = 0;     // bits per sample
  int channels = 0;  // 1 grey, 3 RGB, 4 RGBA
};

PngDecoding result(Status status, std::string reason) {
  PngDecoding d;
  d.status = status;
  d.reason = std::move(reason);
  return d;
}

std::uint32_t be32(const unsigned char* p) {
  return std::uint32_t{p[0]} << 24 | std::uint32_t{p[1]} << 16 | std::uint32_t{p[2]} << 8 | p[3];
}

bool is_letter(unsigned char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

// A buffer reused from image to image, grown without zero-filling: inflate writes every byte it
// keeps, and a header that lies about the size costs address space, not memory. Null when out of
// memory.
struct Buffer {
  std::unique_ptr<unsigned char[]> data;
  std::size_t size = 0;
  unsigned char* at_least(std::size_t n) {
    if (n > size) {
      data.reset(new (std::nothrow) unsigned char[n]);
      size = data ? n : 0;
    }
    return data.get();
  }
};

// What a thread keeps from one image to the next: its decompressor (one must not be shared
// between threads) and the buffers for the joined IDAT data and the inflated rows. Fresh
// multi-megabyte buffers per image cost a page fault per 4 kB each time, glibc handing the freed
// memory back to the kernel: 560 000 faults, 3.6 s of system time in rigcal-run on the demo's 140
// frames. Kept: ~8 MB per decoding thread for 5 MP frames.
struct ThreadScratch {
  std::unique_ptr<libdeflate_decompressor, void (*)(libdeflate_decompressor*)> decompressor{
      libdeflate_alloc_decompressor(), libdeflate_free_decompressor};
  Buffer stream, filtered;
};

// IHDR's 13 bytes into h, or why not: kNotHandled for valid images of a kind cv::imdecode
// converts (palette, grey with alpha, fewer than 8 bits, interlaced) or whose size exceeds its limits.
std::optional<PngDecoding> read_header(const unsigned char* d, Header* h) {
  h->width = be32(d);
  h->height = be32(d + 4);
  h->depth = d[8];
  const int colour = d[9];
  if (h->width == 0 || h->height == 0 || h->width > 0x7fffffffu || h->height > 0x7fffffffu)
    return result(Status::kCorrupt,
                  "IHDR: image size " + std::to_string(h->width) + "x" + std::to_string(h->height));
  const bool depth_ok = h->depth == 8 || h->depth == 16 ||
                        ((colour == 0 || colour == 3) && (h->depth == 1 || h->depth == 2 || h->depth == 4));
  if (colour > 6 || colour == 1 || colour == 5 || !depth_ok || (colour == 3 && h->depth == 16) ||
      d[10] != 0 || d[11] != 0 || d[12] > 1)
    return result(Status::kCorrupt, "IHDR: invalid colour type " + std::to_string(colour) + ", bit depth " +
                                        std::to_string(h->depth) + ", methods " + std::to_string(d[10]) +
                                        "/" + std::to_string(d[11]) + "/" + std::to_string(d[12]));
  h->channels = colour == 0 ? 1 : colour == 2 ? 3 : colour == 6 ? 4 : 0;
  if (h->channels == 0 || h->depth < 8 || d[12] != 0)
    return result(Status::kNotHandled, "colour type " + std::to_string(colour) + ", bit depth " +
                                           std::to_string(h->depth) + (d[12] ? ", interlaced" : ""));
  if (h->width > kMaxSide || h->height > kMaxSide || std::uint64_t{h->width} * h->height > kMaxPixels)
    return result(Status::kNotHandled, std::to_string(h->width) + "x" + std::to_string(h->height) +
                                           " exceeds cv::imdecode's limits");
  return std::nullopt;
}

// The Paeth predictor (whichever of a, b, c is nearest a + b - c, ties to a, then b) in a form
// that compiles to conditional moves, no branch to mispredict on image data: with lo <= hi being
// a and b, it is hi when c lies at most a third of the way from lo to hi (or below lo), lo when at
// most a third from hi (or above hi), else c. The same as the spec's for all 2^24 byte triples.
// GCC's -fsplit-paths would make a branch of the last select again (calib/detect/CMakeLists.txt).
int paeth(int a, int b, int c) {
  const int lo = a < b ? a : b, hi = a < b ? b : a;
  const int t = 3 * c - a - b;
  const int lo_or_c = hi <= t ? lo : c;
  return t <= lo ? hi : lo_or_c;
}

// One row of n bytes: out = in + predict(a, b, c) with a the byte bpp to the left, b the one
// above, c the one above and left (0 outside the image; PNG specification §9.2).
template <typename Predict>
void unfilter(const unsigned char* in, const unsigned char* above, unsigned char* out, std::size_t n,
              std::size_t bpp, Predict predict) {
  if (bpp == 1) {
    // 8-bit grey, rigcal's frames: the left byte stays in a register rather than being stored and
    // loaded again in the loop's one dependency chain.
    int a = 0, c = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const int b = above[i];
      a = (in[i] + predict(a, b, c)) & 0xff;
      out[i] = static_cast<unsigned char>(a);
      c = b;
    }
    return;
  }
  for (std::size_t i = 0; i < bpp; ++i) out[i] = static_cast<unsigned char>(in[i] + predict(0, above[i], 0));
  for (std::size_t i = bpp; i < n; ++i)
    out[i] = static_cast<unsigned char>(in[i] + predict(out[i - bpp], above[i], above[i - bpp]));
}

bool unfilter_row(int filter, const unsigned char* in, const unsigned char* above, unsigned char* out,
                  std::size_t n, std::size_t bpp) {
  switch (filter) {
    case 0:
      std::memcpy(out, in, n);
      return true;
    case 1:
      unfilter(in, above, out, n, bpp, [](int a, int, int) { return a; });
      return true;
    case 2:
      unfilter(in, above, out, n, bpp, [](int, int b, int) { return b; });
      return true;
    case 3:
      unfilter(in, above, out, n, bpp, [](int a, int b, int) { return (a + b) >> 1; });
      return true;
    case 4:
      unfilter(in, above, out, n, bpp, [](int a, int b, int c) { return paeth(a, b, c); });
      return true;
    default:
      return false;
  }
}

// PNG stores samples big-endian and colour as RGB; cv::imdecode gives host order and BGR(A).
template <typename T>
void swap_red_blue(cv::Mat* m) {
  T* p = m->ptr<T>();
  const std::size_t step = static_cast<std::size_t>(m->channels());
  for (std::size_t k = 0; k < m->total(); ++k, p += step) std::swap(p[0], p[2]);
}

void to_host_order(cv::Mat* m) {
  unsigned char* bytes = m->data;
  auto* samples = reinterpret_cast<std::uint16_t*>(m->data);
  const std::size_t n = m->total() * static_cast<std::size_t>(m->channels());
  for (std::size_t k = 0; k < n; ++k)
    samples[k] = static_cast<std::uint16_t>(bytes[2 * k] << 8 | bytes[2 * k + 1]);
}

}  // namespace

PngDecoding decode_png(const unsigned char* data, std::size_t size) {
  static const unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (size < 8 || std::memcmp(data, kSignature, 8) != 0) return result(Status::kNotHandled, "not a PNG file");

  Header h;
  std::vector<std::pair<const unsigned char*, std::size_t>> idat;
  std::size_t idat_bytes = 0;
  bool after_idat = false, have_iend = false;
  for (std::size_t pos = 8; !have_iend;) {
    const auto at = [&] { return " at byte " + std::to_string(pos); };
    if (pos == size) return result(Status::kCorrupt, "no IEND chunk");
    if (size - pos < 12) return result(Status::kCorrupt, "chunk" + at() + ": cut by the end of the file");
    const unsigned char* type = data + pos + 4;
    if (!is_letter(type[0]) || !is_letter(type[1]) || !is_letter(type[2]) || !is_letter(type[3]))
      return result(Status::kCorrupt, "chunk" + at() + ": invalid chunk type");
    const std::string name(reinterpret_cast<const char*>(type), 4);
    const std::size_t length = be32(data + pos);
    if (length > size - pos - 12)
      return result(Status::kCorrupt, name + at() + ": length " + std::to_string(length) +
                                          " runs past the end of the file (" + std::to_string(size) +
                                          " bytes)");
    const unsigned char* body = type + 4;
    if (libdeflate_crc32(0, type, length + 4) != be32(body + length))
      return result(Status::kCorrupt, name + at() + ": CRC mismatch");
    if (pos == 8 && name != "IHDR")
      return result(Status::kCorrupt, "the first chunk is " + name + ", not IHDR");
    if (pos == 8) {
      if (length != 13)
        return result(Status::kCorrupt, "IHDR: length " + std::to_string(length) + ", not 13");
      if (std::optional<PngDecoding> refused = read_header(body, &h)) return *refused;
    } else if (name == "IHDR") {
      return result(Status::kCorrupt, "IHDR" + at() + ": a second IHDR");
    } else if (name == "IDAT") {
      if (after_idat)
        return result(Status::kCorrupt, "IDAT" + at() + ": after another chunk that follows IDAT");
      idat.emplace_back(body, length);
      idat_bytes += length;
    } else if (name == "IEND") {
      have_iend = true;
    } else if (name == "PLTE" || name == "tRNS") {
      return result(Status::kNotHandled, name + " chunk (cv::imdecode expands it)");
    } else if ((type[0] & 0x20) == 0) {
      return result(Status::kNotHandled, "unknown critical chunk " + name);
    }
    after_idat = after_idat || (!idat.empty() && name != "IDAT");
    pos += 12 + length;
  }
  if (idat.empty()) return result(Status::kCorrupt, "no IDAT chunk");

  const std::size_t bpp = static_cast<std::size_t>(h.channels * h.depth / 8);
  const std::uint64_t row_bytes = std::uint64_t{h.width} * bpp;
  const std::uint64_t filtered_bytes = std::uint64_t{h.height} * (row_bytes + 1);
  const auto bytes_of = [&](std::uint64_t bytes) {
    return std::to_string(bytes) + " bytes of " + std::to_string(h.width) + "x" + std::to_string(h.height) +
           ", " + std::to_string(bpp) + " bytes per pixel";
  };
  if (filtered_bytes / kMaxInflateRatio > idat_bytes)
    return result(Status::kCorrupt, "IDAT: " + std::to_string(idat_bytes) + " bytes cannot inflate to the " +
                                        bytes_of(filtered_bytes));
  if (filtered_bytes > std::numeric_limits<std::size_t>::max())
    return result(Status::kNotHandled, "too large for this platform: " + bytes_of(filtered_bytes));
  const std::size_t n = static_cast<std::size_t>(filtered_bytes), row = static_cast<std::size_t>(row_bytes);

  thread_local ThreadScratch scratch;
  const unsigned char* stream = idat[0].first;
  if (idat.size() > 1) {
    unsigned char* joined = scratch.stream.at_least(idat_bytes);
    if (!joined)
      return result(Status::kNotHandled, "out of memory for " + std::to_string(idat_bytes) + " bytes");
    for (const auto& [p, len] : idat) joined = std::copy(p, p + len, joined);
    stream = scratch.stream.data.get();
  }
  unsigned char* const filtered = scratch.filtered.at_least(n);
  if (!filtered || !scratch.decompressor)
    return result(Status::kNotHandled, "out of memory for the " + bytes_of(n));
  // No actual-size pointer: libdeflate then insists on exactly n bytes, and it checks the Adler-32.
  switch (libdeflate_zlib_decompress(scratch.decompressor.get(), stream, idat_bytes, filtered, n, nullptr)) {
    case LIBDEFLATE_SUCCESS:
      break;
    case LIBDEFLATE_SHORT_OUTPUT:
      return result(Status::kCorrupt, "IDAT inflates to fewer than the " + bytes_of(n));
    case LIBDEFLATE_INSUFFICIENT_SPACE:
      return result(Status::kCorrupt, "IDAT inflates to more than the " + bytes_of(n));
    default:
      return result(Status::kCorrupt, "IDAT: invalid zlib stream or Adler-32 mismatch");
  }

  cv::Mat image(static_cast<int>(h.height), static_cast<int>(h.width),
                CV_MAKETYPE(h.depth == 16 ? CV_16U : CV_8U, h.channels));
  const std::vector<unsigned char> zeros(row, 0);  // the row above the first
  for (std::size_t y = 0; y < h.height; ++y) {
    const unsigned char* in = filtered + y * (row + 1);
    if (!unfilter_row(in[0], in + 1, y ? image.ptr(static_cast<int>(y - 1)) : zeros.data(),
                      image.ptr(static_cast<int>(y)), row, bpp))
      return result(Status::kCorrupt,
                    "row " + std::to_string(y) + ": unknown filter type " + std::to_string(in[0]));
  }
  if (h.depth == 16) to_host_order(&image);
  if (h.channels >= 3) {
    if (h.depth == 16)
      swap_red_blue<std::uint16_t>(&image);
    else
      swap_red_blue<unsigned char>(&image);
  }
  PngDecoding decoded = result(Status::kDecoded, "");
  decoded.image = image;
  return decoded;
}

}  // namespace rigcal
