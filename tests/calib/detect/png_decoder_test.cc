// The PNG decoder against cv::imdecode(IMREAD_UNCHANGED), type and every byte: streams built here
// with each of the five row filters on every row kind (the first row, odd widths, 1 to 8 bytes per
// pixel), OpenCV's own encoder at every strategy, the PNGs Debian ships, simulator frames; then
// corrupt and unusual files, each refused with its reason (and decode_image answering exactly as
// OpenCV does), never read past their end (the suite runs under ASan+UBSan).

#include "rigcal/calib/detect/png_decoder.h"

#include <gtest/gtest.h>
#include <libdeflate.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "rigcal/calib/detect/board_detector.h"
#include "rigcal/calib/formats/rig_config.h"
#include "rigcal/calib/sim/detection_corpus.h"
#include "rigcal/calib/sim/sim_session.h"
#include "support/scratch_dir.h"
#include "support/sim_test_rig.h"

namespace rigcal {
namespace {

namespace fs = std::filesystem;
using Status = PngDecoding::Status;
using Bytes = std::vector<unsigned char>;

// ---- Building PNG files: chunks, zlib streams, filtered rows ----

void put32(Bytes* out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out->push_back(static_cast<unsigned char>(v >> s));
}

std::uint32_t get32(const Bytes& b, std::size_t pos) {
  return std::uint32_t{b[pos]} << 24 | std::uint32_t{b[pos + 1]} << 16 | std::uint32_t{b[pos + 2]} << 8 |
         b[pos + 3];
}

void put_chunk(Bytes* out, const std::string& type, const Bytes& body) {
  put32(out, static_cast<std::uint32_t>(body.size()));
  Bytes typed(type.begin(), type.end());
  typed.insert(typed.end(), body.begin(), body.end());
  out->insert(out->end(), typed.begin(), typed.end());
  put32(out, libdeflate_crc32(0, typed.data(), typed.size()));
}

Bytes zlib(const Bytes& raw) {
  libdeflate_compressor* c = libdeflate_alloc_compressor(6);
  Bytes out(libdeflate_zlib_compress_bound(c, raw.size()));
  out.resize(libdeflate_zlib_compress(c, raw.data(), raw.size(), out.data(), out.size()));
  libdeflate_free_compressor(c);
  return out;
}

Bytes ihdr(std::uint32_t w, std::uint32_t h, int depth, int colour, int interlace = 0) {
  Bytes b;
  put32(&b, w);
  put32(&b, h);
  b.insert(b.end(), {static_cast<unsigned char>(depth), static_cast<unsigned char>(colour), 0, 0,
                     static_cast<unsigned char>(interlace)});
  return b;
}

// Signature, IHDR, the stream in IDAT chunks of idat_size bytes, IEND.
Bytes png_file(const Bytes& header, const Bytes& stream, std::size_t idat_size = 1000) {
  Bytes f = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  put_chunk(&f, "IHDR", header);
  for (std::size_t k = 0; k < stream.size(); k += idat_size)
    put_chunk(&f, "IDAT", Bytes(stream.begin() + k, stream.begin() + std::min(stream.size(), k + idat_size)));
  put_chunk(&f, "IEND", {});
  return f;
}

// The spec's Paeth predictor as written there (§9.4), independent of the decoder's.
int paeth_reference(int a, int b, int c) {
  const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
  if (pa <= pb && pa <= pc) return a;
  if (pb <= pc) return b;
  return c;
}

// An image in OpenCV's layout as PNG's scanlines: RGB order, big-endian samples.
std::vector<Bytes> png_rows(const cv::Mat& m) {
  cv::Mat rgb;
  if (m.channels() == 1) rgb = m;
  if (m.channels() == 3) cv::cvtColor(m, rgb, cv::COLOR_BGR2RGB);
  if (m.channels() == 4) cv::cvtColor(m, rgb, cv::COLOR_BGRA2RGBA);
  std::vector<Bytes> rows;
  for (int y = 0; y < rgb.rows; ++y) {
    Bytes r;
    const int n = rgb.cols * rgb.channels();
    for (int i = 0; i < n; ++i) {
      if (rgb.depth() == CV_16U) {
        const std::uint16_t v = rgb.ptr<std::uint16_t>(y)[i];
        r.push_back(static_cast<unsigned char>(v >> 8));
        r.push_back(static_cast<unsigned char>(v & 0xff));
      } else {
        r.push_back(rgb.ptr<unsigned char>(y)[i]);
      }
    }
    rows.push_back(r);
  }
  return rows;
}

// The rows filtered with filter_of(y), each preceded by its filter type: the inflated IDAT data.
template <typename FilterOf>
Bytes filter_rows(const std::vector<Bytes>& rows, std::size_t bpp, FilterOf filter_of) {
  Bytes out;
  const Bytes zero(rows[0].size(), 0);
  for (std::size_t y = 0; y < rows.size(); ++y) {
    const Bytes& r = rows[y];
    const Bytes& up = y ? rows[y - 1] : zero;
    const int f = filter_of(y);
    out.push_back(static_cast<unsigned char>(f));
    for (std::size_t i = 0; i < r.size(); ++i) {
      const int a = i >= bpp ? r[i - bpp] : 0, b = up[i], c = i >= bpp ? up[i - bpp] : 0;
      const int predicted = f == 0   ? 0
                            : f == 1 ? a
                            : f == 2 ? b
                            : f == 3 ? (a + b) / 2
                                     : paeth_reference(a, b, c);
      out.push_back(static_cast<unsigned char>(r[i] - predicted));
    }
  }
  return out;
}

int colour_type(const cv::Mat& m) { return m.channels() == 1 ? 0 : m.channels() == 3 ? 2 : 6; }

cv::Mat random_image(int rows, int cols, int type, std::uint64_t seed) {
  cv::Mat m(rows, cols, type);
  cv::theRNG().state = seed;
  cv::randu(m, 0, CV_MAT_DEPTH(type) == CV_16U ? 65536 : 256);
  // A smooth part too, so that the predictors meet small differences as well as wrapping ones.
  if (rows > 2) m.rowRange(rows / 2, rows) = cv::Scalar::all(CV_MAT_DEPTH(type) == CV_16U ? 40000 : 200);
  return m;
}

// The filter type of every row of a PNG file with one image (inflated here with libdeflate).
std::array<int, 5> count_filters(const Bytes& file) {
  Bytes stream;
  for (std::size_t pos = 8; pos + 12 <= file.size();) {
    const std::uint32_t len = get32(file, pos);
    if (std::string(file.begin() + pos + 4, file.begin() + pos + 8) == "IDAT")
      stream.insert(stream.end(), file.begin() + pos + 8, file.begin() + pos + 8 + len);
    pos += 12 + len;
  }
  const std::uint32_t w = get32(file, 16), h = get32(file, 20);
  const int depth = file[24], colour = file[25];
  const std::size_t row = w * static_cast<std::size_t>((colour == 0   ? 1
                                                        : colour == 2 ? 3
                                                                      : 4) *
                                                       depth / 8) +
                          1;
  Bytes raw(row * h);
  libdeflate_decompressor* d = libdeflate_alloc_decompressor();
  EXPECT_EQ(libdeflate_zlib_decompress(d, stream.data(), stream.size(), raw.data(), raw.size(), nullptr),
            LIBDEFLATE_SUCCESS);
  libdeflate_free_decompressor(d);
  std::array<int, 5> n{};
  for (std::size_t y = 0; y < h; ++y) ++n.at(raw[y * row]);
  return n;
}

// ---- Comparing ----

::testing::AssertionResult identical(const cv::Mat& a, const cv::Mat& b) {
  if (a.type() != b.type() || a.size() != b.size())
    return ::testing::AssertionFailure()
           << "type " << a.type() << " " << a.size() << " against " << b.type() << " " << b.size();
  for (int y = 0; y < a.rows; ++y)
    if (std::memcmp(a.ptr(y), b.ptr(y), a.cols * a.elemSize()) != 0)
      return ::testing::AssertionFailure() << "row " << y << " differs";
  return ::testing::AssertionSuccess();
}

cv::Mat opencv_decode(const Bytes& f) {
  try {
    return cv::imdecode(cv::Mat(1, static_cast<int>(f.size()), CV_8U, const_cast<unsigned char*>(f.data())),
                        cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception&) {
    return {};  // an empty buffer
  }
}

// decode_png on a heap copy of exactly the file's size, so that ASan sees any read past its end.
PngDecoding decode(const Bytes& f) {
  const std::unique_ptr<unsigned char[]> copy(new unsigned char[f.size()]);
  std::copy(f.begin(), f.end(), copy.get());
  return decode_png(copy.get(), f.size());
}

::testing::AssertionResult decodes_as_opencv(const Bytes& f) {
  const PngDecoding d = decode(f);
  if (d.status != Status::kDecoded) return ::testing::AssertionFailure() << "not decoded: " << d.reason;
  const cv::Mat expected = opencv_decode(f);
  if (expected.empty()) return ::testing::AssertionFailure() << "decoded, but cv::imdecode refuses it";
  return identical(d.image, expected);
}

// What the pipeline gets: decode_image answers as cv::imdecode does, an image or "decoder failed".
::testing::AssertionResult decode_image_agrees_with_opencv(const Bytes& f) {
  LoadedImage img;
  img.bytes.assign(f.begin(), f.end());
  decode_image(&img);
  const cv::Mat expected = opencv_decode(f);
  if (expected.empty()) {
    const bool png = f.size() >= 8 && f[0] == 0x89 && f[1] == 'P';
    if (img.error.rfind(png ? "corrupt PNG file (decoder failed" : "not an image", 0) == 0)
      return ::testing::AssertionSuccess();
    return ::testing::AssertionFailure()
           << "cv::imdecode refuses it, decode_image says '" << img.error << "'";
  }
  if (!img.error.empty()) return ::testing::AssertionFailure() << "cv::imdecode reads it: " << img.error;
  return identical(img.image, expected);
}

// ---- Valid files ----

TEST(PngDecoder, EveryFilterOnEveryRowKindMatchesOpenCv) {
  std::array<int, 5> used{};
  for (int type : {CV_8UC1, CV_16UC1, CV_8UC3, CV_8UC4, CV_16UC3, CV_16UC4}) {
    for (const cv::Size size :
         {cv::Size(1, 1), cv::Size(3, 5), cv::Size(7, 3), cv::Size(1, 7), cv::Size(33, 12)}) {
      const cv::Mat image = random_image(size.height, size.width, type, 7 + size.area());
      const std::vector<Bytes> rows = png_rows(image);
      const std::size_t bpp = image.elemSize();
      const Bytes header =
          ihdr(size.width, size.height, image.depth() == CV_16U ? 16 : 8, colour_type(image));
      // Each filter alone (so also on the first row, whose row above is zeros), then the five in turn.
      for (int f = 0; f <= 5; ++f) {
        const Bytes file = png_file(
            header, zlib(filter_rows(rows, bpp, [f](std::size_t y) { return f < 5 ? f : y % 5; })), 17);
        const std::array<int, 5> n = count_filters(file);
        for (int k = 0; k < 5; ++k) used[k] += n[k];
        SCOPED_TRACE("type " + std::to_string(type) + ", " + std::to_string(size.width) + "x" +
                     std::to_string(size.height) + ", filter " + (f < 5 ? std::to_string(f) : "cycling"));
        EXPECT_TRUE(decodes_as_opencv(file));
        EXPECT_TRUE(identical(decode(file).image, image));
      }
    }
  }
  for (int k = 0; k < 5; ++k) EXPECT_GT(used[k], 100) << "filter type " << k;
}

TEST(PngDecoder, OpenCvsEncoderAtEveryLevelAndStrategy) {
  std::array<int, 5> used{};
  const std::vector<std::vector<int>> params = {
      {},
      {cv::IMWRITE_PNG_COMPRESSION, 0},
      {cv::IMWRITE_PNG_COMPRESSION, 1},
      {cv::IMWRITE_PNG_COMPRESSION, 9},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_DEFAULT},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_FILTERED},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_RLE},
      {cv::IMWRITE_PNG_STRATEGY, cv::IMWRITE_PNG_STRATEGY_FIXED},
  };
  for (int type : {CV_8UC1, CV_16UC1, CV_8UC3, CV_8UC4, CV_16UC3}) {
    for (const cv::Size size : {cv::Size(1, 1), cv::Size(3, 2), cv::Size(7, 9), cv::Size(301, 64)}) {
      const cv::Mat image = random_image(size.height, size.width, type, 3 + size.area());
      for (const std::vector<int>& p : params) {
        std::vector<unsigned char> encoded;
        ASSERT_TRUE(cv::imencode(".png", image, encoded, p));
        const Bytes file(encoded.begin(), encoded.end());
        const std::array<int, 5> n = count_filters(file);
        for (int k = 0; k < 5; ++k) used[k] += n[k];
        SCOPED_TRACE("type " + std::to_string(type) + ", " + std::to_string(size.width) + "x" +
                     std::to_string(size.height) + ", " + std::to_string(p.size() ? p[1] : -1));
        EXPECT_TRUE(decodes_as_opencv(file));
        EXPECT_TRUE(identical(decode(file).image, image));
      }
    }
  }
  std::ostringstream seen;
  for (int k = 0; k < 5; ++k) seen << " " << k << ":" << used[k];
  std::printf("rows per filter type in OpenCV's output:%s\n", seen.str().c_str());
}

