// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// The DLP LightCrafter 4500's controller over USB ("dlpc350" backend, libusb): the control
// side of pattern-sequence mode. StartSequence stops the sequence, selects pattern mode with
// the video port as the source and the internal trigger, sets exposure and period and
// TRIG_OUT_1 (the camera's trigger), sends the pattern LUT through the mailbox, validates it
// and starts; every command asks for an ACK and a NACK is a fault naming the command.
//
// The pattern images themselves reach the controller as 24-bit frames on its HDMI input
// (three 8-bit patterns per frame); feeding them is not part of this backend yet.

#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "drivers/devices.h"
#include "drivers/dlpc350/dlpc350_protocol.h"

namespace sherd::dlpc350 {

struct Dlpc350Params {
  int bus = -1, address = -1;  // which unit, when several are plugged in (-1: the first)
  int timeout_ms = 1000;       // per USB transfer
  static Dlpc350Params FromJson(const nlohmann::json& j);
};

class Dlpc350Projector : public Projector {
 public:
  // The LUT Upload made, as sent by StartSequence.
  virtual std::vector<LutEntry> Lut() const = 0;
};

std::unique_ptr<Dlpc350Projector> OpenProjector(const Dlpc350Params& params);
void RegisterBackend();
// What `sherd-scan devices` prints of this backend: the hardware it finds here.
std::string Describe();
// DLPC350 units on the USB buses, for `sherd-scan devices`: "bus 1 address 2".
std::vector<std::string> ListUnits();

}  // namespace sherd::dlpc350
