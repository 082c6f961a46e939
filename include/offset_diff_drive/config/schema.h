// One parameter schema for every configuration of the stack (a YAML file, a node's private ROS
// parameters, a process's command-line flags, a dynamic_reconfigure request): each key once,
// with its type, unit, range, default and meaning, and one loader that converts, checks and
// reports. Values arrive as a YAML tree whatever their source (the ROS side converts its
// parameters into one; a flag is a scalar), so a key is parsed and checked by the same code
// wherever it was written.
//
// Messages name the section, the key's full path (a list item's key as `bands[0]/speed_min`),
// the value as it was written and where it came from. Defaults are the settings struct's own
// initialisers, so the table (markdown()) and the code cannot disagree.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "offset_diff_drive/config/error.h"

namespace odd::config {

constexpr double kInf = std::numeric_limits<double>::infinity();

/// What a loader does with a key the schema does not have.
enum class Unknown {
  kRefuse,  ///< config::Error naming it
  kReport,  ///< appended to the caller's list (a ROS node warns once); items of lists always refuse
};

/// A field as the table and the tests see it.
struct FieldInfo {
  std::string key;
  std::string type;  ///< "number", "integer", "bool", "string", "3 numbers", "list of maps"
  std::string unit;  ///< as the value is written ("s", "rad/s", "deg"); empty: none
  double lo = -std::numeric_limits<double>::infinity();  ///< range as written (each element)
  double hi = std::numeric_limits<double>::infinity();
  bool lo_open = false, hi_open = false;
  std::vector<std::string> choices;  ///< a string that must be one of these (empty: any)
  bool non_empty = false;            ///< a string that must not be empty
  bool required = false;             ///< must be given: no default
  std::string default_text;          ///< the default as written ("" when required)
  std::string doc;
  std::string rule;                  ///< a string's TextRule, as the range column states it

  /// The range as written: "[1, 65535]", "(0, 10]", ">= 0", "one of A, B", "non-empty", a
  /// string's rule ("an IPv4 address a.b.c.d"), "" for a bool.
  std::string rangeText() const;
  /// x lies in the range (open ends excluded; NaN never does).
  bool inRange(double x) const;
};

/// What a string key allows beyond its type: `rule` as the documents' range column says it,
/// `check` what is wrong with a value ("" when fine). The common ones are below.
struct TextRule {
  std::string rule;
  std::function<std::string(const std::string&)> check;
};
namespace rules {
TextRule ipv4();                 ///< a dotted quad, each part 0..255
TextRule frameName();            ///< a tf frame: non-empty, without spaces
TextRule orEmpty(TextRule rule);  ///< "" (none), or what rule allows
}  // namespace rules

/// A YAML file's document, read for a loader of this schema or any other. A missing file, a
/// syntax error and a key written twice in one map throw Error naming the file (and the key's
/// lines): yaml-cpp's lookup would take the first of two, a walk over the map (apply()) and
/// PyYAML (rosparam) the second, so a repeated key would decide silently and differently.
/// `what` says what the file is ("parameter file").
YAML::Node loadYamlFile(const std::string& path, const std::string& what);

namespace detail {

/// "section: 'path' = value": how every message about a value starts (where it came from,
/// from(origin), ends it).
std::string describe(const std::string& section, const std::string& path, const YAML::Node& v);
/// The scalar as written, or a flow dump of a list or map.
std::string written(const YAML::Node& v);
/// The conversions with their checks; each throws config::Error starting with describe().
double number(const YAML::Node& v, const FieldInfo& f, const std::string& section,
              const std::string& path, const std::string& origin);
long long integer(const YAML::Node& v, const FieldInfo& f, const std::string& section,
                  const std::string& path, const std::string& origin);
bool boolean(const YAML::Node& v, const std::string& section, const std::string& path,
             const std::string& origin);
std::string text(const YAML::Node& v, const FieldInfo& f, const std::string& section,
                 const std::string& path, const std::string& origin);
/// The shortest text that reads back as x, as YAML too (a point before an exponent: 1.0e-06).
std::string formatNumber(double x);
/// x to 12 digits, for messages about values converted back to their units (30, not
/// 29.999999999999996 deg).
std::string formatShort(double x);
std::string markdownTable(const std::vector<FieldInfo>& fields);
/// " (origin)", or nothing for an empty origin.
inline std::string from(const std::string& origin) {
  return origin.empty() ? "" : " (" + origin + ")";
}
/// " (keys: a, b, c)"
std::string keysHint(const std::vector<std::string>& keys);

template <typename X>
struct Identity {
  using type = X;
};

}  // namespace detail

template <typename S>
class Schema;
template <typename S>
std::vector<S> loadItems(const Schema<S>& item, const YAML::Node& v, const std::string& section,
                         const std::string& path, const std::string& origin,
                         std::size_t min_items = 0);

/// A settings struct T's keys. Build one per struct (a function returning a static Schema), then
/// load any number of sources onto a T.
template <typename T>
class Schema {
 public:
  /// A field under construction: its unit, range, meaning and so on, set in any order.
  class Field {
   public:
    Field& unit(const std::string& u) { info_.unit = u; return *this; }
    Field& doc(const std::string& d) { info_.doc = d; return *this; }
    /// Closed range [lo, hi] of the value as written (of each element for lists of numbers).
    Field& range(double lo, double hi) { info_.lo = lo; info_.hi = hi; return *this; }
    /// Excludes the low or the high end: (lo, hi], [lo, hi).
    Field& openLow() { info_.lo_open = true; return *this; }
    Field& openHigh() { info_.hi_open = true; return *this; }
    Field& choices(std::vector<std::string> c) { info_.choices = std::move(c); return *this; }
    Field& nonEmpty() { info_.non_empty = true; return *this; }
    Field& required() { info_.required = true; return *this; }
    /// Stored as the written value times s (written in degrees, kept in radians).
    Field& scale(double s) { scale_ = s; return *this; }
    /// The default when the struct's initialiser does not say it ("the parameter set's limit").
    Field& defaultText(const std::string& d) { default_override_ = d; return *this; }
    /// A string's rule beyond its type (config::rules), stated in the range column.
    Field& check(TextRule r) {
      info_.rule = r.rule;
      extra_ = [c = std::move(r.check)](const YAML::Node& v) {
        return c(v.IsScalar() ? v.Scalar() : "");
      };
      return *this;
    }
    const FieldInfo& info() const { return info_; }

