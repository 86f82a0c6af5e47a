// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The kind of DeviceFault a call throws: shared by the hardware backends' tests.
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "drivers/devices.h"

namespace sherd::testing {

// Fails the test when `f` throws no DeviceFault; `what` gets the fault's message.
inline FaultKind KindOf(const std::function<void()>& f, std::string* what = nullptr) {
  try {
    f();
  } catch (const DeviceFault& e) {
    if (what) *what = e.what();
    return e.kind();
  }
  ADD_FAILURE() << "no DeviceFault";
  return FaultKind::kIo;
}

}  // namespace sherd::testing
