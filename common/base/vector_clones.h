// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Per-pixel loops compiled twice on x86-64: for AVX2 (eight floats a step) and for the
// baseline, chosen when the program loads. The rig's arm64 has NEON in its baseline.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SHERD_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define SHERD_VECTOR_CLONES
#endif
