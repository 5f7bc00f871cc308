#pragma once
// Internal, not part of the public API: the one strict YAML reader of the project's files — the
// robot file (src/model/robot_file.cpp), the experiment spec (src/experiment/spec.cpp) and the rig
// file (src/rig/rig_config.cpp). Every problem becomes one line
// "<source>:<line>:<col>: field '<path>': <what>: expected <what>". Maps refuse unknown and
// duplicate keys; the typed readers below take quantities with their unit ("3 ms", "1.5 A"),
// integers that are integers, texts and booleans. Including this header needs yaml-cpp (the
// modules that read YAML link it privately).

#include <cstddef>
#include <functional>
#include <initializer_list>
#include <limits>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "softshape/core/expected.hpp"
#include "softshape/core/text.hpp"
#include "softshape/model/robot_file.hpp"

namespace softshape::yaml_reader {

/// How a node is shown after "value " in a message.
using NodeRenderer = std::string (*)(const YAML::Node& node);

/// The node as written: a scalar verbatim, lists and maps inline (three levels deep), cut to 80
/// characters, newlines as spaces; "(empty)" for null. Robot files.
[[nodiscard]] std::string renderInline(const YAML::Node& node);

/// A scalar in single quotes, otherwise "(empty)", "(a list)" or "(a map)". Experiment specs.
[[nodiscard]] std::string renderBrief(const YAML::Node& node);

/// Where the readers of the two formats word their messages differently.
struct ReaderStyle {
  NodeRenderer render{renderInline};
  /// Problems listed by error(); the others are counted in a last line "... and N more problems".
  std::size_t max_reported{std::numeric_limits<std::size_t>::max()};
  /// An unknown key gets " (did you mean '<key>'?)" when an allowed key is close (closestMatch).
  bool suggest_keys{false};
  /// "duplicate key '<key>'" rather than "duplicate key".
  bool name_duplicate_keys{false};
  /// A non-scalar key is reported as "key <node>" (expected a plain key) rather than as the
  /// unknown key '?'.
  bool report_plain_keys{false};
  /// An empty value ("key:" and nothing after it) is reported at the key rather than at the value.
  bool empty_value_at_key{false};
};

/// The style of the hand-written configuration files (robot and rig files): values shown as
/// written, the first 50 problems listed, key typos get a suggestion, duplicate keys named.
inline constexpr ReaderStyle kConfigFileStyle{.render = renderInline,
                                              .max_reported = 50,
                                              .suggest_keys = true,
                                              .name_duplicate_keys = true,
                                              .report_plain_keys = true,
                                              .empty_value_at_key = true};

/// Collects the problems of one file.
class Reader {
 public:
  explicit Reader(std::string source, ReaderStyle style = {});

  /// "<source>:<line>:<col>: field '<path>': <what>: expected <expectation>"; a node without a
  /// position (an empty document) is reported at 1:1, an empty path as "(document)".
  void fail(const YAML::Mark& mark,
            std::string_view path,
            std::string_view what,
            std::string_view expectation);
  /// fail() at `node` with what = "value <node rendered by the style>".
  void failValue(const YAML::Node& node, std::string_view path, std::string_view expectation);

  [[nodiscard]] bool ok() const { return count_ == 0; }
  [[nodiscard]] std::size_t count() const { return count_; }
  /// All reported problems, one a line.
  [[nodiscard]] Error error() const;
  [[nodiscard]] const std::string& source() const { return source_; }
  [[nodiscard]] const ReaderStyle& style() const { return style_; }

 private:
  std::string source_;
  ReaderStyle style_;
  std::vector<std::string> errors_;
  std::size_t count_{0};
};

/// "a, b, c".
[[nodiscard]] std::string join(std::span<const std::string_view> names);

/// One accepted key of a MapView.
struct Entry {
  std::string key;
  YAML::Node key_node;
  YAML::Node value;
};

/// What to say about a key that is not allowed but known: a key of an earlier version of the
/// format (renamed, or its unit moved into the value), or one that belongs elsewhere.
struct KeyHint {
  std::string_view key;
  std::string_view expectation;  ///< replaces "one of <allowed keys>"
};

/// A YAML map with its keys checked against `allowed`: a node that is not a map, unknown and
/// duplicate keys (and, by the style, non-scalar keys) are reported at construction; an unknown key
/// with a hint is reported with the hint's expectation. `reader` must outlive the view.
class MapView {
 public:
  MapView(Reader& reader,
          const YAML::Node& node,
          std::string path,
          std::initializer_list<std::string_view> allowed,
          std::initializer_list<KeyHint> hints = {});

