// The INI engine of experiment files (config/ini.hpp).
#include "config/ini.hpp"

#include <charconv>
#include <sstream>

namespace peptflow::config::ini {

std::string trim(std::string_view s) {
  std::size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return std::string(s.substr(a, b - a));
}

double parse_number(const std::string& v) {
  const std::string t = trim(v);
  double out = 0.0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(out))
    throw BadValue{"expected a number, got '" + excerpt(t) + "'"};
  return out;
}

std::int64_t parse_integer(const std::string& v) {
  const std::string t = trim(v);
  std::int64_t out = 0;
  const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), out);
  if (t.empty() || ec != std::errc() || ptr != t.data() + t.size())
    throw BadValue{"expected a whole number, got '" + excerpt(t) + "'"};
  return out;
}

std::vector<std::string> split_commas(const std::string& v) {
  std::vector<std::string> parts;
  std::string cur;
  for (char c : v) {
    if (c == ',') {
      parts.push_back(trim(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  parts.push_back(trim(cur));
  return parts;
}

std::vector<Section> split_sections(const std::string& text, const std::string& file) {
  std::vector<Section> sections;
  std::istringstream in(text);
  std::string raw;
  std::size_t line_no = 0;
  while (std::getline(in, raw)) {
    ++line_no;
    // Comments: '#' or ';' anywhere (no value of this format contains either).
    const std::size_t hash = raw.find_first_of("#;");
    const std::string line = trim(hash == std::string::npos ? raw : raw.substr(0, hash));
    if (line.empty()) continue;
    if (line.front() == '[') {
      if (line.back() != ']' || line.size() < 3)
        throw InputError::at_line(file, line_no, "bad section header '" + excerpt(line) + "'");
      sections.push_back(Section{trim(line.substr(1, line.size() - 2)), line_no, {}});
      continue;
    }
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos)
      throw InputError::at_line(file, line_no,
                                "expected 'key = value', got '" + excerpt(line) + "'");
    if (sections.empty())
      throw InputError::at_line(file, line_no,
                                "key '" + trim(line.substr(0, eq)) + "' before any [section]");
    Entry e{trim(line.substr(0, eq)), trim(line.substr(eq + 1)), line_no};
    if (e.key.empty()) throw InputError::at_line(file, line_no, "empty key");
    if (e.value.empty())
      throw InputError::at_line(file, line_no,
                                "key '" + sections.back().name + "." + e.key + "': empty value");
    sections.back().entries.push_back(std::move(e));
  }
  return sections;
}

/// Line of `key` in section `s` (its `nth` occurrence, 0-based), or the section's line.
std::size_t line_of(const Section& s, const std::string& key, std::size_t nth) {
  for (const Entry& e : s.entries)
    if (e.key == key && nth-- == 0) return e.line;
  return s.line;
}

void SectionReader::parse() {
  std::ostringstream text;
  text << "[" << section_.name << "]\n";
  for (const Entry& e : section_.entries) text << e.key << " = " << e.value << "\n";
  std::istringstream in(text.str());
  try {
    po::store(po::parse_config_file(in, desc_, /*allow_unregistered=*/false), vm_);
  } catch (const po::unknown_option& e) {
    const std::string full = e.get_option_name();
    std::string known;
    std::vector<std::string> sorted = keys_;
    std::sort(sorted.begin(), sorted.end());
    for (const auto& k : sorted) known += (known.empty() ? "" : ", ") + k;
    throw InputError::at_line(
        file_, line_of(section_, short_name(full)),
        "unknown key '" + full + "' (known in [" + section_.name + "]: " + known + ")");
  } catch (const po::multiple_occurrences& e) {
    const std::string full = e.get_option_name();
    throw InputError::at_line(file_, line_of(section_, short_name(full), 1),
                              "key '" + full + "' given twice");
  } catch (const ValueError& e) {
    const std::string full = e.get_option_name();
    throw InputError::at_line(file_, line_of(section_, short_name(full)),
                              "key '" + full + "': " + e.reason());
  } catch (const po::error& e) {
    throw InputError::at_line(file_, section_.line,
                              std::string("[") + section_.name + "]: " + e.what());
  }
}

}  // namespace peptflow::config::ini
