// Checks of the HTML reports: well-formed tag nesting, and the files a page
// references.
#pragma once

#include <algorithm>
#include <cctype>
#include <string>
#include <vector>

namespace hairceres::testing {

struct HtmlCheck {
  std::vector<std::string> problems;    // empty: well formed
  std::vector<std::string> references;  // src and href values
  std::vector<std::string> elements;    // every element name, in order
};

// A small HTML checker: every element is closed in order (HTML's void
// elements and XML-style "/>" excepted), attributes are name="value" or
// name='value', <script> and <style> bodies are skipped, comments and the
// doctype are allowed. Names are compared case-insensitively.
inline HtmlCheck CheckHtml(const std::string& html) {
  static const std::vector<std::string> kVoid = {"area", "base", "br",   "col",   "embed", "hr",  "img",
                                                 "input", "link", "meta", "source", "track", "wbr"};
  HtmlCheck check;
  std::vector<std::string> open;
  auto lower = [](std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return std::tolower(c); });
    return s;
  };
  auto is_name_char = [](char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == ':' || c == '_'; };
  size_t i = 0;
  const size_t n = html.size();
  while (i < n) {
    if (html[i] != '<') {
      if (html[i] == '>') check.problems.push_back("stray '>' at " + std::to_string(i));
      ++i;
      continue;
    }
    if (html.compare(i, 4, "<!--") == 0) {
      const size_t end = html.find("-->", i + 4);
      if (end == std::string::npos) {
        check.problems.push_back("unterminated comment");
        break;
      }
      i = end + 3;
      continue;
    }
    if (html.compare(i, 2, "<!") == 0) {
      const size_t end = html.find('>', i);
      if (end == std::string::npos) break;
      i = end + 1;
      continue;
    }
    const bool closing = i + 1 < n && html[i + 1] == '/';
    size_t j = i + (closing ? 2 : 1);
    const size_t name_start = j;
    while (j < n && is_name_char(html[j])) ++j;
    const std::string name = lower(html.substr(name_start, j - name_start));
    if (name.empty()) {
      check.problems.push_back("'<' without a tag name at " + std::to_string(i));
      i = j;
      continue;
    }
    // Attributes.
    bool self_closing = false;
    while (true) {
      while (j < n && std::isspace(static_cast<unsigned char>(html[j]))) ++j;
      if (j >= n) {
        check.problems.push_back("unterminated tag <" + name);
        return check;
      }
      if (html[j] == '>') {
        ++j;
        break;
      }
      if (html.compare(j, 2, "/>") == 0) {
        self_closing = true;
        j += 2;
        break;
      }
      const size_t attr_start = j;
      while (j < n && is_name_char(html[j])) ++j;
      const std::string attr = lower(html.substr(attr_start, j - attr_start));
      if (attr.empty() || closing) {
        check.problems.push_back("bad attribute in <" + std::string(closing ? "/" : "") + name + "> at " +
                                 std::to_string(j));
        return check;
      }
      if (j < n && html[j] == '=') {
        ++j;
        if (j >= n || (html[j] != '"' && html[j] != '\'')) {
          check.problems.push_back("unquoted value of " + attr + " in <" + name + ">");
          return check;
        }
        const char quote = html[j];
        const size_t end = html.find(quote, j + 1);
        if (end == std::string::npos) {
          check.problems.push_back("unterminated value of " + attr + " in <" + name + ">");
          return check;
        }
        const std::string value = html.substr(j + 1, end - j - 1);
        if (attr == "src" || attr == "href") check.references.push_back(value);
        j = end + 1;
      }
    }
    if (closing) {
      if (open.empty() || open.back() != name) {
        check.problems.push_back("</" + name + "> closes <" + (open.empty() ? std::string("nothing") : open.back()) +
                                 "> at " + std::to_string(i));
      } else {
        open.pop_back();
      }
    } else {
      check.elements.push_back(name);
      const bool is_void = std::find(kVoid.begin(), kVoid.end(), name) != kVoid.end();
      if (!self_closing && !is_void) {
        open.push_back(name);
        if (name == "script" || name == "style") {
          const size_t end = lower(html).find("</" + name, j);
          if (end == std::string::npos) {
            check.problems.push_back("unterminated <" + name + ">");
            return check;
          }
          j = end;
        }
      }
    }
    i = j;
  }
  for (const std::string& name : open) check.problems.push_back("<" + name + "> never closed");
  return check;
}

}  // namespace hairceres::testing
