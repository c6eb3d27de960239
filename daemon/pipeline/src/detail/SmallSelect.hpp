// SPDX-License-Identifier: GPL-3.0-or-later
#pragma once
// Exact selection among at most 64 grey levels: the value std::nth_element would put at index k
// (the k-th smallest, 0-based). Used for the object's level in edge placement (<= 64 samples).
// Private to parachute::pipeline.
//
// The input is a block of 64 values of which the first n are the samples and the rest are
// 65535 (padding; it never changes the result for k < n, since the k-th smallest of the n
// samples is <= 65535 and no sample is above it). Pure functions, thread-safe, never allocate.
//
// AVX2: the answer is found from the top, two bits per step (8 steps of three candidates), each
// candidate counting the values below it over the whole block with four compares; the portable
// version is std::nth_element on a copy. Both give the same value (the unit tests compare them).

#include <cstdint>

namespace parachute::pipeline::detail {

constexpr int kSelectBlock = 64;

/// values: kSelectBlock entries, [n, 64) set to 65535; 0 <= k < n.
using KthSmallestFn = std::uint16_t (*)(const std::uint16_t* values, int n, int k) noexcept;

std::uint16_t kthSmallestPortable(const std::uint16_t* values, int n, int k) noexcept;
/// nullptr where this CPU (or build) has no AVX2.
KthSmallestFn kthSmallestAvx2() noexcept;
/// The fastest version for this CPU (cheap; call at set-up).
KthSmallestFn kthSmallestKernel() noexcept;

}  // namespace parachute::pipeline::detail
