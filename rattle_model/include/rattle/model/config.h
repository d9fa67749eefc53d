#pragma once
/// \file
/// Typed YAML reading with errors that name the file, the field and what was expected.
/// Every settings struct in the project is loaded through these helpers, so a bad config file
/// stops start-up with one message such as
///   `config/estimator.yaml: field 'measurement_noise.velocity_sigma': expected a positive number, got '-1'`.
#include <stdexcept>
#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "rattle/model/enum_names.h"
#include "rattle/model/types.h"

namespace rattle {
namespace model {

/// Thrown for any malformed configuration; what() is the complete message for the user.
class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& file, const std::string& field, const std::string& expected,
              const std::string& got = "");
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  std::string field_;
};

/// A YAML node plus the file it came from and its dotted path, for error messages.
class ConfigNode {
 public:
  ConfigNode(YAML::Node node, std::string file, std::string path = "");
  /// Loads a file; throws ConfigError naming the file on I/O or syntax errors.
  static ConfigNode loadFile(const std::string& file);

  bool has(const std::string& key) const;
  /// Child that must exist (throws ConfigError otherwise).
  ConfigNode operator[](const std::string& key) const;
  /// Child or an undefined node (use has() first, or the get*Or accessors).
  ConfigNode child(const std::string& key) const;

  double getDouble(const std::string& key) const;
  double getDoubleOr(const std::string& key, double fallback) const;
  double getPositive(const std::string& key) const;  ///< > 0 and finite
  double getPositiveOr(const std::string& key, double fallback) const;
  double getNonNegative(const std::string& key) const;
  double getNonNegativeOr(const std::string& key, double fallback) const;
  int getInt(const std::string& key) const;
  int getIntOr(const std::string& key, int fallback) const;
  /// An integer in [lo, hi].
  int getIntInRange(const std::string& key, int lo, int hi) const;
  bool getBool(const std::string& key) const;
  bool getBoolOr(const std::string& key, bool fallback) const;
  std::string getString(const std::string& key) const;
  std::string getStringOr(const std::string& key, const std::string& fallback) const;
  /// The value whose name in `names` is the field's string (an error lists the names).
  template <typename E>
  E getEnum(const std::string& key, const EnumNames<E>& names) const {
    const std::string v = getString(key);
    const E* e = names.find(v);
    if (e == nullptr) fail(key, "one of [" + names.list() + "]", "'" + v + "'");
    return *e;
  }
  template <typename E>
  E getEnumOr(const std::string& key, const EnumNames<E>& names, E fallback) const {
    return has(key) ? getEnum(key, names) : fallback;
  }
  /// A list of exactly n finite numbers.
  Eigen::VectorXd getVector(const std::string& key, int n) const;
  Eigen::VectorXd getVectorOr(const std::string& key, int n, const Eigen::VectorXd& fallback) const;
  Vec3 getVec3(const std::string& key) const { return getVector(key, 3); }
  Vec3 getVec3Or(const std::string& key, const Vec3& fallback) const { return getVectorOr(key, 3, fallback); }
  /// A list of n positive numbers.
  Eigen::VectorXd getPositiveVector(const std::string& key, int n) const;
  Eigen::VectorXd getPositiveVectorOr(const std::string& key, int n, const Eigen::VectorXd& fallback) const;
  /// A list of n non-negative numbers.
  Eigen::VectorXd getNonNegativeVector(const std::string& key, int n) const;
  Eigen::VectorXd getNonNegativeVectorOr(const std::string& key, int n, const Eigen::VectorXd& fallback) const;
  /// A quaternion written [x, y, z, w] (ROS order), normalised; rejects a zero-norm value.
  Eigen::Quaterniond getQuatXyzw(const std::string& key) const;
  Eigen::Quaterniond getQuatXyzwOr(const std::string& key, const Eigen::Quaterniond& fallback) const;

  bool isSequence() const { return node_.IsSequence(); }
  bool isMap() const { return node_.IsMap(); }
  size_t size() const { return node_.size(); }
  /// i-th element of a sequence.
  ConfigNode at(size_t i) const;

  /// Throws ConfigError for `key` with `expected` (for checks done by the caller).
  [[noreturn]] void fail(const std::string& key, const std::string& expected, const std::string& got = "") const;

  const std::string& file() const { return file_; }
  std::string fieldPath(const std::string& key) const;
  const YAML::Node& raw() const { return node_; }

 private:
  YAML::Node node_;
  std::string file_;
  std::string path_;
};

/// Directory part of a path ("" for none), and a path resolved relative to a file's directory.
std::string dirName(const std::string& path);
std::string resolveRelative(const std::string& base_file, const std::string& path);

}  // namespace model
}  // namespace rattle
