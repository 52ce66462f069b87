#include <locale.h>
#include <pcl/PCLPointCloud2.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <string_view>
#include <vector>

#include "pcd_body.hpp"
#include "speleo/io/read_error.hpp"

namespace speleo::io::detail {
namespace {

/// One value of a point: element @p element of field @p field, at @p offset bytes into the point.
struct Column {
  std::size_t field = 0;
  unsigned element = 0;
  char type = 'F';
  unsigned size = 4;
  std::size_t offset = 0;
};

/// The column of value @p index of a point (index < values_per_point()).
Column column_at(const PcdHeader& h, std::uint64_t index) {
  Column c;
  for (std::size_t f = 0; f < h.fields.size(); ++f) {
    if (index < h.counts[f])
      return {f, static_cast<unsigned>(index), h.types[f], h.sizes[f], c.offset + index * h.sizes[f]};
    index -= h.counts[f];
    c.offset += std::size_t{h.sizes[f]} * h.counts[f];
  }
  return c;
}

std::string type_name(const Column& c) {
  const char* kind = c.type == 'F' ? "float" : c.type == 'I' ? "int" : "uint";
  return kind + std::to_string(8 * c.size);
}

std::string column_name(const PcdHeader& h, const Column& c) {
  std::string name = "field '" + h.fields[c.field] + "'";
  if (h.counts[c.field] > 1) name += "[" + std::to_string(c.element) + "]";
  return name;
}

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

/// [+-]? (digits [. digits?] | . digits) ([eE] [+-]? digits)?: what strtod takes, less hex, nan and inf.
bool is_decimal(std::string_view t) {
  std::size_t i = 0;
  const auto digits = [&] {
    const std::size_t from = i;
    while (i < t.size() && is_digit(t[i])) ++i;
    return i - from;
  };
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  std::size_t mantissa = digits();
  if (i < t.size() && t[i] == '.') {
    ++i;
    mantissa += digits();
  }
  if (mantissa == 0) return false;
  if (i < t.size() && (t[i] == 'e' || t[i] == 'E')) {
    ++i;
    if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
    if (digits() == 0) return false;
  }
  return i == t.size();
}

/// nan, inf or infinity in any case, with an optional sign (what PCL and C++ streams write for them).
bool is_special_float(std::string_view t) {
  if (!t.empty() && (t[0] == '+' || t[0] == '-')) t.remove_prefix(1);
  std::string lower(t);
  std::transform(lower.begin(), lower.end(), lower.begin(), [](char c) { return c | 0x20; });
  return lower == "nan" || lower == "inf" || lower == "infinity";
}

/// 'text', cut to its first 40 characters and "..." when longer, so that a line of garbage does not become a
/// message of its size (built by appending: GCC 12 warns falsely (-Wrestrict) on "'" + std::string(...)).
std::string quote(std::string_view text) {
  constexpr std::size_t kShown = 40;
  std::string out(1, '\'');
  out.append(text.substr(0, kShown));
  if (text.size() > kShown) out += "...";
  out += '\'';
  return out;
}

template <typename T>
void put(std::uint8_t* out, T v) {
  std::memcpy(out, &v, sizeof v);
}

/// Floats are converted in the "C" locale, whatever the program's, by strtof/strtod (as PCL's reader does
/// through a classic-locale stream), so that every valid value reads to the same bits as in PCL.
std::string decode_float(std::string_view t, unsigned size, std::uint8_t* out) {
  const bool special = is_special_float(t);
  if (!special && !is_decimal(t))
    return quote(t) + " is not a number (float" + std::to_string(8 * size) + ")";
  static const locale_t c_locale = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
  const std::string text(t);
  const double v =
      size == 4 ? strtof_l(text.c_str(), nullptr, c_locale) : strtod_l(text.c_str(), nullptr, c_locale);
  if (std::isinf(v) && !special)
    return quote(text) + " is out of the float" + std::to_string(8 * size) + " range";
  if (size == 4) {
    put(out, static_cast<float>(v));
  } else {
    put(out, v);
  }
  return {};
}

/// -? digits.
bool is_integer_text(std::string_view t) {
  if (!t.empty() && t[0] == '-') t.remove_prefix(1);
  return !t.empty() && std::all_of(t.begin(), t.end(), is_digit);
}

std::string decode_integer(std::string_view t, const Column& c, std::uint8_t* out) {
  const bool is_signed = c.type == 'I';
  const unsigned bits = 8 * c.size;
  // INT64_MIN shifted down (arithmetic) to the field's size: negating 2^63 would overflow for int64.
  const std::int64_t lo = is_signed ? std::numeric_limits<std::int64_t>::min() >> (64 - bits) : 0;
  const std::uint64_t hi =
      is_signed ? (std::uint64_t{1} << (bits - 1)) - 1 : ~std::uint64_t{0} >> (64 - bits);
  const std::string quoted = quote(t);
  if (!is_integer_text(t)) return quoted + " is not an integer (" + type_name(c) + ")";
  std::int64_t s = 0;
  std::uint64_t u = 0;
  const char* end = t.data() + t.size();
  bool in_range = false;
  if (t[0] == '-') {
    in_range = is_signed && std::from_chars(t.data(), end, s).ec == std::errc{} && s >= lo;
    u = static_cast<std::uint64_t>(s);
  } else {
    in_range = std::from_chars(t.data(), end, u).ec == std::errc{} && u <= hi;
  }
  if (!in_range) {
    return quoted + " is out of the " + type_name(c) + " range " + std::to_string(lo) + ".." +
           std::to_string(hi);
  }
  switch (c.size) {
    case 1:
      put(out, static_cast<std::uint8_t>(u));
      break;
    case 2:
      put(out, static_cast<std::uint16_t>(u));
      break;
    case 4:
      put(out, static_cast<std::uint32_t>(u));
      break;
    default:
      put(out, u);
  }
  return {};
}

/// Writes @p token as column @p c's type at @p out; returns why it is not one, or "" when it is.
std::string decode_value(std::string_view token, const Column& c, std::uint8_t* out) {
  return c.type == 'F' ? decode_float(token, c.size, out) : decode_integer(token, c, out);
}

/// Splits @p line at ASCII whitespace (spaces, tabs, carriage returns, vertical tabs, form feeds).
void tokenize(const std::string& line, std::vector<std::string_view>& tokens) {
  tokens.clear();
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && is_space(line[i])) ++i;
    const std::size_t from = i;
    while (i < line.size() && !is_space(line[i])) ++i;
    if (i > from) tokens.emplace_back(line.data() + from, i - from);
  }
}

