// JSON reading with errors that name the file and the field (nlohmann::json underneath).
//
//   JsonReader r = JsonReader::from_file("capture/transforms.json");
//   double fx = r.at("fl_x").number();                 // "…/transforms.json: fl_x: missing"
//   for (auto f : r.at("frames").items()) f.at("file_path").string();   // "…: frames[3].file_path: …"
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace pong {

using Json = nlohmann::json;

// A view of one JSON value that remembers where it came from, so every error names file and field.
class JsonReader {
 public:
  JsonReader(const Json& value, std::string file, std::string field)
      : value_(&value), file_(std::move(file)), field_(std::move(field)) {}

  // Parses a file (throws IoError if unreadable, InputError with line/column if malformed) and keeps
  // the document alive for the readers derived from it.
  static JsonReader from_file(const std::filesystem::path& path);
  static JsonReader from_string(const std::string& text, const std::string& name);

  bool has(const std::string& key) const;
  JsonReader at(const std::string& key) const;  // throws "missing" if absent
  std::optional<JsonReader> find(const std::string& key) const;
  std::vector<JsonReader> items() const;         // array elements; throws if not an array
  std::vector<std::string> keys() const;         // object keys; throws if not an object

  double number() const;                         // finite number; throws on NaN / non-number
  double number_or(const std::string& key, double fallback) const;
  int64_t integer() const;
  bool boolean() const;
  std::string string() const;
  std::string string_or(const std::string& key, const std::string& fallback) const;
  Eigen::MatrixXd matrix(int rows, int cols) const;  // nested arrays, rows x cols
  Eigen::VectorXd vector(int size = -1) const;       // flat array of numbers; size -1 = any

  [[noreturn]] void fail(const std::string& what) const;  // InputError "file: field: what"
  const Json& raw() const { return *value_; }
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::shared_ptr<const Json> doc_;  // keeps a parsed document alive
  const Json* value_;
  std::string file_;
  std::string field_;
};

// Serialises with a trailing newline and writes atomically.
void write_json_atomic(const std::filesystem::path& path, const Json& value, int indent = 2);

// Eigen <-> JSON arrays (row-major nested arrays for matrices).
Json to_json(const Eigen::MatrixXd& m);
Json to_json_vector(const Eigen::VectorXd& v);

}  // namespace pong