Bytes read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

TEST(PngDecoder, DebiansPngsAreDecodedOrLeftToOpenCv) {
  std::vector<fs::path> files;
  for (const fs::path dir : {"/usr/share/doc/opencv-doc/examples/data", "/usr/share/mrpt"}) {
    if (!fs::is_directory(dir)) continue;
    for (const fs::directory_entry& e : fs::recursive_directory_iterator(dir))
      if (e.path().extension() == ".png") files.push_back(e.path());
  }
  if (files.empty()) GTEST_SKIP() << "neither opencv-doc nor mrpt-common is installed";
  std::sort(files.begin(), files.end());
  int decoded = 0, left = 0;
  for (const fs::path& p : files) {
    SCOPED_TRACE(p.string());
    const Bytes f = read_file(p);
    const PngDecoding d = decode(f);
    EXPECT_NE(d.status, Status::kCorrupt) << d.reason;
    if (d.status == Status::kDecoded) {
      ++decoded;
      EXPECT_TRUE(identical(d.image, opencv_decode(f)));
    } else {
      ++left;
      EXPECT_TRUE(decode_image_agrees_with_opencv(f));
    }
  }
  std::printf("%zu PNGs: %d decoded, %d left to cv::imdecode (palette, grey with alpha)\n", files.size(),
              decoded, left);
  // opencv-doc 4.6: 29 grey, RGB and RGBA files (with gAMA, sRGB, cHRM, sBIT, text), 3 left over.
  if (fs::exists("/usr/share/doc/opencv-doc/examples/data/imageTextN.png")) {
    EXPECT_GE(decoded, 29);
    EXPECT_GE(left, 3);
  }
}

