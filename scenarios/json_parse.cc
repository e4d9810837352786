#include "scenarios/json_parse.h"

#include <nlohmann/json.hpp>

#include <set>
#include <string>
#include <vector>

#include "sim/error.h"

namespace preflight {
namespace {

// Tracks the key path of the value being parsed; only run when the DOM parse has failed, to say
// where (issue 24: "1e999" used to surface as an internal error without file or key).
struct PathSax {
  struct Level {
    bool array = false;
    size_t index = 0;
    std::string key;
    std::set<std::string> keys;  // of an object, so far
  };
  std::vector<Level> stack;
  std::string error;
  std::string duplicate;  // key path of a key given twice in one object
  size_t position = 0;

  void Value() {
    if (!stack.empty() && stack.back().array) ++stack.back().index;
  }
  bool null() { return Value(), true; }
  bool boolean(bool) { return Value(), true; }
  bool number_integer(int64_t) { return Value(), true; }
  bool number_unsigned(uint64_t) { return Value(), true; }
  bool number_float(double, const std::string&) { return Value(), true; }
  bool string(std::string&) { return Value(), true; }
  bool binary(nlohmann::json::binary_t&) { return Value(), true; }
  bool start_object(size_t) { return stack.push_back({false, 0, "", {}}), true; }
  bool key(std::string& k) {
    stack.back().key = k;
    // nlohmann keeps one of the two values silently (issue 24 re-run: a record with `seed` twice
    // loaded); YAML inputs reject duplicates, so JSON ones do too.
    if (!stack.back().keys.insert(k).second) return duplicate = Path(), false;
    return true;
  }
  bool end_object() { return stack.pop_back(), Value(), true; }
  bool start_array(size_t) { return stack.push_back({true, 0, "", {}}), true; }
  bool end_array() { return stack.pop_back(), Value(), true; }
  bool parse_error(size_t pos, const std::string&, const nlohmann::detail::exception& e) {
    position = pos;
    error = e.what();
    return false;
  }
  std::string Path() const {
    std::string p;
    for (const Level& l : stack) {
      if (l.array) p += "[" + std::to_string(l.index) + "]";
      else if (!l.key.empty()) p += (p.empty() ? "" : ".") + l.key;
    }
    return p;
  }
};

}  // namespace

nlohmann::ordered_json ParseJsonText(const std::string& text, const std::string& file) {
  // One SAX pass first: it knows the key path (for the message) and sees duplicate keys, which
  // the DOM parse would drop.
  PathSax sax;
  const bool valid = nlohmann::json::sax_parse(text, &sax);
  if (!sax.duplicate.empty())
    throw InputError(file + ": " + sax.duplicate + ": duplicate key (valid: each key once per object)");
  if (valid) {
    try {
      return nlohmann::ordered_json::parse(text);
    } catch (const nlohmann::json::exception& e) {
      sax.error = e.what();
    }
  }
  size_t line = 1;
  for (size_t i = 0; i < sax.position && i < text.size(); ++i) line += text[i] == '\n';
  std::string what = sax.error;
  // "[json.exception.out_of_range.406] number overflow parsing '1e999'" -> the readable part.
  const size_t bracket = what.find("] ");
  if (what.rfind("[json.exception.", 0) == 0 && bracket != std::string::npos) what = what.substr(bracket + 2);
  const std::string path = sax.Path();
  std::string msg = file + ":" + std::to_string(line) + ": " + (path.empty() ? "" : path + ": ");
  if (what.find("number overflow") != std::string::npos)
    msg += what + " (valid: a finite number within ±1.8e308)";
  else
    msg += "malformed JSON: " + what;
  throw InputError(msg);
}

}  // namespace preflight
