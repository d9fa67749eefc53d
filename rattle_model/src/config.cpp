#include "rattle/model/config.h"

#include <cmath>
#include <sstream>

namespace rattle {
namespace model {

namespace {
std::string describe(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "'" + n.Scalar() + "'";
  if (n.IsSequence()) return "a list of " + std::to_string(n.size());
  return "a map";
}
std::string message(const std::string& file, const std::string& field, const std::string& expected,
                    const std::string& got) {
  std::ostringstream os;
  os << file << ": field '" << field << "': expected " << expected;
  if (!got.empty()) os << ", got " << got;
  return os.str();
}
}  // namespace

ConfigError::ConfigError(const std::string& file, const std::string& field, const std::string& expected,
                         const std::string& got)
    : std::runtime_error(message(file, field, expected, got)), file_(file), field_(field) {}

ConfigNode::ConfigNode(YAML::Node node, std::string file, std::string path)
    : node_(std::move(node)), file_(std::move(file)), path_(std::move(path)) {}

ConfigNode ConfigNode::loadFile(const std::string& file) {
  try {
    YAML::Node n = YAML::LoadFile(file);
    if (!n.IsMap()) {
      throw ConfigError(file, "<root>", "a YAML map", describe(n));
    }
    return ConfigNode(n, file, "");
  } catch (const YAML::BadFile&) {
    throw ConfigError(file, "<file>", "a readable YAML file", "a file that cannot be opened");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(file, "<syntax>", "valid YAML", e.what());
  }
}

std::string ConfigNode::fieldPath(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

void ConfigNode::fail(const std::string& key, const std::string& expected, const std::string& got) const {
  throw ConfigError(file_, fieldPath(key), expected, got);
}

bool ConfigNode::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

ConfigNode ConfigNode::operator[](const std::string& key) const {
  if (!node_.IsMap()) {
    throw ConfigError(file_, path_.empty() ? "<root>" : path_, "a map", describe(node_));
  }
  if (!has(key)) fail(key, "a value (required field is missing)");
  return ConfigNode(node_[key], file_, fieldPath(key));
}

ConfigNode ConfigNode::child(const std::string& key) const {
  return ConfigNode(node_.IsMap() ? node_[key] : YAML::Node(), file_, fieldPath(key));
}

ConfigNode ConfigNode::at(size_t i) const {
  return ConfigNode(node_[i], file_, path_ + "[" + std::to_string(i) + "]");
}

double ConfigNode::getDouble(const std::string& key) const {
  const YAML::Node n = (*this)[key].node_;
  double v = 0.0;
  if (!n.IsScalar() || !YAML::convert<double>::decode(n, v) || !std::isfinite(v)) {
    fail(key, "a finite number", describe(n));
  }
  return v;
}
double ConfigNode::getDoubleOr(const std::string& key, double fb) const { return has(key) ? getDouble(key) : fb; }

double ConfigNode::getPositive(const std::string& key) const {
  const double v = getDouble(key);
  if (!(v > 0.0)) fail(key, "a positive number", describe(node_[key]));
  return v;
}
double ConfigNode::getPositiveOr(const std::string& key, double fb) const { return has(key) ? getPositive(key) : fb; }
double ConfigNode::getNonNegative(const std::string& key) const {
  const double v = getDouble(key);
  if (!(v >= 0.0)) fail(key, "a non-negative number", describe(node_[key]));
  return v;
}
double ConfigNode::getNonNegativeOr(const std::string& key, double fb) const {
  return has(key) ? getNonNegative(key) : fb;
}

int ConfigNode::getInt(const std::string& key) const {
  const YAML::Node n = (*this)[key].node_;
  int v = 0;
  if (!n.IsScalar() || !YAML::convert<int>::decode(n, v)) fail(key, "an integer", describe(n));
  return v;
}
int ConfigNode::getIntOr(const std::string& key, int fb) const { return has(key) ? getInt(key) : fb; }
int ConfigNode::getIntInRange(const std::string& key, int lo, int hi) const {
  const int v = getInt(key);
  if (v < lo || v > hi) {
    fail(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", std::to_string(v));
  }
  return v;
}

bool ConfigNode::getBool(const std::string& key) const {
  const YAML::Node n = (*this)[key].node_;
  bool v = false;
  if (!n.IsScalar() || !YAML::convert<bool>::decode(n, v)) fail(key, "true or false", describe(n));
  return v;
}
bool ConfigNode::getBoolOr(const std::string& key, bool fb) const { return has(key) ? getBool(key) : fb; }

std::string ConfigNode::getString(const std::string& key) const {
  const YAML::Node n = (*this)[key].node_;
  if (!n.IsScalar()) fail(key, "a string", describe(n));
  return n.Scalar();
}
std::string ConfigNode::getStringOr(const std::string& key, const std::string& fb) const {
  return has(key) ? getString(key) : fb;
}

Eigen::VectorXd ConfigNode::getVector(const std::string& key, int n) const {
  const YAML::Node node = (*this)[key].node_;
  const std::string expected = "a list of " + std::to_string(n) + " finite numbers";
  if (!node.IsSequence() || static_cast<int>(node.size()) != n) fail(key, expected, describe(node));
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) {
    double d = 0.0;
    if (!node[i].IsScalar() || !YAML::convert<double>::decode(node[i], d) || !std::isfinite(d)) {
      fail(key, expected, "element " + std::to_string(i) + " = " + describe(node[i]));
    }
    v(i) = d;
  }
  return v;
}
Eigen::VectorXd ConfigNode::getVectorOr(const std::string& key, int n, const Eigen::VectorXd& fb) const {
  return has(key) ? getVector(key, n) : fb;
}
namespace {
// The elements of v must satisfy `ok`; the message names the first that does not.
template <typename Ok>
Eigen::VectorXd checkedElements(const ConfigNode& node, const std::string& key, const Eigen::VectorXd& v,
                                const char* what, Ok ok) {
  for (int i = 0; i < v.size(); ++i) {
    if (!ok(v(i))) {
      node.fail(key, "a list of " + std::to_string(v.size()) + " " + what + " numbers",
                "element " + std::to_string(i) + " = " + std::to_string(v(i)));
    }
  }
  return v;
}
}  // namespace

Eigen::VectorXd ConfigNode::getPositiveVector(const std::string& key, int n) const {
  return checkedElements(*this, key, getVector(key, n), "positive", [](double d) { return d > 0.0; });
}
Eigen::VectorXd ConfigNode::getPositiveVectorOr(const std::string& key, int n, const Eigen::VectorXd& fb) const {
  return has(key) ? getPositiveVector(key, n) : fb;
}
Eigen::VectorXd ConfigNode::getNonNegativeVector(const std::string& key, int n) const {
  return checkedElements(*this, key, getVector(key, n), "non-negative", [](double d) { return d >= 0.0; });
}
Eigen::VectorXd ConfigNode::getNonNegativeVectorOr(const std::string& key, int n, const Eigen::VectorXd& fb) const {
  return has(key) ? getNonNegativeVector(key, n) : fb;
}

Eigen::Quaterniond ConfigNode::getQuatXyzw(const std::string& key) const {
  const Eigen::VectorXd v = getVector(key, 4);
  const Eigen::Quaterniond q(v(3), v(0), v(1), v(2));
  if (q.norm() < 1e-9) fail(key, "a non-zero quaternion [x, y, z, w]", "zero norm");
  if (!isUnitQuaternion(q)) fail(key, "a unit quaternion [x, y, z, w]", "norm " + std::to_string(q.norm()));
  return q.normalized();
}
Eigen::Quaterniond ConfigNode::getQuatXyzwOr(const std::string& key, const Eigen::Quaterniond& fb) const {
  return has(key) ? getQuatXyzw(key) : fb;
}

std::string dirName(const std::string& path) {
  const auto pos = path.find_last_of('/');
  return pos == std::string::npos ? std::string() : path.substr(0, pos);
}

std::string resolveRelative(const std::string& base_file, const std::string& path) {
  if (path.empty() || path[0] == '/') return path;
  const std::string dir = dirName(base_file);
  return dir.empty() ? path : dir + "/" + path;
}

}  // namespace model
}  // namespace rattle