TEST(PngDecoder, SimulatorSessionFramesMatchOpenCv) {
  // A session at the acA2500's size, as rigcal-sim writes it (SessionWriter: many IDAT chunks, the
  // encoder's adaptive filters).
  test::ScratchDir scratch("png-decoder");
  save_rig_config((scratch.path() / "rig.yaml").string(), test::sim_test_rig({Side::kBack}, 2592, 2048));
  SimSessionOptions o;
  o.rig_path = (scratch.path() / "rig.yaml").string();
  o.out_dir = (scratch.path() / "session").string();
  o.global_sets = 1;
  o.intrinsic_sets = 0;
  render_session(o);
  int frames = 0;
  for (const fs::directory_entry& e : fs::recursive_directory_iterator(o.out_dir)) {
    if (e.path().extension() != ".png") continue;
    SCOPED_TRACE(e.path().string());
    const Bytes f = read_file(e.path());
    const PngDecoding d = decode(f);
    EXPECT_EQ(d.image.size(), cv::Size(2592, 2048));
    EXPECT_TRUE(identical(d.image, opencv_decode(f)));
    ++frames;
  }
  EXPECT_EQ(frames, 1);
}

TEST(PngDecoder, DetectionCorpusFramesMatchOpenCv) {
  // The hard corpus's 8-bit and Mono12 (in 16-bit words) frames, 1920x1200.
  CorpusOptions corpus;
  corpus.per_class = 3;  // the formats rotate png8, bmp8, png12
  corpus.classes = {"squares-21px"};
  int pngs = 0;
  for (const CorpusCase& c : render_detection_corpus(corpus)) {
    if (c.format == "bmp8") continue;
    SCOPED_TRACE(c.name + " " + c.format);
    const Bytes f(c.file_bytes.begin(), c.file_bytes.end());
    const PngDecoding d = decode(f);
    EXPECT_EQ(d.image.type(), c.format == "png12" ? CV_16UC1 : CV_8UC1);
    EXPECT_TRUE(identical(d.image, opencv_decode(f)));
    ++pngs;
  }
  EXPECT_EQ(pngs, 2);
}

