#include "json_reader.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "counterpoise/design/parse.hpp"

namespace counterpoise {

namespace {
std::string composeMessage(const std::string& file, const std::string& path, const std::string& problem) {
  std::string m = file.empty() ? std::string("<input>") : file;
  m += ": ";
  if (!path.empty()) m += "at " + path + ": ";
  m += problem;
  return m;
}
}  // namespace

InputError::InputError(std::string file, std::string json_path, std::string expected)
    : std::runtime_error(composeMessage(file, json_path, expected)),
      file_(std::move(file)),
      json_path_(std::move(json_path)),
      expected_(std::move(expected)) {}

std::string closestMatch(const std::string& word, const std::vector<std::string>& candidates) {
  auto lower = [](std::string s) {
    for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
  };
  const std::string w = lower(word);
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const auto& cand : candidates) {
    const std::string c = lower(cand);
    // Levenshtein distance, two rows.
    std::vector<std::size_t> prev(c.size() + 1), cur(c.size() + 1);
    for (std::size_t j = 0; j <= c.size(); ++j) prev[j] = j;
    for (std::size_t i = 1; i <= w.size(); ++i) {
      cur[0] = i;
      for (std::size_t j = 1; j <= c.size(); ++j) {
        const std::size_t sub = prev[j - 1] + (w[i - 1] == c[j - 1] ? 0 : 1);
        cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
      }
      std::swap(prev, cur);
    }
    std::size_t d = prev[c.size()];
    // A key that is a prefix or suffix of a candidate (e.g. "mass" for "mass_kg") is a good hint.
    if (!w.empty() && (c.rfind(w, 0) == 0 || (c.size() > w.size() && c.compare(c.size() - w.size(), w.size(), w) == 0)))
      d = std::min<std::size_t>(d, 1);
    if (d < best_d) {
      best_d = d;
      best = cand;
    }
  }
  const std::size_t limit = std::max<std::size_t>(2, w.size() / 3);
  return best_d <= limit ? best : std::string();
}

namespace detail {

std::string pointerChild(const std::string& parent, const std::string& key) {
  std::string esc;
  for (char c : key) {
    if (c == '~')
      esc += "~0";
    else if (c == '/')
      esc += "~1";
    else
      esc += c;
  }
  return parent + "/" + esc;
}

std::string pointerIndex(const std::string& parent, std::size_t index) {
  return parent + "/" + std::to_string(index);
}

namespace {

// SAX handler that builds the DOM and tracks the JSON path of the value being read, so that a
// syntax error (a NaN literal, a missing comma) can be reported at its path.
class PathTrackingBuilder {
 public:
  PathTrackingBuilder(const std::string& file, const std::string& text) : file_(file), text_(text) {}
  Json result;

  bool null() { return put(Json(nullptr)); }
  bool boolean(bool v) { return put(Json(v)); }
  bool number_integer(Json::number_integer_t v) { return put(Json(v)); }
  bool number_unsigned(Json::number_unsigned_t v) { return put(Json(v)); }
  bool number_float(Json::number_float_t v, const std::string&) { return put(Json(v)); }
  bool string(std::string& v) { return put(Json(v)); }
  bool binary(Json::binary_t& v) { return put(Json(v)); }
  bool start_object(std::size_t) {
    checkDepth();
    Json* node = placeContainer(Json::object());
    stack_.push_back(Frame{node, last_path_, false, {}, false});
    return true;
  }
  bool key(std::string& k) {
    Frame& f = stack_.back();
    const std::string p = pointerChild(f.path, k);
    if (f.node->contains(k))
      throw InputError(file_, p, "the key \"" + k + "\" appears twice in one object; keep one");
    f.pending_key = k;
    f.key_pending = true;
    return true;
  }
  bool end_object() {
    stack_.pop_back();
    return true;
  }
  bool start_array(std::size_t) {
    checkDepth();
    Json* node = placeContainer(Json::array());
    stack_.push_back(Frame{node, last_path_, true, {}, false});
    return true;
  }
  bool end_array() {
    stack_.pop_back();
    return true;
  }
  bool parse_error(std::size_t position, const std::string&, const nlohmann::json::exception& ex) {
    std::string msg = ex.what();
    auto pos = msg.find("parse error");
    if (pos != std::string::npos)
      msg = msg.substr(pos);
    else if ((pos = msg.find("] ")) != std::string::npos)
      msg = "problem: " + msg.substr(pos + 2);
    if (msg.find("number overflow") != std::string::npos)
      throw InputError(file_, currentPath(), "expected a finite number; this one overflows a double");
    std::string hint;
    // Look at the text where the parser stopped: NaN and Infinity are common in exported files.
    const std::size_t from = position > 8 ? position - 8 : 0;
    const std::string around = text_.substr(from, 16);
    for (const char* word : {"NaN", "nan", "Infinity", "inf", "Inf"})
      if (around.find(word) != std::string::npos) {
        hint = " (NaN and Infinity are not JSON numbers: write a finite number)";
        break;
      }
    throw InputError(file_, currentPath(), "expected valid JSON, but the file has a " + msg + hint);
  }

