// A small JSON Schema validator for the subset configs/schema/quadsim.config.schema.json uses:
// type, properties, required, additionalProperties (bool or schema), items, minItems, maxItems,
// minimum, exclusiveMinimum, maximum, exclusiveMaximum, enum, oneOf, and $ref to "#/$defs/NAME".
// Annotations ($schema, $id, $comment, title, description, default, $defs) are ignored. Any other
// keyword makes the validator throw, so the schema cannot rely on something that is silently skipped.
// Records which schema properties a document used (coverage), to check that the schema has no key
// that the shipped or test documents never exercise.
#pragma once

#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace quadsim::testing {

class SchemaValidator {
 public:
  explicit SchemaValidator(nlohmann::json schema) : root_(std::move(schema)) { check_keywords(root_, "#"); }
  SchemaValidator(const SchemaValidator&) = delete;  // location_ holds pointers into root_
  SchemaValidator& operator=(const SchemaValidator&) = delete;

  /// Errors of `doc` against the schema at `pointer` ("" is the root, "#/$defs/vehicle" a definition).
  std::vector<std::string> validate(const nlohmann::json& doc, const std::string& pointer = "") {
    std::vector<std::string> errors;
    check(resolve(pointer.empty() ? "#" : pointer), doc, "", errors, true);
    return errors;
  }

  /// "schema-location/property" of every property declared in the schema.
  std::set<std::string> declared_properties() const {
    std::set<std::string> out;
    collect(root_, "#", out);
    return out;
  }
  /// The declared properties some validated (and valid) document set.
  const std::set<std::string>& used_properties() const { return used_; }

 private:
  nlohmann::json root_;
  std::set<std::string> used_;
  std::map<const nlohmann::json*, std::string> location_;

  static bool is_integer(const nlohmann::json& v) {
    if (v.is_number_integer()) return true;
    if (!v.is_number_float()) return false;
    const double x = v.get<double>();
    return std::isfinite(x) && std::floor(x) == x;
  }
  static bool has_type(const nlohmann::json& v, const std::string& t) {
    if (t == "object") return v.is_object();
    if (t == "array") return v.is_array();
    if (t == "string") return v.is_string();
    if (t == "boolean") return v.is_boolean();
    if (t == "null") return v.is_null();
    if (t == "number") return v.is_number();
    if (t == "integer") return is_integer(v);
    throw std::invalid_argument("schema: unknown type " + t);
  }
  static std::string at(const std::string& path) { return path.empty() ? "(top level)" : path; }

  const nlohmann::json& resolve(const std::string& ref) const {
    if (ref == "#") return root_;
    const std::string prefix = "#/$defs/";
    if (ref.rfind(prefix, 0) != 0) throw std::invalid_argument("schema: unsupported $ref " + ref);
    const std::string name = ref.substr(prefix.size());
    if (!root_.contains("$defs") || !root_["$defs"].contains(name))
      throw std::invalid_argument("schema: dangling $ref " + ref);
    return root_["$defs"][name];
  }

  void check_keywords(const nlohmann::json& s, const std::string& where) {
    static const std::set<std::string> known = {
        "$schema", "$id",      "$comment", "title",    "description",      "default",  "$defs",   "$ref",
        "type",    "properties", "required", "additionalProperties", "items",  "minItems", "maxItems",
        "minimum", "exclusiveMinimum", "maximum", "exclusiveMaximum", "enum", "oneOf"};
    if (s.is_boolean()) return;
    if (!s.is_object()) throw std::invalid_argument("schema: " + where + " is not a schema");
    location_[&s] = where;
    for (auto it = s.begin(); it != s.end(); ++it) {
      if (!known.count(it.key())) throw std::invalid_argument("schema: unsupported keyword " + it.key() + " at " + where);
    }
    if (s.contains("$ref")) resolve(s["$ref"].get<std::string>());
    if (s.contains("properties"))
      for (auto it = s["properties"].begin(); it != s["properties"].end(); ++it)
        check_keywords(it.value(), where + "/properties/" + it.key());
    if (s.contains("additionalProperties")) check_keywords(s["additionalProperties"], where + "/additionalProperties");
    if (s.contains("items")) check_keywords(s["items"], where + "/items");
    if (s.contains("oneOf"))
      for (std::size_t i = 0; i < s["oneOf"].size(); ++i) check_keywords(s["oneOf"][i], where + "/oneOf/" + std::to_string(i));
    if (s.contains("$defs"))
      for (auto it = s["$defs"].begin(); it != s["$defs"].end(); ++it) check_keywords(it.value(), "#/$defs/" + it.key());
  }