// ---- Corrupt and unusual files ----

// A small valid file (8-bit grey 7x5, every filter, IDAT in 16-byte chunks) to break.
Bytes small_file() {
  const cv::Mat image = random_image(5, 7, CV_8UC1, 11);
  return png_file(ihdr(7, 5, 8, 0),
                  zlib(filter_rows(png_rows(image), 1, [](std::size_t y) { return y % 5; })), 16);
}

// Recomputes every chunk's CRC, so that a change reaches the checks behind it.
Bytes with_crcs_fixed(Bytes f) {
  for (std::size_t pos = 8; pos + 12 <= f.size();) {
    const std::size_t len = get32(f, pos);
    if (len > f.size() - pos - 12) break;
    const std::uint32_t crc = libdeflate_crc32(0, f.data() + pos + 4, len + 4);
    for (int k = 0; k < 4; ++k) f[pos + 8 + len + k] = static_cast<unsigned char>(crc >> (24 - 8 * k));
    pos += 12 + len;
  }
  return f;
}

std::size_t first_chunk(const Bytes& f, const std::string& type) {
  for (std::size_t pos = 8; pos + 12 <= f.size(); pos += 12 + get32(f, pos))
    if (std::string(f.begin() + pos + 4, f.begin() + pos + 8) == type) return pos;
  ADD_FAILURE() << "no " << type;
  return 0;
}