   private:
    template <typename U>
    friend class Schema;
    using Reader = std::function<void(T&, const YAML::Node&, const Field&, const std::string&,
                                      const std::string&, const std::string&)>;
    FieldInfo info_;
    double scale_ = 1.0;
    std::string default_override_;
    std::function<std::string(const YAML::Node&)> extra_;
    Reader read_;  // (target, value, field, section, path, origin)
    std::function<YAML::Node(const T&, const Field&)> write_;
  };

  explicit Schema(std::string section) : section_(std::move(section)) {}
  const std::string& section() const { return section_; }

  /// Every field and rule of sub, for the part of T that at() gives (a struct inside T).
  template <typename S>
  void include(const Schema<S>& sub, typename detail::Identity<std::function<S*(T&)>>::type at) {
    for (const auto& sf : sub.fields_) {
      Field& f = add(sf->info_.key, sf->info_.type);
      f.info_ = sf->info_;
      f.scale_ = sf->scale_;
      f.default_override_ = sf->default_override_;
      f.extra_ = sf->extra_;
      const auto part = sf;  // the sub schema outlives this one (both are static)
      f.read_ = [at, part](T& t, const YAML::Node& v, const Field&, const std::string& section,
                           const std::string& path, const std::string& origin) {
        part->read_(*at(t), v, *part, section, path, origin);
      };
      f.write_ = [at, part](const T& t, const Field&) {
        return part->write_(*at(const_cast<T&>(t)), *part);
      };
    }
    for (const auto& r : sub.rules_) {
      rules_.push_back([at, r](const T& t) { return r(*at(const_cast<T&>(t))); });
    }
  }

  Field& number(const std::string& key, double T::*m) {
    return number(key, [m](T& t) { return &(t.*m); });
  }
  Field& number(const std::string& key, std::function<double*(T&)> at) {
    Field& f = add(key, "number");
    f.read_ = [at](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                   const std::string& path, const std::string& origin) {
      *at(t) = detail::number(v, fd.info_, section, path, origin) * fd.scale_;
    };
    f.write_ = [at](const T& t, const Field& fd) {
      // A field whose default has a name ("no limit") keeps it as a non-finite value: left out.
      const double x = *at(const_cast<T&>(t));
      if (!std::isfinite(x) && !fd.default_override_.empty()) return YAML::Node();
      return YAML::Node(detail::formatNumber(x / fd.scale_));
    };
    return f;
  }

