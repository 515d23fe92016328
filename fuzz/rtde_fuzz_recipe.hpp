#pragma once
// The recipe fuzz_rtde decodes data packages with, chosen by an input's first byte. Shared with
// make_fuzz_seeds so that its data-package seeds carry the selector of their own recipe.

#include "urteleop/ur/rtde.hpp"

#include <cstddef>
#include <cstdint>

namespace urteleop::fuzz {

/// Recipe id = selector & 3; 1 + (selector >> 6) variables of types (selector + 3i) mod 10.
inline ur::RtdeRecipe rtde_recipe_for_selector(std::uint8_t selector) {
  ur::RtdeRecipe recipe;
  recipe.id = static_cast<std::uint8_t>(selector & 0x3U);
  for (std::size_t i = 0; i < 1U + (selector >> 6U); ++i) {
    (void)recipe.add(static_cast<ur::RtdeType>((selector + i * 3U) % 10U));
  }
  return recipe;
}

}  // namespace urteleop::fuzz