/// Why a line of @p got values is not a point, naming the first missing field or the last one.
std::string count_problem(const PcdHeader& h, std::uint64_t got) {
  const std::uint64_t want = h.values_per_point();
  std::string out = " has " + std::to_string(got) + " values, the header declares " + std::to_string(want);
  if (got < want) return out + ": none for " + column_name(h, column_at(h, got)) + " (truncated?)";
  return out + ": " + std::to_string(got - want) + " after the last, " +
         column_name(h, column_at(h, want - 1));
}

/// Decodes the values of one point (tokens.size() == values_per_point()) into @p point.
void decode_point(const std::filesystem::path& path, const PcdHeader& h,
                  const std::vector<std::string_view>& tokens, const std::string& where,
                  std::uint8_t* point) {
  std::size_t k = 0;
  Column c;
  for (c.field = 0; c.field < h.fields.size(); ++c.field) {
    c.type = h.types[c.field];
    c.size = h.sizes[c.field];
    for (c.element = 0; c.element < h.counts[c.field]; ++c.element, ++k, c.offset += c.size) {
      const std::string why = decode_value(tokens[k], c, point + c.offset);
      if (!why.empty()) throw ReadError(path, where + ": " + column_name(h, c) + ": " + why);
    }
  }
}

}  // namespace

pcl::PCLPointCloud2 read_pcd_ascii(const std::filesystem::path& path, const PcdHeader& h, std::istream& in,
                                   std::uint64_t file_size) {
  pcl::PCLPointCloud2 blob = pcd_blob_layout(h);
  // Each value takes at least two bytes (a character and a separator): no more points than that fit the
  // file, whatever POINTS claims, so no more is reserved.
  const std::uint64_t available = file_size >= h.data_offset ? file_size - h.data_offset : 0;
  blob.data.reserve(static_cast<std::size_t>(std::min(h.points, available / (2 * h.values_per_point()))) *
                    blob.point_step);
  std::string line;
  std::vector<std::string_view> tokens;
  std::uint64_t line_number = h.data_line - 1;
  std::uint64_t n = 0;
  while (std::getline(in, line)) {
    ++line_number;
    tokenize(line, tokens);
    if (tokens.empty()) continue;
    const std::string at = "data: line " + std::to_string(line_number) + ": point " + std::to_string(n);
    if (n == h.points) {
      throw ReadError(path, "data: line " + std::to_string(line_number) +
                                ": more points than the header's POINTS " + std::to_string(h.points));
    }
    if (tokens.size() != h.values_per_point()) throw ReadError(path, at + count_problem(h, tokens.size()));
    blob.data.resize(blob.data.size() + blob.point_step);
    decode_point(path, h, tokens, at, blob.data.data() + n * blob.point_step);
    ++n;
  }
  if (n != h.points) {
    throw ReadError(path, "data: truncated: " + std::to_string(n) + " of " + std::to_string(h.points) +
                              " points present (the file ends at line " + std::to_string(line_number) + ")");
  }
  return blob;
}

}  // namespace speleo::io::detail