  /// A number kept in another form (a period written in ms, kept in integer ns).
  Field& number(const std::string& key, std::function<double(const T&)> get,
                std::function<void(T&, double)> set) {
    Field& f = add(key, "number");
    f.read_ = [set](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                    const std::string& path, const std::string& origin) {
      set(t, detail::number(v, fd.info_, section, path, origin));
    };
    f.write_ = [get](const T& t, const Field&) { return YAML::Node(detail::formatNumber(get(t))); };
    return f;
  }

  /// A number that may be left out: absent (std::nullopt) means the default that the field's
  /// defaultText() names (e.g. "the parameter set's limit"), applied by the caller.
  Field& optionalNumber(const std::string& key, std::optional<double> T::*m) {
    Field& f = add(key, "number");
    f.read_ = [m](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                  const std::string& path, const std::string& origin) {
      t.*m = detail::number(v, fd.info_, section, path, origin) * fd.scale_;
    };
    f.write_ = [m](const T& t, const Field& fd) {
      return (t.*m) ? YAML::Node(detail::formatNumber(*(t.*m) / fd.scale_)) : YAML::Node();
    };
    return f;
  }

  template <typename I>
  Field& integer(const std::string& key, I T::*m) {
    return integer<I>(key, [m](T& t) { return &(t.*m); });
  }
  template <typename I>
  Field& integer(const std::string& key, typename detail::Identity<std::function<I*(T&)>>::type at) {
    Field& f = add(key, "integer");
    f.read_ = [at](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                   const std::string& path, const std::string& origin) {
      *at(t) = static_cast<I>(detail::integer(v, fd.info_, section, path, origin));
    };
    f.write_ = [at](const T& t, const Field&) {
      return YAML::Node(std::to_string(static_cast<long long>(*at(const_cast<T&>(t)))));
    };
    return f;
  }

  Field& boolean(const std::string& key, bool T::*m) {
    return boolean(key, [m](T& t) { return &(t.*m); });
  }
  Field& boolean(const std::string& key, std::function<bool*(T&)> at) {
    Field& f = add(key, "bool");
    f.read_ = [at](T& t, const YAML::Node& v, const Field&, const std::string& section,
                   const std::string& path, const std::string& origin) {
      *at(t) = detail::boolean(v, section, path, origin);
    };
    f.write_ = [at](const T& t, const Field&) {
      return YAML::Node(std::string(*at(const_cast<T&>(t)) ? "true" : "false"));
    };
    return f;
  }

  Field& text(const std::string& key, std::string T::*m) {
    return text(key, [m](T& t) { return &(t.*m); });
  }
  Field& text(const std::string& key, std::function<std::string*(T&)> at) {
    Field& f = add(key, "string");
    f.read_ = [at](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                   const std::string& path, const std::string& origin) {
      *at(t) = detail::text(v, fd.info_, section, path, origin);
    };
    f.write_ = [at](const T& t, const Field&) { return YAML::Node(*at(const_cast<T&>(t))); };
    return f;
  }

  /// Exactly N numbers, each in the field's range.
  template <std::size_t N>
  Field& numbers(const std::string& key, std::array<double, N> T::*m) {
    return numbers<N>(key, [m](T& t) { return &(t.*m); });
  }
  template <std::size_t N>
  Field& numbers(const std::string& key,
                 typename detail::Identity<std::function<std::array<double, N>*(T&)>>::type at) {
    Field& f = add(key, std::to_string(N) + " numbers");
    f.read_ = [at](T& t, const YAML::Node& v, const Field& fd, const std::string& section,
                   const std::string& path, const std::string& origin) {
      if (!v.IsSequence() || v.size() != N) {
        throw config::Error(detail::describe(section, path, v) + " must be a list of " +
                            std::to_string(N) + " numbers" + detail::from(origin));
      }
      std::array<double, N> out{};
      for (std::size_t i = 0; i < N; ++i) {
        const std::string at_i = path + "[" + std::to_string(i) + "]";
        out[i] = detail::number(v[i], fd.info_, section, at_i, origin) * fd.scale_;
      }
      *at(t) = out;
    };
    f.write_ = [at](const T& t, const Field& fd) {
      YAML::Node n(YAML::NodeType::Sequence);
      n.SetStyle(YAML::EmitterStyle::Flow);
      for (double x : *at(const_cast<T&>(t))) n.push_back(detail::formatNumber(x / fd.scale_));
      return n;
    };
    return f;
  }

