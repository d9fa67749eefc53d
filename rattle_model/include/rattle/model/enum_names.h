#pragma once
/// \file
/// EnumNames: the table of an enum's names, written once next to the enum.
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

namespace rattle {
namespace model {

/// The names of an enum's values, written once per enum (next to the enum) and used both ways:
/// to parse a settings field or a command-line word, and to print a value.
template <typename E>
class EnumNames {
 public:
  EnumNames(std::initializer_list<std::pair<const char*, E>> entries) : entries_(entries) {}
  /// The value named `name`, or null.
  const E* find(const std::string& name) const {
    for (const auto& e : entries_) {
      if (name == e.first) return &e.second;
    }
    return nullptr;
  }
  /// The name of `value` ("unknown" for a value not in the table).
  const char* name(E value) const {
    for (const auto& e : entries_) {
      if (e.second == value) return e.first;
    }
    return "unknown";
  }
  /// "a, b, c": the names in table order, for messages.
  std::string list() const {
    std::string out;
    for (const auto& e : entries_) out += (out.empty() ? "" : ", ") + std::string(e.first);
    return out;
  }

 private:
  std::vector<std::pair<const char*, E>> entries_;
};

}  // namespace model
}  // namespace rattle
