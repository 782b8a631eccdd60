#pragma once
// Finding shipped content (scenes, vision configurations, the head detector's model) without
// knowing whether the binary runs from its build tree, from an installed prefix (/usr, /opt/…,
// a DESTDIR staging tree) or in a container. Every content root is laid out like the
// repository's content/ folder: scenes/, vision/, models/.

#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

namespace throng::paths {

// The environment variable that names a content root searched before any other.
inline constexpr const char* kContentDirEnv = "THRONG_CONTENT_DIR";

// The content roots, in the order they are searched:
//   1. $THRONG_CONTENT_DIR, when set and not empty (made absolute against the working directory);
//   2. <directory of the running executable>/../share/throng: the installed layout
//      (/usr/bin/throng-server reads /usr/share/throng);
//   3. <source tree>/content, the tree this binary was built from.
// Roots that are not directories are left out, so the list may be empty.
std::vector<std::filesystem::path> content_roots();

// Where `requested` is, or nothing. A path that exists as given (absolute, or relative to the
// working directory) wins, as a user who names a file expects. Otherwise a relative path is
// looked up in each root in turn; a leading "content/" is dropped first, so the repository-style
// name "content/scenes/plaza.json" (the server's default) and "scenes/plaza.json" both resolve
// in an installed root.
std::optional<std::filesystem::path> find_content(const std::filesystem::path& requested,
                                                  std::span<const std::filesystem::path> roots);
std::optional<std::filesystem::path> find_content(const std::filesystem::path& requested);

// A shipped file (a model, say) as a default setting: where find_content finds it, made absolute
// so that a configuration printed with it reads back from anywhere; `requested` itself when it
// is nowhere, the name a load error will then show.
std::filesystem::path shipped_file(const std::filesystem::path& requested);

// "the working directory, /usr/share/throng, …": for messages that say where a file was not found.
std::string describe_search(std::span<const std::filesystem::path> roots);

}  // namespace throng::paths