void expect_refused(const Bytes& f, Status status, const std::string& reason_part) {
  const PngDecoding d = decode(f);
  EXPECT_EQ(d.status, status) << d.reason;
  EXPECT_NE(d.reason.find(reason_part), std::string::npos) << d.reason;
  EXPECT_TRUE(d.image.empty());
  EXPECT_TRUE(decode_image_agrees_with_opencv(f));
}

TEST(PngDecoder, AFlippedByteFailsItsChunksCrc) {
  Bytes f = small_file();
  const std::size_t idat = first_chunk(f, "IDAT");
  f[idat + 8 + 3] ^= 0x10;
  expect_refused(f, Status::kCorrupt, "IDAT at byte " + std::to_string(idat) + ": CRC mismatch");
  LoadedImage img;
  img.bytes.assign(f.begin(), f.end());
  decode_image(&img);
  EXPECT_EQ(img.error, "corrupt PNG file (decoder failed: IDAT at byte 33: CRC mismatch)");
}

TEST(PngDecoder, EveryTruncationIsRefused) {
  const Bytes f = small_file();
  for (std::size_t n = 0; n < f.size(); ++n) {
    const PngDecoding d = decode(Bytes(f.begin(), f.begin() + n));
    EXPECT_NE(d.status, Status::kDecoded) << n << " bytes";
    if (n >= 8) {
      EXPECT_EQ(d.status, Status::kCorrupt) << n << " bytes: " << d.reason;
    }
  }
  expect_refused(Bytes(f.begin(), f.end() - 12), Status::kCorrupt, "no IEND chunk");
  expect_refused(Bytes(f.begin(), f.end() - 5), Status::kCorrupt, "cut by the end of the file");
}

