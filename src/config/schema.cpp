#include "offset_diff_drive/config/schema.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <map>
#include <sstream>

namespace odd::config {

std::string FieldInfo::rangeText() const {
  if (!rule.empty()) return rule;
  if (!choices.empty()) {
    std::string s = "one of ";
    for (size_t i = 0; i < choices.size(); ++i) s += (i ? ", " : "") + choices[i];
    return s;
  }
  if (type == "string" || type == "bool") return non_empty ? "non-empty" : "";
  if (type == "list of maps") return lo > 0 ? "at least " + detail::formatNumber(lo) + " items" : "";
  const bool has_lo = std::isfinite(lo), has_hi = std::isfinite(hi);
  if (has_lo && has_hi) {
    return std::string(lo_open ? "(" : "[") + detail::formatNumber(lo) + ", " +
           detail::formatNumber(hi) + (hi_open ? ")" : "]");
  }
  if (has_lo) return std::string(lo_open ? "> " : ">= ") + detail::formatNumber(lo);
  if (has_hi) return std::string(hi_open ? "< " : "<= ") + detail::formatNumber(hi);
  return "finite";
}

bool FieldInfo::inRange(double x) const {
  if (std::isnan(x)) return false;
  const bool above = lo_open ? x > lo : x >= lo;
  const bool below = hi_open ? x < hi : x <= hi;
  return above && below;
}

namespace rules {

TextRule ipv4() {
  return {"an IPv4 address a.b.c.d", [](const std::string& text) -> std::string {
            int parts = 0;
            std::size_t i = 0;
            while (i <= text.size()) {
              std::size_t j = i;
              while (j < text.size() && text[j] >= '0' && text[j] <= '9') ++j;
              if (j == i || j - i > 3 || std::stoi(text.substr(i, j - i)) > 255) break;
              ++parts;
              if (j == text.size()) return parts == 4 ? "" : "must be an IPv4 address a.b.c.d";
              if (text[j] != '.') break;
              i = j + 1;
            }
            return "must be an IPv4 address a.b.c.d (each 0..255)";
          }};
}

TextRule frameName() {
  return {"a frame name, no spaces", [](const std::string& s) -> std::string {
            if (s.empty() || s.find(' ') != std::string::npos) {
              return "must be a frame name without spaces";
            }
            return "";
          }};
}

TextRule orEmpty(TextRule r) {
  return {"\"\" (none) or " + r.rule, [c = std::move(r.check)](const std::string& s) {
            return s.empty() ? std::string() : c(s);
          }};
}

}  // namespace rules

namespace {
// Throws for the first key written twice in a map of `node` or of any map within it; `at` is
// the node's path ("" at the top, then `bands[0]/speed_min` as apply() names keys). Deeper than
// any configuration nests is refused too: an alias within its own anchor (`&a [*a]`) makes a
// tree without end.
void refuseRepeatedKeys(const YAML::Node& node, const std::string& at, const std::string& path,
                        int depth = 0) {
  constexpr int kDeepest = 32;
  if (depth > kDeepest && (node.IsSequence() || node.IsMap())) {
    throw Error(path + ": '" + at + "' nests deeper than " + std::to_string(kDeepest) +
                " levels (an alias within its own anchor?)");
  }
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      refuseRepeatedKeys(node[i], at + "[" + std::to_string(i) + "]", path, depth + 1);
    }
  } else if (node.IsMap()) {
    std::map<std::string, int> first_line;  // a key's text -> its line (1-based)
    for (const auto& kv : node) {
      const std::string child = kv.first.IsScalar() ? kv.first.Scalar() : "?";
      const std::string key = at.empty() ? child : at + "/" + child;
      const int line = kv.first.Mark().line + 1;
      if (kv.first.IsScalar()) {
        const auto [it, fresh] = first_line.emplace(child, line);
        if (!fresh) {
          throw Error(path + ":" + std::to_string(line) + ": key '" + key +
                      "' is written twice (first on line " + std::to_string(it->second) +
                      "): which one holds would depend on the reader");
        }
      }
      refuseRepeatedKeys(kv.second, key, path, depth + 1);
    }
  }
}
}  // namespace

YAML::Node loadYamlFile(const std::string& path, const std::string& what) {
  if (!std::filesystem::is_regular_file(path)) {
    throw Error(what + " '" + path + "' does not exist or is not a file");
  }
  YAML::Node doc;
  try {
    doc = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw Error(what + " '" + path + "' cannot be read");
  } catch (const YAML::Exception& e) {
    throw Error(path + ": YAML syntax error: " + e.what());
  }
  refuseRepeatedKeys(doc, "", path);
  return doc;
}

