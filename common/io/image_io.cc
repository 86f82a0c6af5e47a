// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/io/image_io.h"

#include <opencv2/imgcodecs.hpp>

#include "common/base/error.h"
#include "common/base/file_util.h"

namespace sherd {

void WriteImage(const std::filesystem::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    // OpenCV stores 3-channel float TIFF as lossy SGILOG (LogLuv HDR colour) unless told
    // otherwise; point maps need every bit, so ask for lossless deflate.
    std::vector<int> params;
    const std::string ext = path.extension().string();
    if (ext == ".tiff" || ext == ".tif") params = {cv::IMWRITE_TIFF_COMPRESSION, 8 /* COMPRESSION_ADOBE_DEFLATE */};
    ok = cv::imencode(ext, image, bytes, params);
  } catch (const cv::Exception& e) {
    throw Error(Cat(path.string(), ": cannot encode image: ", e.msg));
  }
  if (!ok) throw Error(Cat(path.string(), ": cannot encode image"));
  WriteFileAtomically(path, std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()));
}

cv::Mat ReadImage(const std::filesystem::path& path) {
  const auto bytes = ReadFileBytes(path);
  cv::Mat img;
  try {
    img = cv::imdecode(cv::Mat(1, static_cast<int>(bytes.size()), CV_8U, const_cast<char*>(bytes.data())),
                       cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(Cat(path.string(), ": not a readable image: ", e.msg));
  }
  if (img.empty()) throw InputError(Cat(path.string(), ": not a readable image (truncated or unknown format)"));
  return img;
}

}  // namespace sherd
