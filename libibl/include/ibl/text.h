// Small text helpers for messages: the nearest known name to a misspelt one.
#pragma once
#include <cstddef>
#include <optional>
#include <string_view>
#include <vector>

namespace ibl {

// Optimal-string-alignment distance (an adjacent swap counts as one edit).
std::size_t editDistance(std::string_view a, std::string_view b);

// The candidate nearest to `word` within maxEdits edits (and fewer edits
// than the word has characters), or nullopt; ties keep the first.
std::optional<std::string_view> nearestName(std::string_view word, const std::vector<std::string_view>& candidates,
                                            std::size_t maxEdits = 2);

}  // namespace ibl
