// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/progress.h"

#include <unistd.h>

#include <cstdio>

namespace sherd {

ProgressBar::ProgressBar(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && ::isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(long done, long total) {
  if (!enabled_ || total <= 0) return;
  const int width = 30, filled = static_cast<int>(width * done / total);
  std::fprintf(stderr, "\r%s [%.*s%*s] %ld/%ld", label_.c_str(), filled, "##############################",
               width - filled, "", done, total);
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (drawn_) std::fputc('\n', stderr);
  drawn_ = false;
}

}  // namespace sherd