TEST(PngDecoder, AnIhdrSizeThatDisagreesWithTheDataIsRefused) {
  const Bytes f = small_file();
  auto with_size = [&](std::uint32_t w, std::uint32_t h) {
    Bytes g = f;
    for (int k = 0; k < 4; ++k) {
      g[16 + k] = static_cast<unsigned char>(w >> (24 - 8 * k));
      g[20 + k] = static_cast<unsigned char>(h >> (24 - 8 * k));
    }
    return with_crcs_fixed(g);
  };
  expect_refused(with_size(7, 6), Status::kCorrupt, "IDAT inflates to fewer than the 48 bytes of 7x6");
  expect_refused(with_size(8, 5), Status::kCorrupt, "IDAT inflates to fewer than the 45 bytes");
  expect_refused(with_size(7, 4), Status::kCorrupt, "IDAT inflates to more than the 32 bytes");
  expect_refused(with_size(0, 0), Status::kCorrupt, "IHDR: image size 0x0");
  expect_refused(with_size(7, 0), Status::kCorrupt, "IHDR: image size 7x0");
  expect_refused(with_size(0x80000000u, 5), Status::kCorrupt, "IHDR: image size 2147483648x5");
  // Within PNG's range but beyond cv::imdecode's limits: OpenCV decides (and refuses).
  expect_refused(with_size(0x7fffffffu, 0x7fffffffu), Status::kNotHandled, "exceeds cv::imdecode's limits");
  expect_refused(with_size((1u << 20) + 1, 1), Status::kNotHandled, "exceeds cv::imdecode's limits");
  // Within them, but more than a 50-byte stream can inflate to: refused before anything is allocated.
  expect_refused(with_size(10000, 10000), Status::kCorrupt, "cannot inflate to the 100010000 bytes");
}

TEST(PngDecoder, ABadAdler32IsRefused) {
  Bytes f = small_file();
  const std::size_t iend = first_chunk(f, "IEND");
  f[iend - 5] ^= 0x01;  // the stream's last byte: the Adler-32's, before the last IDAT's CRC
  f = with_crcs_fixed(f);
  expect_refused(f, Status::kCorrupt, "IDAT: invalid zlib stream or Adler-32 mismatch");
}

TEST(PngDecoder, LengthsPastTheEndAreRefused) {
  const Bytes f = small_file();
  const std::size_t idat = first_chunk(f, "IDAT");
  for (const std::uint32_t len :
       {0xffffffffu, 0x7ffffff0u, static_cast<std::uint32_t>(f.size() - idat - 11)}) {
    Bytes g = f;
    for (int k = 0; k < 4; ++k) g[idat + k] = static_cast<unsigned char>(len >> (24 - 8 * k));
    expect_refused(g, Status::kCorrupt,
                   "IDAT at byte 33: length " + std::to_string(len) + " runs past the end");
  }
}

TEST(PngDecoder, BytesAfterIendAreIgnoredAsLibpngDoes) {
  // load_image refuses such a file before decoding ("truncated PNG file": it must end with IEND).
  Bytes f = small_file();
  const Bytes original = f;
  f.insert(f.end(), {'g', 'a', 'r', 'b', 'a', 'g', 'e'});
  EXPECT_TRUE(decodes_as_opencv(f));
  EXPECT_TRUE(identical(decode(f).image, decode(original).image));
}

TEST(PngDecoder, MalformedStructureIsRefused) {
  const Bytes f = small_file();
  const std::size_t idat = first_chunk(f, "IDAT"), iend = first_chunk(f, "IEND");
  auto splice = [&](std::size_t at, const Bytes& chunk) {
    Bytes g(f.begin(), f.begin() + at);
    g.insert(g.end(), chunk.begin(), chunk.end());
    g.insert(g.end(), f.begin() + at, f.end());
    return g;
  };
  Bytes text, critical, palette;
  put_chunk(&text, "tEXt", {'a', 0, 'b'});
  put_chunk(&critical, "ABCD", {1, 2, 3});
  put_chunk(&palette, "PLTE", {0, 0, 0});
  // An ancillary chunk before the image data is skipped; one between IDATs is not PNG.
  EXPECT_TRUE(decodes_as_opencv(splice(idat, text)));
  expect_refused(splice(idat + 12 + get32(f, idat), text), Status::kCorrupt,
                 "after another chunk that follows IDAT");
  expect_refused(splice(idat, critical), Status::kNotHandled, "unknown critical chunk ABCD");
  expect_refused(splice(idat, palette), Status::kNotHandled, "PLTE chunk");
  Bytes no_idat(f.begin(), f.begin() + idat);
  no_idat.insert(no_idat.end(), f.begin() + iend, f.end());
  expect_refused(no_idat, Status::kCorrupt, "no IDAT chunk");
  expect_refused(splice(8, text), Status::kCorrupt, "the first chunk is tEXt, not IHDR");
  Bytes second_ihdr(f.begin() + 8, f.begin() + 33);
  expect_refused(splice(idat, second_ihdr), Status::kCorrupt, "a second IHDR");
  Bytes bad_type = f;
  bad_type[idat + 5] = '1';
  expect_refused(bad_type, Status::kCorrupt, "invalid chunk type");
  Bytes bad_ihdr = f;
  bad_ihdr[25] = 5;  // colour type 5 does not exist
  expect_refused(with_crcs_fixed(bad_ihdr), Status::kCorrupt, "IHDR: invalid colour type 5");
}

