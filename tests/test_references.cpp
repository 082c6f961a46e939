// Every citation of a document in the repository points at a file and a heading that exist. A
// Markdown file's name must be a file, relative to the citing file or to the root; followed by
// "#anchor" the anchor must be one of its headings' (as a Markdown renderer makes them); followed
// by `, "Heading"` or `'s "Heading"` the quoted text must begin one of its headings. A document
// that lives outside the repository cannot be cited: a reader has only the repository. (The
// examples below are put together at run time, so that this file cites nothing itself.)
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace fs = std::filesystem;

namespace {

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

// A heading's anchor as GitHub and most renderers make it: lower case, everything but letters,
// digits, spaces, hyphens and underscores dropped (bytes of multi-byte characters kept), spaces
// turned into hyphens.
std::string anchorOf(const std::string& heading) {
  std::string out;
  for (char c : lower(heading)) {
    const auto u = static_cast<unsigned char>(c);
    if (std::isalnum(u) || c == '-' || c == '_' || u >= 0x80) out += c;
    else if (c == ' ') out += '-';
  }
  return out;
}

// The headings of a Markdown file (ATX headings outside fenced code blocks).
std::vector<std::string> headingsOf(const fs::path& md) {
  std::vector<std::string> out;
  std::istringstream in(readFile(md));
  bool fenced = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("```", 0) == 0) fenced = !fenced;
    if (fenced || line.empty() || line[0] != '#') continue;
    const auto text = line.find_first_not_of('#');
    if (text == std::string::npos || line[text] != ' ') continue;
    out.push_back(line.substr(text + 1));
  }
  return out;
}

