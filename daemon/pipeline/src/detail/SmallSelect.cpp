// SPDX-License-Identifier: GPL-3.0-or-later
#include "SmallSelect.hpp"

#include <algorithm>
#include <array>

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#define PARACHUTE_X86_KERNELS 1
#endif

namespace parachute::pipeline::detail {
namespace {

#ifdef PARACHUTE_X86_KERNELS
// The k-th smallest v is the largest c with #{values < c} <= k; its bits are decided from the
// top, two at a time: of the candidates r + 1, 2, 3 times 2^b the counts grow with c, so the
// number of them with count <= k is the next two bits (the one-bit-at-a-time search makes the
// same decisions, in 16 dependent steps instead of 8). Values are compared as signed 16-bit
// after flipping the sign bit (AVX2 has no unsigned 16-bit compare); each compare gives 0xFFFF
// per lane below c, two packs make them bytes, and movemask + popcnt count them.
__attribute__((target("avx2,popcnt"))) inline int countBelowAvx2(__m256i a0, __m256i a1, __m256i a2, __m256i a3,
                                                                 unsigned c) noexcept {
  const __m256i cv = _mm256_set1_epi16(static_cast<short>(c ^ 0x8000u));
  const __m256i b01 = _mm256_packs_epi16(_mm256_cmpgt_epi16(cv, a0), _mm256_cmpgt_epi16(cv, a1));
  const __m256i b23 = _mm256_packs_epi16(_mm256_cmpgt_epi16(cv, a2), _mm256_cmpgt_epi16(cv, a3));
  return __builtin_popcount(static_cast<unsigned>(_mm256_movemask_epi8(b01))) +
         __builtin_popcount(static_cast<unsigned>(_mm256_movemask_epi8(b23)));
}

__attribute__((target("avx2,popcnt"))) std::uint16_t kthSmallestAvx2Impl(const std::uint16_t* values, int /*n*/,
                                                                         int k) noexcept {
  const __m256i flip = _mm256_set1_epi16(static_cast<short>(0x8000));
  const auto* p = reinterpret_cast<const __m256i*>(values);
  const __m256i a0 = _mm256_xor_si256(_mm256_loadu_si256(p + 0), flip);
  const __m256i a1 = _mm256_xor_si256(_mm256_loadu_si256(p + 1), flip);
  const __m256i a2 = _mm256_xor_si256(_mm256_loadu_si256(p + 2), flip);
  const __m256i a3 = _mm256_xor_si256(_mm256_loadu_si256(p + 3), flip);
  unsigned r = 0;
  for (int bit = 14; bit >= 0; bit -= 2) {
    const unsigned step = 1u << bit;
    const int rise = static_cast<int>(countBelowAvx2(a0, a1, a2, a3, r + step) <= k) +
                     static_cast<int>(countBelowAvx2(a0, a1, a2, a3, r + 2 * step) <= k) +
                     static_cast<int>(countBelowAvx2(a0, a1, a2, a3, r + 3 * step) <= k);
    r += static_cast<unsigned>(rise) * step;
  }
  return static_cast<std::uint16_t>(r);
}
#endif

}  // namespace

std::uint16_t kthSmallestPortable(const std::uint16_t* values, int n, int k) noexcept {
  std::array<std::uint16_t, kSelectBlock> copy;
  std::copy(values, values + n, copy.begin());
  std::nth_element(copy.begin(), copy.begin() + k, copy.begin() + n);
  return copy[static_cast<std::size_t>(k)];
}

KthSmallestFn kthSmallestAvx2() noexcept {
#ifdef PARACHUTE_X86_KERNELS
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("popcnt")) return &kthSmallestAvx2Impl;
#endif
  return nullptr;
}

KthSmallestFn kthSmallestKernel() noexcept {
  const KthSmallestFn avx2 = kthSmallestAvx2();
  return avx2 != nullptr ? avx2 : &kthSmallestPortable;
}

}  // namespace parachute::pipeline::detail