  /// False when the node is not a map (then every lookup finds nothing).
  [[nodiscard]] bool valid() const { return valid_; }
  [[nodiscard]] const YAML::Node& node() const { return node_; }
  [[nodiscard]] const std::string& path() const { return path_; }
  /// "<path>.<key>", or "<key>" at the document level.
  [[nodiscard]] std::string childPath(std::string_view key) const;
  /// The first entry for `key`, or nullptr.
  [[nodiscard]] const Entry* find(std::string_view key) const;
  /// The entry for `key`, or nullptr (reported as missing when `required`). An empty value is
  /// reported and gives nullptr.
  [[nodiscard]] const Entry* lookup(std::string_view key,
                                    bool required,
                                    std::string_view expectation) const;
  /// lookup()'s value, or an undefined node.
  [[nodiscard]] YAML::Node get(std::string_view key,
                               bool required,
                               std::string_view expectation) const;

 private:
  Reader* reader_;
  YAML::Node node_;
  std::string path_;
  std::vector<std::string_view> allowed_;
  std::vector<KeyHint> hints_;
  std::vector<Entry> entries_;
  bool valid_{false};
};

/// The document of `text`, or nothing when it is not valid YAML (reported at the error's position
/// as "YAML syntax error (<reason>)").
[[nodiscard]] std::optional<YAML::Node> load(Reader& reader, const std::string& text);

// ---------------------------------------------------------------------------------------------
// Typed readers: each reports its problem (value, path, expectation) and returns nothing.

enum class Bound { kAny, kPositive, kNonNegative, kNonPositive };

/// "a length > 0 m", "a time >= 0 s", "an angle [rad]", ...
[[nodiscard]] std::string quantityExpectation(Dimension dimension, Bound bound);

/// A scalar "<number> <unit>" of `dimension` (robot_file.hpp: parseQuantityAs), in SI; a bare
/// number is refused unless the dimension is dimensionless.
[[nodiscard]] std::optional<double> quantityNode(Reader& reader,
                                                 const YAML::Node& node,
                                                 const std::string& path,
                                                 Dimension dimension,
                                                 Bound bound);
[[nodiscard]] std::optional<double> quantity(Reader& reader,
                                             const MapView& map,
                                             std::string_view key,
                                             Dimension dimension,
                                             Bound bound,
                                             bool required = true);

/// A quantity of `dimension` that `accept` takes; messages say "expected <expectation>" (plus
/// `rejected_note` when the value parsed but was not accepted). The building block of the ranged
/// readers.
[[nodiscard]] std::optional<double> quantityWhere(Reader& reader,
                                                  const MapView& map,
                                                  std::string_view key,
                                                  Dimension dimension,
                                                  const std::string& expectation,
                                                  const std::function<bool(double)>& accept,
                                                  bool required = true,
                                                  std::string_view rejected_note = {});

/// A quantity of `dimension` in [lo, hi], the bounds given as quantities ("1 ms", "10 s") and
/// named so in the message: "value 20 s: expected a time in 1 ms .. 10 s".
[[nodiscard]] std::optional<double> quantityIn(Reader& reader,
                                               const MapView& map,
                                               std::string_view key,
                                               Dimension dimension,
                                               std::string_view lo,
                                               std::string_view hi,
                                               bool required = false);

/// A decimal integer as written (softshape/core/text.hpp).
using softshape::parseInteger;
[[nodiscard]] std::optional<long long> integerNode(
    Reader& reader, const YAML::Node& node, const std::string& path, long long lo, long long hi);
/// An integer in lo..hi.
[[nodiscard]] std::optional<long long> integer(Reader& reader,
                                               const MapView& map,
                                               std::string_view key,
                                               long long lo,
                                               long long hi,
                                               bool required = true);

/// A non-empty scalar.
[[nodiscard]] std::optional<std::string> text(Reader& reader,
                                              const MapView& map,
                                              std::string_view key,
                                              bool required);

/// true / True / TRUE or false / False / FALSE.
[[nodiscard]] std::optional<bool> boolean(Reader& reader,
                                          const MapView& map,
                                          std::string_view key,
                                          bool required = true);

}  // namespace softshape::yaml_reader
