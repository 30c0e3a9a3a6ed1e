#pragma once
// The PNG files rigcal's cameras and simulator write (non-interlaced greyscale, RGB or RGBA, 8 or
// 16 bits per sample), decoded with libdeflate, which inflates a 5 MP frame's data in less than
// half of zlib's time: decoding through libpng and zlib was two thirds of rigcal-run on such
// frames (docs/detection.md, "Image loading"). libpng inflates only with zlib, so the chunks and
// the row filters are undone here; every other PNG is left to cv::imdecode.

#include <cstddef>
#include <opencv2/core.hpp>
#include <string>

namespace rigcal {

struct PngDecoding {
  enum class Status {
    kDecoded,     // image holds the pixels
    kNotHandled,  // a valid PNG of another kind (palette, grey with alpha, interlaced, ...) or not a PNG
    kCorrupt,     // not a valid PNG: bad CRC, inflate error, wrong data size, missing chunk, ...
  };
  Status status = Status::kNotHandled;
  // kDecoded: what cv::imdecode(IMREAD_UNCHANGED) gives, type and every byte: CV_8UC1, CV_16UC1
  // (host byte order), CV_8UC3/CV_16UC3 (BGR), CV_8UC4/CV_16UC4 (BGRA).
  cv::Mat image;
  std::string reason;  // otherwise why, naming the chunk and its byte offset where there is one
};

// Reads nothing outside [data, data + size). Every chunk's CRC and the zlib stream's Adler-32 are
// checked. Before inflating it allocates at most what the IDAT data can inflate to (deflate's
// 1032:1 bound), so a header that lies about the size cannot claim gigabytes; each calling thread
// keeps its buffers for the next image (~8 MB for a 5 MP frame). Throws cv::Exception only when
// out of memory for the image.
PngDecoding decode_png(const unsigned char* data, std::size_t size);

}  // namespace rigcal
