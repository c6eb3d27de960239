// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Function multi-versioning for the few pixel kernels: GCC builds a baseline and an AVX2 copy and
// picks one when the program loads (ifunc). No -march flag, the binary runs on any x86-64.
// Not under ThreadSanitizer: the ifunc resolver runs during relocation, before the TSan runtime
// is up, and its instrumented entry crashed every test program of a TSan build at start-up.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && \
    !defined(__SANITIZE_THREAD__)
#define PARACHUTE_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#else
#define PARACHUTE_VECTOR_CLONES
#endif
