// SPDX-License-Identifier: GPL-3.0-or-later
#include "common/base/progress.h"

#include <unistd.h>

#include <cstdio>

namespace sherd {

ProgressBar::ProgressBar(std::string label, bool quiet)
    : label_(std::move(label)), enabled_(!quiet && ::isatty(STDERR_FILENO)) {}

ProgressBar::~ProgressBar() { Finish(); }

void ProgressBar::Update(long done, long total, const std::string& note) {
  if (!enabled_ || total <= 0) return;
  const int width = 30, filled = static_cast<int>(width * done / total);
  // \033[K clears what a longer previous note left on the line.
  std::fprintf(stderr, "\r%s [%.*s%*s] %ld/%ld%s%s\033[K", label_.c_str(), filled, "##############################",
               width - filled, "", done, total, note.empty() ? "" : "  ", note.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ProgressBar::Finish() {
  if (drawn_) std::fputc('\n', stderr);
  drawn_ = false;
}

}  // namespace sherd