TEST(PngDecoder, ACorruptAncillaryChunkIsRefusedAndLeftToOpenCvWhichReadsIt) {
  // libpng warns and skips an ancillary chunk with a bad CRC: decode_image keeps reading such files.
  Bytes f = small_file(), text;
  put_chunk(&text, "tEXt", {'k', 'e', 'y', 0, 'v'});
  f.insert(f.begin() + 33, text.begin(), text.end());
  f[33 + 8 + 4] ^= 0x01;  // the text's last byte
  expect_refused(f, Status::kCorrupt, "tEXt at byte 33: CRC mismatch");
  EXPECT_FALSE(opencv_decode(f).empty());
}

TEST(PngDecoder, AnUnknownRowFilterIsRefused) {
  const cv::Mat image = random_image(5, 7, CV_8UC1, 11);
  Bytes raw = filter_rows(png_rows(image), 1, [](std::size_t) { return 0; });
  raw[2 * 8] = 5;  // row 2's filter type
  expect_refused(png_file(ihdr(7, 5, 8, 0), zlib(raw)), Status::kCorrupt, "row 2: unknown filter type 5");
}

TEST(PngDecoder, KindsCvImdecodeConvertsAreLeftToIt) {
  const Bytes stream = zlib(Bytes(6, 0));
  expect_refused(png_file(ihdr(4, 2, 8, 4), stream), Status::kNotHandled, "colour type 4, bit depth 8");
  expect_refused(png_file(ihdr(8, 2, 1, 0), stream), Status::kNotHandled, "colour type 0, bit depth 1");
  expect_refused(png_file(ihdr(4, 2, 8, 3), stream), Status::kNotHandled, "colour type 3, bit depth 8");
  expect_refused(png_file(ihdr(4, 2, 8, 0, 1), stream), Status::kNotHandled, "interlaced");
  Bytes trns = small_file();
  Bytes chunk;
  put_chunk(&chunk, "tRNS", {0, 7});
  trns.insert(trns.begin() + 33, chunk.begin(), chunk.end());
  expect_refused(trns, Status::kNotHandled, "tRNS chunk");
  expect_refused(Bytes{'G', 'I', 'F', '8', '9', 'a'}, Status::kNotHandled, "not a PNG file");
  expect_refused(Bytes{}, Status::kNotHandled, "not a PNG file");
}

TEST(PngDecoder, RandomDamageIsRefusedOrDecodedAsOpenCvDoes) {
  // One to three bytes changed, in every other case behind recomputed CRCs so that the damage
  // reaches inflate, the sizes and the filters; a text chunk gives damage that leaves the image intact.
  Bytes f = small_file(), text;
  put_chunk(&text, "tEXt", {'k', 'e', 'y', 0, 'v', 'a', 'l', 'u', 'e'});
  f.insert(f.begin() + 33, text.begin(), text.end());
  std::mt19937 rng(3);
  int damaged = 0, decoded = 0;
  for (int k = 0; k < 3000; ++k) {
    Bytes g = f;
    for (int c = 0; c <= k % 3; ++c)
      g[8 + rng() % (g.size() - 8)] ^= static_cast<unsigned char>(1 + rng() % 255);
    if (k % 2) g = with_crcs_fixed(g);
    if (g == f) continue;  // the damage was to CRCs, and repaired
    ++damaged;
    if (decode(g).status != Status::kDecoded) continue;
    ++decoded;
    EXPECT_TRUE(decodes_as_opencv(g)) << "case " << k;
  }
  std::printf("%d damaged files: %d still decoded (damage to the text chunk behind a fixed CRC)\n", damaged,
              decoded);
  EXPECT_GT(damaged, 2500);
}

}  // namespace
}  // namespace rigcal