  void collect(const nlohmann::json& s, const std::string& where, std::set<std::string>& out) const {
    if (!s.is_object()) return;
    if (s.contains("properties"))
      for (auto it = s["properties"].begin(); it != s["properties"].end(); ++it) {
        out.insert(where + "/" + it.key());
        collect(it.value(), where + "/properties/" + it.key(), out);
      }
    if (s.contains("items")) collect(s["items"], where + "/items", out);
    if (s.contains("oneOf"))
      for (std::size_t i = 0; i < s["oneOf"].size(); ++i) collect(s["oneOf"][i], where + "/oneOf/" + std::to_string(i), out);
    if (s.contains("$defs"))
      for (auto it = s["$defs"].begin(); it != s["$defs"].end(); ++it) collect(it.value(), "#/$defs/" + it.key(), out);
  }

  /// `record`: note used properties (off inside oneOf branches until the matching branch is known).
  void check(const nlohmann::json& s, const nlohmann::json& v, const std::string& path, std::vector<std::string>& errors,
             bool record) {
    using nlohmann::json;
    if (s.is_boolean()) {
      if (!s.get<bool>()) errors.push_back(at(path) + ": not allowed");
      return;
    }
    if (s.contains("$ref")) check(resolve(s["$ref"].get<std::string>()), v, path, errors, record);
    if (s.contains("type")) {
      const json& t = s["type"];
      bool ok = false;
      if (t.is_string()) ok = has_type(v, t.get<std::string>());
      else
        for (const auto& e : t) ok = ok || has_type(v, e.get<std::string>());
      if (!ok) {
        errors.push_back(at(path) + ": must be of type " + t.dump() + " (got " + v.dump() + ")");
        return;
      }
    }
    if (s.contains("enum")) {
      bool ok = false;
      for (const auto& e : s["enum"]) ok = ok || e == v;
      if (!ok) errors.push_back(at(path) + ": must be one of " + s["enum"].dump());
    }
    if (v.is_number()) {
      const double x = v.get<double>();
      if (s.contains("minimum") && !(x >= s["minimum"].get<double>()))
        errors.push_back(at(path) + ": must be >= " + s["minimum"].dump());
      if (s.contains("exclusiveMinimum") && !(x > s["exclusiveMinimum"].get<double>()))
        errors.push_back(at(path) + ": must be > " + s["exclusiveMinimum"].dump());
      if (s.contains("maximum") && !(x <= s["maximum"].get<double>()))
        errors.push_back(at(path) + ": must be <= " + s["maximum"].dump());
      if (s.contains("exclusiveMaximum") && !(x < s["exclusiveMaximum"].get<double>()))
        errors.push_back(at(path) + ": must be < " + s["exclusiveMaximum"].dump());
    }
    if (v.is_array()) {
      if (s.contains("minItems") && v.size() < s["minItems"].get<std::size_t>())
        errors.push_back(at(path) + ": must have at least " + s["minItems"].dump() + " items");
      if (s.contains("maxItems") && v.size() > s["maxItems"].get<std::size_t>())
        errors.push_back(at(path) + ": must have at most " + s["maxItems"].dump() + " items");
      if (s.contains("items"))
        for (std::size_t i = 0; i < v.size(); ++i)
          check(s["items"], v[i], path + "[" + std::to_string(i) + "]", errors, record);
    }
    if (v.is_object()) {
      if (s.contains("required"))
        for (const auto& k : s["required"])
          if (!v.contains(k.get<std::string>()))
            errors.push_back(at(path) + ": required property " + k.dump() + " is missing");
      const json* props = s.contains("properties") ? &s["properties"] : nullptr;
      for (auto it = v.begin(); it != v.end(); ++it) {
        const std::string child = path.empty() ? it.key() : path + "." + it.key();
        if (props && props->contains(it.key())) {
          if (record) used_.insert(location_.at(&s) + "/" + it.key());
          check((*props)[it.key()], it.value(), child, errors, record);
        } else if (s.contains("additionalProperties")) {
          check(s["additionalProperties"], it.value(), child, errors, record);
        }
      }
    }
    if (s.contains("oneOf")) {
      std::vector<std::size_t> matches;
      std::vector<std::string> branch_errors;
      for (std::size_t i = 0; i < s["oneOf"].size(); ++i) {
        std::vector<std::string> e;
        check(s["oneOf"][i], v, path, e, false);
        if (e.empty()) matches.push_back(i);
        else branch_errors.push_back("[" + std::to_string(i) + "] " + e.front());
      }
      if (matches.size() == 1) {
        std::vector<std::string> e;
        if (record) check(s["oneOf"][matches[0]], v, path, e, true);  // record the used properties
      } else if (matches.empty()) {
        std::string detail;
        for (const auto& b : branch_errors) detail += "; " + b;
        errors.push_back(at(path) + ": matches none of oneOf" + detail);
      } else {
        errors.push_back(at(path) + ": matches " + std::to_string(matches.size()) + " branches of oneOf");
      }
    }
  }
};

}  // namespace quadsim::testing