  /// A list of maps, each read with the item schema (its unknown keys refused, its required
  /// keys enforced, its rules checked); at least min_items of them. The item schema must
  /// outlive this one (both are static).
  template <typename S>
  Field& list(const std::string& key,
              typename detail::Identity<std::function<std::vector<S>*(T&)>>::type at,
              const Schema<S>& item, std::size_t min_items = 0) {
    Field& f = add(key, "list of maps");
    if (min_items > 0) f.info_.lo = static_cast<double>(min_items);
    const Schema<S>* sub = &item;
    f.read_ = [at, sub, min_items](T& t, const YAML::Node& v, const Field&,
                                   const std::string& section, const std::string& path,
                                   const std::string& origin) {
      *at(t) = loadItems(*sub, v, section, path, origin, min_items);
    };
    f.write_ = [at, sub](const T& t, const Field&) {
      YAML::Node n(YAML::NodeType::Sequence);
      for (const S& x : *at(const_cast<T&>(t))) n.push_back(sub->toYaml(x));
      return n;
    };
    return f;
  }
  template <typename S>
  Field& list(const std::string& key, std::vector<S> T::*m, const Schema<S>& item,
              std::size_t min_items = 0) {
    return list<S>(key, [m](T& t) { return &(t.*m); }, item, min_items);
  }

  /// A rule over several fields, checked by validate() and for each list item: returns "" when
  /// it holds, else what is wrong, in the words and units of the keys as written.
  void rule(std::function<std::string(const T&)> r) { rules_.push_back(std::move(r)); }
  /// A default that depends on other keys, applied to each list item after its keys (e.g. a
  /// patch's mu_lateral that is its mu_rolling when not given): f(item, the item as written).
  void finish(std::function<void(T&, const YAML::Node&)> f) { finish_ = std::move(f); }

  /// The value a loader starts from: T's initialisers (a list item starts from these too).
  T defaults() const { return T{}; }

  /// Applies every key of the map `doc` onto *out: converted, range-checked, scaled. origin says
  /// where the values came from ("config/bridge.yaml", "parameters of /drive_node"). An unknown
  /// key is refused or, with Unknown::kReport, appended to *unknown_keys.
  void apply(const YAML::Node& doc, T* out, const std::string& origin,
             Unknown unknown = Unknown::kRefuse,
             std::vector<std::string>* unknown_keys = nullptr) const {
    if (!doc || doc.IsNull()) return;
    if (!doc.IsMap()) {
      throw config::Error(section_ + ": " + origin + " must be a map of keys, got " +
                          detail::written(doc));
    }
    for (const auto& kv : doc) {
      const std::string key = kv.first.as<std::string>();
      const Field* f = find(key);
      if (f) {
        read(*f, *out, kv.second, section_, key, origin);
      } else if (unknown == Unknown::kReport && unknown_keys) {
        unknown_keys->push_back(key);
      } else {
        throw config::Error(section_ + ": unknown key '" + key + "'" + detail::from(origin) +
                            "; keys: " + keyList());
      }
    }
  }

  /// One key's value (a command-line flag, a dynamic_reconfigure request), as apply() does it.
  void applyKey(const std::string& key, const YAML::Node& value, T* out,
                const std::string& origin) const {
    const Field* f = find(key);
    if (!f) throw config::Error(section_ + ": unknown key '" + key + "'" + detail::from(origin));
    read(*f, *out, value, section_, key, origin);
  }

  /// Throws config::Error for a required key that doc does not have.
  void requireKeys(const YAML::Node& doc, const std::string& origin) const {
    requireKeys(doc, section_, "", origin);
  }

  /// Every rule on t (the values themselves were checked as they were read).
  void validate(const T& t) const {
    for (const auto& r : rules_) {
      const std::string e = r(t);
      if (!e.empty()) throw config::Error(section_ + ": " + e);
    }
  }

  /// Reads every field of t back through its own checks: the defaults' test.
  void checkValues(const T& t, const std::string& origin) const {
    for (const auto& f : fields_) {
      T copy = t;
      const YAML::Node v = f->write_(t, *f);
      if (!v.IsNull()) read(*f, copy, v, section_, f->info_.key, origin);  // a left-out optional
    }
    validate(t);
  }

  /// t as a YAML map in the keys' order (--print-config, the parameters in effect).
  YAML::Node toYaml(const T& t) const {
    YAML::Node n(YAML::NodeType::Map);
    for (const auto& f : fields_) {
      const YAML::Node v = f->write_(t, *f);
      if (!v.IsNull()) n[f->info_.key] = v;  // a left-out optional stays out
    }
    return n;
  }
  /// One key of t as written (for messages and dynamic_reconfigure's view).
  YAML::Node valueOf(const T& t, const std::string& key) const {
    const Field* f = find(key);
    if (!f) throw std::logic_error(section_ + ": no key '" + key + "'");
    return f->write_(t, *f);
  }

