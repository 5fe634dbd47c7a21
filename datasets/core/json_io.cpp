#include "datasets/core/json_io.h"

#include <cmath>

#include "datasets/core/error.h"
#include "datasets/core/files.h"

namespace pong {

JsonReader JsonReader::from_string(const std::string& text, const std::string& name) {
  auto doc = std::make_shared<Json>();
  try {
    *doc = Json::parse(text);
  } catch (const Json::parse_error& e) {
    // e.what() reads "[json.exception.parse_error.101] parse error at line 3, column 5: ...".
    std::string msg = e.what();
    const auto pos = msg.find("parse error");
    throw InputError(name + ": malformed JSON: " + (pos == std::string::npos ? msg : msg.substr(pos)));
  }
  JsonReader r(*doc, name, "");
  r.doc_ = std::move(doc);
  return r;
}

JsonReader JsonReader::from_file(const std::filesystem::path& path) {
  return from_string(read_file(path), path.string());
}

void JsonReader::fail(const std::string& what) const {
  if (field_.empty()) throw InputError(file_ + ": " + what);
  throw InputError(file_ + ": " + field_ + ": " + what);
}

bool JsonReader::has(const std::string& key) const {
  return value_->is_object() && value_->contains(key) && !(*value_)[key].is_null();
}

JsonReader JsonReader::at(const std::string& key) const {
  if (!value_->is_object()) fail("expected an object");
  auto it = value_->find(key);
  const std::string child = field_.empty() ? key : field_ + "." + key;
  if (it == value_->end() || it->is_null()) {
    if (field_.empty()) throw InputError(file_ + ": " + key + ": missing");
    throw InputError(file_ + ": " + child + ": missing");
  }
  JsonReader r(*it, file_, child);
  r.doc_ = doc_;
  return r;
}

std::optional<JsonReader> JsonReader::find(const std::string& key) const {
  if (!has(key)) return std::nullopt;
  return at(key);
}

std::vector<JsonReader> JsonReader::items() const {
  if (!value_->is_array()) fail("expected an array");
  std::vector<JsonReader> out;
  out.reserve(value_->size());
  for (size_t i = 0; i < value_->size(); ++i) {
    JsonReader r((*value_)[i], file_, field_ + "[" + std::to_string(i) + "]");
    r.doc_ = doc_;
    out.push_back(std::move(r));
  }
  return out;
}

std::vector<std::string> JsonReader::keys() const {
  if (!value_->is_object()) fail("expected an object");
  std::vector<std::string> out;
  for (auto it = value_->begin(); it != value_->end(); ++it) out.push_back(it.key());
  return out;
}

double JsonReader::number() const {
  if (!value_->is_number()) fail("expected a number, got " + std::string(value_->type_name()));
  const double v = value_->get<double>();
  if (!std::isfinite(v)) fail("not a finite number");
  return v;
}

double JsonReader::number_or(const std::string& key, double fallback) const {
  return has(key) ? at(key).number() : fallback;
}

int64_t JsonReader::integer() const {
  if (!value_->is_number_integer()) {
    if (value_->is_number_float()) {
      const double v = value_->get<double>();
      if (std::isfinite(v) && v == std::floor(v)) return static_cast<int64_t>(v);
    }
    fail("expected an integer");
  }
  return value_->get<int64_t>();
}

bool JsonReader::boolean() const {
  if (!value_->is_boolean()) fail("expected true or false");
  return value_->get<bool>();
}

std::string JsonReader::string() const {
  if (!value_->is_string()) fail("expected a string, got " + std::string(value_->type_name()));
  return value_->get<std::string>();
}

std::string JsonReader::string_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? at(key).string() : fallback;
}

Eigen::MatrixXd JsonReader::matrix(int rows, int cols) const {
  auto row_items = items();
  if (static_cast<int>(row_items.size()) != rows)
    fail("expected " + std::to_string(rows) + " rows, got " + std::to_string(row_items.size()));
  Eigen::MatrixXd m(rows, cols);
  for (int r = 0; r < rows; ++r) {
    auto cells = row_items[r].items();
    if (static_cast<int>(cells.size()) != cols)
      row_items[r].fail("expected " + std::to_string(cols) + " columns, got " + std::to_string(cells.size()));
    for (int c = 0; c < cols; ++c) m(r, c) = cells[c].number();
  }
  return m;
}

Eigen::VectorXd JsonReader::vector(int size) const {
  auto cells = items();
  if (size >= 0 && static_cast<int>(cells.size()) != size)
    fail("expected " + std::to_string(size) + " numbers, got " + std::to_string(cells.size()));
  Eigen::VectorXd v(static_cast<Eigen::Index>(cells.size()));
  for (size_t i = 0; i < cells.size(); ++i) v[static_cast<Eigen::Index>(i)] = cells[i].number();
  return v;
}

void write_json_atomic(const std::filesystem::path& path, const Json& value, int indent) {
  write_file_atomic(path, value.dump(indent) + "\n");
}

Json to_json(const Eigen::MatrixXd& m) {
  Json rows = Json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    Json row = Json::array();
    for (Eigen::Index c = 0; c < m.cols(); ++c) row.push_back(m(r, c));
    rows.push_back(std::move(row));
  }
  return rows;
}

Json to_json_vector(const Eigen::VectorXd& v) {
  Json out = Json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) out.push_back(v[i]);
  return out;
}

}  // namespace pong
