// SPDX-License-Identifier: GPL-3.0-or-later
// The source the libraries' shared precompiled header is built with (cmake/SherdLibrary.cmake);
// it has nothing of its own.