  /// The fields with their defaults (T's initialisers unless a field says otherwise).
  std::vector<FieldInfo> fields() const {
    const T d = defaults();
    std::vector<FieldInfo> out;
    for (const auto& f : fields_) {
      FieldInfo i = f->info_;
      if (!f->default_override_.empty()) {
        i.default_text = f->default_override_;
      } else if (!i.required) {
        i.default_text = detail::written(f->write_(d, *f));
      }
      out.push_back(i);
    }
    return out;
  }
  const FieldInfo* field(const std::string& key) const {
    const Field* f = find(key);
    return f ? &f->info_ : nullptr;
  }
  /// The table for docs/: key, type, unit, range, default, meaning (Markdown).
  std::string markdown() const { return detail::markdownTable(fields()); }
  std::string keyList() const {
    std::string s;
    for (const auto& f : fields_) s += (s.empty() ? "" : ", ") + f->info_.key;
    return s;
  }

  /// One list item: its keys applied (unknown ones refused), required ones enforced, its rules
  /// checked; messages under `section` at `path` ("drive_node", "compensation_bands[0]").
  void loadItem(const YAML::Node& v, T* out, const std::string& section, const std::string& path,
                const std::string& origin) const {
    if (!v.IsMap()) {
      throw config::Error(detail::describe(section, path, v) + " must be a map with keys " +
                          keyList() + detail::from(origin));
    }
    for (const auto& kv : v) {
      const std::string key = kv.first.as<std::string>();
      const Field* f = find(key);
      if (!f) {
        throw config::Error(section + ": unknown key '" + path + "/" + key + "'" +
                            detail::from(origin) + "; keys: " + keyList());
      }
      read(*f, *out, kv.second, section, path + "/" + key, origin);
    }
    requireKeys(v, section, path, origin);
    if (finish_) finish_(*out, v);
    for (const auto& r : rules_) {
      const std::string e = r(*out);
      if (!e.empty())
        throw config::Error(section + ": '" + path + "': " + e + detail::from(origin));
    }
  }

 private:
  template <typename U>
  friend class Schema;

  Field& add(const std::string& key, const std::string& type) {
    if (find(key)) throw std::logic_error(section_ + ": key '" + key + "' defined twice");
    fields_.push_back(std::make_shared<Field>());
    fields_.back()->info_.key = key;
    fields_.back()->info_.type = type;
    return *fields_.back();
  }
  const Field* find(const std::string& key) const {
    for (const auto& f : fields_) {
      if (f->info_.key == key) return f.get();
    }
    return nullptr;
  }
  void read(const Field& f, T& t, const YAML::Node& v, const std::string& section,
            const std::string& path, const std::string& origin) const {
    f.read_(t, v, f, section, path, origin);
    if (f.extra_) {
      const std::string e = f.extra_(v);
      if (!e.empty())
        throw config::Error(detail::describe(section, path, v) + " " + e + detail::from(origin));
    }
  }
  void requireKeys(const YAML::Node& doc, const std::string& section, const std::string& path,
                   const std::string& origin) const {
    for (const auto& f : fields_) {
      if (f->info_.required && !(doc && doc.IsMap() && doc[f->info_.key])) {
        throw config::Error(section + ": missing key '" + path + (path.empty() ? "" : "/") +
                            f->info_.key + "'" + detail::from(origin) + "; keys: " + keyList());
      }
    }
  }

  std::string section_;
  std::vector<std::shared_ptr<Field>> fields_;
  std::vector<std::function<std::string(const T&)>> rules_;
  std::function<void(T&, const YAML::Node&)> finish_;
};

/// A list of maps read item by item with the item schema, as a list field reads it: messages
/// under `section` name `path[i]/key` (a file's nested list: "compensation.region").
template <typename S>
std::vector<S> loadItems(const Schema<S>& item, const YAML::Node& v, const std::string& section,
                         const std::string& path, const std::string& origin,
                         std::size_t min_items) {
  if (!v.IsSequence() || v.size() < min_items) {
    throw config::Error(detail::describe(section, path, v) + " must be a list of " +
                        (min_items ? "at least " + std::to_string(min_items) + " " : "") +
                        "maps with keys " + item.keyList() + detail::from(origin));
  }
  std::vector<S> out;
  for (std::size_t i = 0; i < v.size(); ++i) {
    S value = item.defaults();
    item.loadItem(v[i], &value, section, path + "[" + std::to_string(i) + "]", origin);
    out.push_back(value);
  }
  return out;
}

}  // namespace odd::config
