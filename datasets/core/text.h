// Parsing small values given on the command line, with errors that name the option.
#pragma once

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "datasets/core/error.h"

namespace pong {

// "10,30,50" -> {10, 30, 50}. Throws InputError "<option>: 'x' is not a number" (an empty item, as
// in "10,,30" or "10,30,", too) or "<option>: empty list".
inline std::vector<double> parse_number_list(const std::string& text, const std::string& option) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      out.push_back(std::stod(item, &used));
      if (used != item.size()) throw std::invalid_argument(item);
    } catch (const std::exception&) {
      throw InputError(option + ": '" + item + "' is not a number");
    }
  }
  if (out.empty()) throw InputError(option + ": empty list");
  if (text.back() == ',') throw InputError(option + ": '' is not a number");
  return out;
}

// "16384,32768" -> {16384, 32768}: parse_number_list, and each must be a finite integer of at most 32 bits
// in magnitude ("<option>: '2.500000' is not an integer (32 bits)").
inline std::vector<int> parse_int_list(const std::string& text, const std::string& option) {
  std::vector<int> out;
  for (double v : parse_number_list(text, option)) {
    if (!std::isfinite(v) || v != std::floor(v) || std::fabs(v) > 2147483647.0)
      throw InputError(option + ": '" + std::to_string(v) + "' is not an integer (32 bits)");
    out.push_back(int(v));
  }
  return out;
}

// {16384, 32768} -> "16384,32768" (a default shown in --help).
inline std::string join_ints(const std::vector<int>& v) {
  std::string s;
  for (size_t i = 0; i < v.size(); ++i) s += (i ? "," : "") + std::to_string(v[i]);
  return s;
}

}  // namespace pong
