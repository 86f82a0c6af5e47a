// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// A one-line progress bar on stderr, shown only when stderr is a terminal (docs/formats.md).

#include <string>

namespace sherd {

class ProgressBar {
 public:
  ProgressBar(std::string label, bool quiet);
  ~ProgressBar();
  // `note` follows the count (e.g. "212345 points, 1 min 20 s left").
  void Update(long done, long total, const std::string& note = "");
  void Finish();

 private:
  std::string label_;
  bool enabled_;
  bool drawn_ = false;
};

}  // namespace sherd