namespace detail {

std::string written(const YAML::Node& v) {
  if (!v || v.IsNull()) return "(nothing)";
  if (v.IsScalar()) return v.Scalar().empty() ? "\"\"" : v.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << v;
  return e.c_str();
}

std::string describe(const std::string& section, const std::string& path, const YAML::Node& v) {
  return section + ": '" + path + "' = " + written(v);
}

namespace {

std::string withUnit(const FieldInfo& f) {
  return f.unit.empty() ? "" : " " + f.unit;
}

// A number as YAML writes it: decimal, exponent, .inf, .nan (reported, not accepted).
bool parseNumber(const std::string& s, double* out) {
  if (s == ".inf" || s == ".Inf" || s == "+.inf") {
    *out = kInf;
    return true;
  }
  if (s == "-.inf" || s == "-.Inf") {
    *out = -kInf;
    return true;
  }
  if (s == ".nan" || s == ".NaN" || s == "nan" || s == "NaN") {
    *out = std::nan("");
    return true;
  }
  if (s.empty()) return false;
  char* end = nullptr;
  *out = std::strtod(s.c_str(), &end);
  return end && *end == '\0' && s.find_first_of("xX") == std::string::npos;
}

}  // namespace

double number(const YAML::Node& v, const FieldInfo& f, const std::string& section,
              const std::string& path, const std::string& origin) {
  double x = 0;
  if (!v.IsScalar() || !parseNumber(v.Scalar(), &x)) {
    throw config::Error(describe(section, path, v) + " must be a number" +
                        (f.unit.empty() ? "" : " (" + f.unit + ")") + from(origin));
  }
  if (!std::isfinite(x) || !f.inRange(x)) {
    throw config::Error(describe(section, path, v) + " is out of range: it must be " +
                        (std::isfinite(x) ? "" : "finite, ") + "in " + f.rangeText() + withUnit(f) +
                        from(origin));
  }
  return x;
}

long long integer(const YAML::Node& v, const FieldInfo& f, const std::string& section,
                  const std::string& path, const std::string& origin) {
  const std::string s = v.IsScalar() ? v.Scalar() : "";
  char* end = nullptr;
  errno = 0;
  const long long n = s.empty() ? 0 : std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || !end || *end != '\0' || errno == ERANGE) {
    throw config::Error(describe(section, path, v) + " must be an integer" +
                        (f.unit.empty() ? "" : " (" + f.unit + ")") + from(origin));
  }
  if (!f.inRange(static_cast<double>(n))) {
    throw config::Error(describe(section, path, v) + " is out of range: it must be in " +
                        f.rangeText() + withUnit(f) + from(origin));
  }
  return n;
}

bool boolean(const YAML::Node& v, const std::string& section, const std::string& path,
             const std::string& origin) {
  const std::string s = v.IsScalar() ? v.Scalar() : "";
  if (s == "true" || s == "True") return true;
  if (s == "false" || s == "False") return false;
  throw config::Error(describe(section, path, v) + " must be true or false" + from(origin));
}

std::string text(const YAML::Node& v, const FieldInfo& f, const std::string& section,
                 const std::string& path, const std::string& origin) {
  if (!v.IsScalar())
    throw config::Error(describe(section, path, v) + " must be a string" + from(origin));
  const std::string s = v.Scalar();
  if (f.non_empty && s.empty()) {
    throw config::Error(describe(section, path, v) + " must not be empty" + from(origin));
  }
  if (!f.choices.empty()) {
    bool ok = false;
    for (const std::string& c : f.choices) ok = ok || s == c;
    if (!ok)
      throw config::Error(describe(section, path, v) + " must be " + f.rangeText() + from(origin));
  }
  return s;
}

std::string formatShort(double x) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", x);
  return buf;
}

std::string formatNumber(double x) {
  if (std::isnan(x)) return ".nan";
  if (std::isinf(x)) return x > 0 ? ".inf" : "-.inf";
  char buf[40];
  // As many digits as the integer part has at least, so that 100 is "100", not "1e+02".
  const int digits = x == 0 ? 1 : static_cast<int>(std::floor(std::log10(std::abs(x)))) + 1;
  for (int p = std::clamp(digits, 1, 17); p <= 17; ++p) {
    std::snprintf(buf, sizeof buf, "%.*g", p, x);
    if (std::strtod(buf, nullptr) == x) break;
  }
  std::string s = buf;
  // A number stays the same number when read as YAML, by yaml-cpp and by PyYAML (rosparam,
  // tests/e2e), which takes an exponent without a point for a string: 1e-06 -> 1.0e-06.
  const std::size_t e = s.find('e');
  if (e != std::string::npos && s.find('.') == std::string::npos) s.insert(e, ".0");
  return s;
}

std::string keysHint(const std::vector<std::string>& keys) {
  std::string s;
  for (const std::string& k : keys) s += (s.empty() ? "" : ", ") + k;
  return " (keys: " + s + ")";
}

std::string markdownTable(const std::vector<FieldInfo>& fields) {
  std::ostringstream os;
  os << "| key | type | unit | range | default | meaning |\n|---|---|---|---|---|---|\n";
  for (const FieldInfo& f : fields) {
    std::string def = f.required ? "required" : f.default_text;
    if (def.empty()) def = "\"\"";
    os << "| `" << f.key << "` | " << f.type << " | " << f.unit << " | " << f.rangeText() << " | `"
       << def << "` | " << f.doc << " |\n";
  }
  return os.str();
}

}  // namespace detail
}  // namespace odd::config
