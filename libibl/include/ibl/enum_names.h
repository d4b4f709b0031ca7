// Names of enum values: one constexpr table per enum, from which parsing,
// naming and the lists of names in messages and --help derive.
//
// A table is a std::array of EnumName rows. A value's first row is its name
// (what enumName gives); later rows of the same value are aliases that
// parseEnum accepts. Rows with listed = false (aliases, and values chosen
// implicitly such as FileFormat::automatic) are left out of enumNameList.
#pragma once
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>

namespace ibl {

template <class E>
struct EnumName {
    E value;
    const char* name;
    bool listed = true;
};

template <class E, std::size_t N>
constexpr std::optional<E> parseEnum(const std::array<EnumName<E>, N>& table, std::string_view text) {
    for (const EnumName<E>& row : table)
        if (text == row.name) return row.value;
    return std::nullopt;
}

// The value's name; "?" for a value the table does not hold.
template <class E, std::size_t N>
constexpr const char* enumName(const std::array<EnumName<E>, N>& table, E value) {
    for (const EnumName<E>& row : table)
        if (row.value == value) return row.name;
    return "?";
}

// The listed names in table order, joined by sep, the last two by last:
// enumNameList(t, ", ", " or ") gives "a, b or c"; enumNameList(t) "a, b, c".
// skip leaves one more value out (a value some caller does not accept).
template <class E, std::size_t N>
std::string enumNameList(const std::array<EnumName<E>, N>& table, std::string_view sep = ", ",
                         std::optional<std::string_view> last = std::nullopt,
                         std::type_identity_t<std::optional<E>> skip = std::nullopt) {
    std::array<const char*, N> names{};
    std::size_t n = 0;
    for (const EnumName<E>& row : table)
        if (row.listed && row.value != skip) names[n++] = row.name;
    std::string s;
    for (std::size_t k = 0; k < n; ++k) {
        if (k) s += k + 1 == n ? last.value_or(sep) : sep;
        s += names[k];
    }
    return s;
}

// The listed values in table order (the enum's list of values):
// listedValues<listedCount(t)>(t).
template <class E, std::size_t N>
constexpr std::size_t listedCount(const std::array<EnumName<E>, N>& table) {
    std::size_t n = 0;
    for (const EnumName<E>& row : table) n += row.listed ? 1 : 0;
    return n;
}
template <std::size_t N, class E, std::size_t M>
constexpr std::array<E, N> listedValues(const std::array<EnumName<E>, M>& table) {
    std::array<E, N> values{};
    std::size_t n = 0;
    for (const EnumName<E>& row : table)
        if (row.listed) values.at(n++) = row.value;  // at(): a wrong N does not compile
    return values;
}

}  // namespace ibl
