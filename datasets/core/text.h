// Parsing small values given on the command line, with errors that name the option.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "datasets/core/error.h"

namespace pong {

// "10,30,50" -> {10, 30, 50}. Throws InputError "<option>: 'x' is not a number" or
// "<option>: empty list".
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
  return out;
}

}  // namespace pong