 private:
  struct Frame {
    Json* node;
    std::string path;
    bool array;
    std::string pending_key;
    bool key_pending;
  };

  // No design needs deep nesting; a cap keeps hostile files from costing memory (each level keeps its path).
  void checkDepth() const {
    if (stack_.size() >= 64) throw InputError(file_, currentPath().substr(0, 200) + "...", "expected JSON nested at most 64 levels deep");
  }

  std::string currentPath() const {
    if (stack_.empty()) return "";
    const Frame& f = stack_.back();
    if (f.array) return pointerIndex(f.path, f.node->size());
    return f.key_pending ? pointerChild(f.path, f.pending_key) : f.path;
  }

  Json* placeContainer(Json&& v) {
    last_path_ = currentPath();
    return place(std::move(v));
  }
  bool put(Json&& v) {
    last_path_ = currentPath();
    place(std::move(v));
    return true;
  }
  Json* place(Json&& v) {
    if (stack_.empty()) {
      result = std::move(v);
      return &result;
    }
    Frame& f = stack_.back();
    if (f.array) {
      f.node->push_back(std::move(v));
      return &f.node->back();
    }
    Json& slot = (*f.node)[f.pending_key];
    slot = std::move(v);
    f.key_pending = false;
    return &slot;
  }

  const std::string& file_;
  const std::string& text_;
  std::vector<Frame> stack_;
  std::string last_path_;
};

}  // namespace

Json parseJsonWithPaths(const std::string& text, const std::string& file) {
  PathTrackingBuilder builder(file, text);
  Json::sax_parse(text, &builder);
  return std::move(builder.result);
}

std::string formatNumber(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string describe(const Json& v) {
  switch (v.type()) {
    case Json::value_t::null: return "null";
    case Json::value_t::boolean: return v.get<bool>() ? "true" : "false";
    case Json::value_t::string: {
      std::string s = v.get<std::string>();
      if (s.size() > 40) s = s.substr(0, 37) + "...";
      return "the string \"" + s + "\"";
    }
    case Json::value_t::object: return "an object";
    case Json::value_t::array: return "an array of " + std::to_string(v.size());
    case Json::value_t::number_float: {
      const double d = v.get<double>();
      if (!std::isfinite(d)) return "a number too large to represent";
      std::ostringstream os;
      os.precision(10);
      os << d;
      return os.str();
    }
    default: return v.dump();
  }
}

void Cursor::fail(const std::string& expected) const { throw InputError(*file_, path_, expected); }

void Cursor::requireObject() const {
  if (!v_->is_object()) fail("expected an object, got " + describe(*v_));
}

namespace {
// An unknown key as a message shows it: a long one cut to its first 60 bytes (at a UTF-8
// character boundary) and its length, so that one bad key cannot flood the terminal.
std::string shownKey(const std::string& key) {
  if (key.size() <= 80) return key;
  std::size_t n = 60;
  while (n > 0 && (static_cast<unsigned char>(key[n]) & 0xC0) == 0x80) --n;
  return key.substr(0, n) + "... (" + std::to_string(key.size()) + " bytes)";
}
}  // namespace

void Cursor::allowOnlyKeys(const std::vector<std::string>& allowed) const {
  requireObject();
  for (auto it = v_->begin(); it != v_->end(); ++it) {
    if (std::find(allowed.begin(), allowed.end(), it.key()) != allowed.end()) continue;
    std::string msg = "unknown key \"" + shownKey(it.key()) + "\"";
    const std::string hint = closestMatch(it.key(), allowed);
    if (!hint.empty()) msg += "; did you mean \"" + hint + "\"?";
    msg += " (allowed here:";
    for (const auto& a : allowed) msg += " " + a;
    msg += ")";
    throw InputError(*file_, pointerChild(path_, shownKey(it.key())), msg);
  }
}

bool Cursor::has(const std::string& key) const { return v_->is_object() && v_->contains(key); }

Cursor Cursor::at(const std::string& key) const {
  requireObject();
  auto it = v_->find(key);
  if (it == v_->end()) throw InputError(*file_, pointerChild(path_, key), "missing required key \"" + key + "\"");
  return Cursor(*it, pointerChild(path_, key), *file_);
}

std::size_t Cursor::arraySize(std::size_t min_size, std::size_t max_size) const {
  if (!v_->is_array()) fail("expected an array, got " + describe(*v_));
  const std::size_t n = v_->size();
  if (n < min_size || n > max_size) {
    std::string want = min_size == max_size ? "exactly " + std::to_string(min_size)
                                            : "between " + std::to_string(min_size) + " and " + std::to_string(max_size);
    fail("expected an array of " + want + " entries, got " + std::to_string(n));
  }
  return n;
}

Cursor Cursor::at(std::size_t index) const {
  return Cursor((*v_)[index], pointerIndex(path_, index), *file_);
}

double Cursor::number(double scale) const {
  if (!v_->is_number()) fail("expected a number, got " + describe(*v_));
  const double d = v_->get<double>();
  if (!std::isfinite(d)) fail("expected a finite number, got " + describe(*v_));
  // Physical inputs never need more; larger values overflow once multiplied together.
  if (std::abs(d) > 1e12) fail("expected a number of at most 1e12 in magnitude, got " + describe(*v_));
  return d * scale;
}

double Cursor::positive(double scale) const {
  const double d = number(1.0);
  if (!(d > 0)) fail("expected a positive number, got " + describe(*v_));
  return d * scale;
}

double Cursor::nonNegative(double scale) const {
  const double d = number(1.0);
  if (d < 0) fail("expected a number >= 0, got " + describe(*v_));
  return d * scale;
}

double Cursor::fraction() const {
  const double d = number(1.0);
  if (d < 0 || d > 1) fail("expected a fraction between 0 and 1, got " + describe(*v_));
  return d;
}

std::string Cursor::string() const {
  if (!v_->is_string()) fail("expected a string, got " + describe(*v_));
  return v_->get<std::string>();
}

std::string Cursor::oneOf(const std::vector<std::string>& choices) const {
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "\"" : ", \"") + c + "\"";
  if (!v_->is_string()) fail("expected one of " + list + ", got " + describe(*v_));
  const std::string s = v_->get<std::string>();
  if (std::find(choices.begin(), choices.end(), s) != choices.end()) return s;
  std::string msg = "expected one of " + list + ", got \"" + s + "\"";
  const std::string hint = closestMatch(s, choices);
  if (!hint.empty()) msg += "; did you mean \"" + hint + "\"?";
  fail(msg);
}

bool Cursor::boolean() const {
  if (!v_->is_boolean()) fail("expected true or false, got " + describe(*v_));
  return v_->get<bool>();
}

Eigen::Vector3d Cursor::vec3(double scale) const {
  if (!v_->is_array() || v_->size() != 3) fail("expected an array of 3 numbers [x, y, z], got " + describe(*v_));
  return Eigen::Vector3d(at(std::size_t{0}).number(scale), at(std::size_t{1}).number(scale),
                         at(std::size_t{2}).number(scale));
}

Eigen::Vector3d Cursor::unitVec3() const {
  const Eigen::Vector3d v = vec3(1.0);
  const double n = v.norm();
  if (!(n > 1e-12)) fail("expected a non-zero direction vector, got [0, 0, 0]");
  return v / n;
}

Units readUnits(const Cursor& root) {
  Units u;
  if (!root.has("units")) return u;
  const Cursor c = root.at("units");
  c.allowOnlyKeys({"length", "angle"});
  if (c.has("length")) {
    u.length_name = c.at("length").oneOf({"m", "mm"});
    u.length_m = u.length_name == "mm" ? 1e-3 : 1.0;
  }
  if (c.has("angle")) {
    u.angle_name = c.at("angle").oneOf({"rad", "deg"});
    u.angle_rad = u.angle_name == "deg" ? M_PI / 180.0 : 1.0;
  }
  return u;
}

}  // namespace detail
}  // namespace counterpoise