// The project's files: everything under the root but version control and build folders (any
// folder holding the catkin workspace, whatever it is called) and the fuzz corpus (binary).
std::vector<fs::path> projectFiles(const fs::path& root) {
  std::vector<fs::path> out;
  // The catkin workspace's package folder is a folder of links to the root's entries.
  const auto options = fs::directory_options::follow_directory_symlink;
  for (auto it = fs::recursive_directory_iterator(root, options);
       it != fs::recursive_directory_iterator(); ++it) {
    const fs::path& p = it->path();
    if (it->is_directory()) {
      const std::string name = p.filename().string();
      if (name == ".git" || name == "build" || fs::exists(p / ".catkin_ws") ||
          p == root / "tests" / "fuzz" / "corpus")
        it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) out.push_back(p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Every broken citation in the files under root, one line each ("path:line: what").
std::vector<std::string> brokenReferences(const fs::path& root) {
  static const std::regex cite(
      R"re(([A-Za-z0-9_][A-Za-z0-9_./-]*\.md)(#[A-Za-z0-9_-]+|(?:,|'s) "([^"]+)")?)re");
  std::map<fs::path, std::vector<std::string>> headings;
  std::vector<std::string> broken;
  for (const fs::path& file : projectFiles(root)) {
    const std::string text = readFile(file);
    if (text.find('\0') != std::string::npos) continue;  // not text
    const std::string where = file.lexically_relative(root).string();
    std::istringstream lines(text);
    int number = 0;
    for (std::string line; std::getline(lines, line);) {
      ++number;
      for (std::sregex_iterator m(line.begin(), line.end(), cite), end; m != end; ++m) {
        const std::string doc = (*m)[1];
        fs::path target = file.parent_path() / doc;
        if (!fs::is_regular_file(target)) target = root / doc;
        const std::string at = where + ":" + std::to_string(number) + ": ";
        if (!fs::is_regular_file(target)) {
          broken.push_back(at + "cites " + doc + ", which is not in the repository");
          continue;
        }
        const std::string anchor = (*m)[2];
        if (anchor.empty()) continue;
        auto found = headings.find(target);
        if (found == headings.end()) found = headings.emplace(target, headingsOf(target)).first;
        const std::vector<std::string>& hs = found->second;
        if (anchor[0] == '#') {
          const bool ok = std::any_of(hs.begin(), hs.end(), [&](const std::string& h) {
            return "#" + anchorOf(h) == anchor;
          });
          if (!ok) broken.push_back(at + doc + anchor + ": no heading with that anchor");
        } else {
          const std::string quoted = lower((*m)[3]);
          const bool ok = std::any_of(hs.begin(), hs.end(), [&](const std::string& h) {
            return lower(h).rfind(quoted, 0) == 0;
          });
          if (!ok) broken.push_back(at + doc + ": no heading \"" + std::string((*m)[3]) + "\"");
        }
      }
    }
  }
  return broken;
}

void writeFile(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

}  // namespace

TEST(References, AnchorsAreMadeAsMarkdownRenderersMakeThem) {
  EXPECT_EQ(anchorOf("The paper's errata"), "the-papers-errata");
  EXPECT_EQ(anchorOf("Command frame (robot -> PLC), 68 bytes"),
            "command-frame-robot---plc-68-bytes");
  EXPECT_EQ(anchorOf("Regions, eqs. 17-21"), "regions-eqs-17-21");
}

// The checker on a tree made for it: each kind of broken citation is found, the good ones pass.
TEST(References, FindsEveryKindOfBrokenCitation) {
  const fs::path root = fs::temp_directory_path() / ("odd_refs_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const std::string md = ".md";
  const std::string page = "docs/page" + md;
  writeFile(root / page, "# Page\n## Model conventions\n```\n# not a heading\n```\n");
  writeFile(root / ("docs/other" + md), "see [page](page" + md + "#model-conventions)\n");
  writeFile(root / "src/a.cpp",
            "// " + page + "#model-conventions, " + page + ", \"Model conv\"\n"
            "// NOTES" + md + " section 4\n"
            "// " + page + "#not-a-heading and " + page + "#model\n"
            "// " + page + "'s \"Dynamics\"\n");
  writeFile(root / ("build/x" + md), "docs/missing" + md + "\n");  // a build folder: not read
  writeFile(root / "out/.catkin_ws/y", "docs/missing" + md + "\n");
  writeFile(root / "out/z", "docs/missing" + md + "\n");
  const std::vector<std::string> broken = brokenReferences(root);
  fs::remove_all(root);
  ASSERT_EQ(broken.size(), 4u) << ::testing::PrintToString(broken);
  EXPECT_EQ(broken[0], "src/a.cpp:2: cites NOTES" + md + ", which is not in the repository");
  EXPECT_EQ(broken[1], "src/a.cpp:3: " + page + "#not-a-heading: no heading with that anchor");
  EXPECT_EQ(broken[2], "src/a.cpp:3: " + page + "#model: no heading with that anchor");
  EXPECT_EQ(broken[3], "src/a.cpp:4: " + page + ": no heading \"Dynamics\"");
}

TEST(References, EveryCitationInTheRepositoryResolves) {
  const std::vector<fs::path> files = projectFiles(ODD_SOURCE_DIR);
  ASSERT_GT(files.size(), 100u) << "the checker does not see the repository";
  ASSERT_NE(std::find(files.begin(), files.end(), fs::path(ODD_SOURCE_DIR) / "src/core/path.cpp"),
            files.end());
  const std::vector<std::string> broken = brokenReferences(ODD_SOURCE_DIR);
  std::string list;
  for (const std::string& b : broken) list += "  " + b + "\n";
  EXPECT_TRUE(broken.empty()) << broken.size() << " broken citation(s):\n" << list;
}

TEST(References, TheDesignDocumentIsInTheRepository) {
  // The document the code cites for its conventions, with the sections the code cites.
  const fs::path design = fs::path(ODD_SOURCE_DIR) / "docs/design.md";
  ASSERT_TRUE(fs::is_regular_file(design));
  const std::vector<std::string> hs = headingsOf(design);
  for (const char* h : {"Processes and data flow", "Layout", "Model conventions",
                        "The paper's errata", "Dynamics", "Parameter sets", "Scenarios",
                        "The hardware link", "Environment"})
    EXPECT_NE(std::find(hs.begin(), hs.end(), h), hs.end()) << h;
}
