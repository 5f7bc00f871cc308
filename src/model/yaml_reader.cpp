// The one strict YAML reader: robot files, experiment specs and rig files (yaml_reader.hpp).
#include "softshape/model/yaml_reader.hpp"

#include <algorithm>
#include <charconv>
#include <fmt/format.h>
#include <functional>
#include <system_error>
#include <utility>

#include "softshape/core/assert.hpp"
#include "softshape/core/suggest.hpp"

namespace softshape::yaml_reader {
namespace {

std::string renderAt(const YAML::Node& node, int depth) {
  std::string out;
  switch (node.Type()) {
    case YAML::NodeType::Scalar:
      out = node.Scalar();
      break;
    case YAML::NodeType::Null:
      out = "(empty)";
      break;
    case YAML::NodeType::Sequence:
    case YAML::NodeType::Map: {
      // One loop for both: a map's items are (key, value) pairs, a list's items are the nodes.
      const bool is_map = node.IsMap();
      if (depth > 2) return is_map ? "{...}" : "[...]";
      out = is_map ? "{" : "[";
      bool first = true;
      for (const auto& item : node) {
        if (!first) out += ", ";
        first = false;
        out += is_map ? renderAt(item.first, depth + 1) + ": " + renderAt(item.second, depth + 1)
                      : renderAt(item, depth + 1);
        if (out.size() > 80) break;
      }
      out += is_map ? "}" : "]";
      break;
    }
    case YAML::NodeType::Undefined:
      out = "(undefined)";
      break;
  }
  if (out.size() > 80) out = out.substr(0, 77) + "...";
  std::replace(out.begin(), out.end(), '\n', ' ');
  return out;
}

/// " (did you mean '<allowed key>'?)" for the closest allowed key (softshape::closestMatch), or "".
std::string suggestion(std::string_view key, std::span<const std::string_view> allowed) {
  const auto best = closestMatch(key, allowed);
  return best ? fmt::format(" (did you mean '{}'?)", *best) : std::string();
}

}  // namespace

std::string renderInline(const YAML::Node& node) {
  return renderAt(node, 0);
}

std::string renderBrief(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "(empty)";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "(a list)";
  if (node.IsMap()) return "(a map)";
  return "(?)";
}

// ---------------------------------------------------------------------------------------------
// Reader

Reader::Reader(std::string source, ReaderStyle style) : source_(std::move(source)), style_(style) {}

void Reader::fail(const YAML::Mark& mark,
                  std::string_view path_in,
                  std::string_view what_in,
                  std::string_view expectation_in) {
  const std::string path = excerpt(path_in, 80);
  const std::string what = excerpt(what_in, 100);
  // The expectation is the schema's text (allowed keys, a range), but it may carry a parser's
  // message that quotes input (a malformed unit): bounded too.
  const std::string expectation = excerpt(expectation_in, 320);
  ++count_;
  if (errors_.size() >= style_.max_reported) return;
  const int line = mark.line >= 0 ? mark.line + 1 : 1;
  const int column = mark.line >= 0 ? mark.column + 1 : 1;
  errors_.push_back(fmt::format("{}:{}:{}: field '{}': {}: expected {}",
                                source_,
                                line,
                                column,
                                path.empty() ? "(document)" : path,
                                what,
                                expectation));
}

void Reader::failValue(const YAML::Node& node,
                       std::string_view path,
                       std::string_view expectation) {
  fail(node.Mark(), path, "value " + style_.render(node), expectation);
}

Error Reader::error() const {
  std::string message;
  for (const auto& e : errors_) {
    if (!message.empty()) message += '\n';
    message += e;
  }
  if (count_ > errors_.size()) {
    message += fmt::format("\n{}: ... and {} more problems", source_, count_ - errors_.size());
  }
  return Error{message};
}

std::string join(std::span<const std::string_view> names) {
  std::string out;
  for (const auto& n : names) {
    if (!out.empty()) out += ", ";
    out += n;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// MapView

MapView::MapView(Reader& reader,
                 const YAML::Node& node,
                 std::string path,
                 std::initializer_list<std::string_view> allowed,
                 std::initializer_list<KeyHint> hints)
    : reader_(&reader), node_(node), path_(std::move(path)), allowed_(allowed), hints_(hints) {
  if (!node.IsMap()) {
    reader.failValue(node, path_, fmt::format("a map with keys {}", join(allowed_)));
    return;
  }
  valid_ = true;
  const ReaderStyle& style = reader.style();
  for (const auto& kv : node) {
    if (!kv.first.IsScalar() && style.report_plain_keys) {
      reader.fail(kv.first.Mark(),
                  path_,
                  "key " + style.render(kv.first),
                  fmt::format("a plain key, one of {}", join(allowed_)));
      continue;
    }
    Entry entry{kv.first.IsScalar() ? kv.first.Scalar() : std::string("?"), kv.first, kv.second};
    const std::string child = childPath(entry.key);
    if (std::find(allowed_.begin(), allowed_.end(), entry.key) == allowed_.end()) {
      const auto hint = std::find_if(
          hints_.begin(), hints_.end(), [&](const KeyHint& h) { return h.key == entry.key; });
      if (hint != hints_.end()) {
        reader.fail(
            kv.first.Mark(), child, fmt::format("unknown key '{}'", entry.key), hint->expectation);
        continue;
      }
      std::string expectation = fmt::format("one of {}", join(allowed_));
      if (style.suggest_keys) expectation += suggestion(entry.key, allowed_);
      reader.fail(kv.first.Mark(), child, fmt::format("unknown key '{}'", entry.key), expectation);
      continue;
    }
    if (find(entry.key) != nullptr) {
      reader.fail(kv.first.Mark(),
                  child,
                  style.name_duplicate_keys ? fmt::format("duplicate key '{}'", entry.key)
                                            : std::string("duplicate key"),
                  "each key at most once");
      continue;
    }
    entries_.push_back(std::move(entry));
  }
}

std::string MapView::childPath(std::string_view key) const {
  return path_.empty() ? std::string(key) : fmt::format("{}.{}", path_, key);
}

const Entry* MapView::find(std::string_view key) const {
  for (const auto& e : entries_) {
    if (e.key == key) return &e;
  }
  return nullptr;
}

const Entry* MapView::lookup(std::string_view key,
                             bool required,
                             std::string_view expectation) const {
  if (!valid_) return nullptr;
  const Entry* e = find(key);
  if (e == nullptr) {
    if (required) reader_->fail(node_.Mark(), childPath(key), "missing", expectation);
    return nullptr;
  }
  if (e->value.IsNull()) {
    const YAML::Mark mark =
        reader_->style().empty_value_at_key ? e->key_node.Mark() : e->value.Mark();
    reader_->fail(mark, childPath(key), "empty value", expectation);
    return nullptr;
  }
  return e;
}

YAML::Node MapView::get(std::string_view key, bool required, std::string_view expectation) const {
  const Entry* e = lookup(key, required, expectation);
  return e == nullptr ? YAML::Node(YAML::NodeType::Undefined) : e->value;
}

std::optional<YAML::Node> load(Reader& reader, const std::string& text) {
  try {
    return YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    reader.fail(e.mark, "", fmt::format("YAML syntax error ({})", e.msg), "valid YAML");
  } catch (const YAML::Exception& e) {
    reader.fail(e.mark, "", fmt::format("unreadable YAML ({})", e.msg), "valid YAML");
  }
  return std::nullopt;
}

// ---------------------------------------------------------------------------------------------
// Typed readers

std::string quantityExpectation(Dimension dimension, Bound bound) {
  const std::string noun = dimensionNoun(dimension);
  const std::string unit = siUnit(dimension);
  const std::string zero = unit.empty() ? "0" : "0 " + unit;
  switch (bound) {
    case Bound::kPositive:
      return fmt::format("{} > {}", noun, zero);
    case Bound::kNonNegative:
      return fmt::format("{} >= {}", noun, zero);
    case Bound::kNonPositive:
      return fmt::format("{} <= {}", noun, zero);
    case Bound::kAny:
      break;
  }
  return unit.empty() ? noun : fmt::format("{} [{}]", noun, unit);
}

namespace {

bool satisfies(double value, Bound bound) {
  switch (bound) {
    case Bound::kPositive:
      return value > 0.0;
    case Bound::kNonNegative:
      return value >= 0.0;
    case Bound::kNonPositive:
      return value <= 0.0;
    case Bound::kAny:
      break;
  }
  return true;
}

}  // namespace

std::optional<double> quantityNode(Reader& reader,
                                   const YAML::Node& node,
                                   const std::string& path,
                                   Dimension dimension,
                                   Bound bound) {
  const std::string expectation = quantityExpectation(dimension, bound);
  if (!node.IsScalar()) {
    reader.failValue(node, path, expectation);
    return std::nullopt;
  }
  auto value = parseQuantityAs(node.Scalar(), dimension);
  if (!value) {
    reader.failValue(node, path, fmt::format("{} ({})", expectation, value.error().message));
    return std::nullopt;
  }
  if (!satisfies(*value, bound)) {
    reader.failValue(node, path, expectation);
    return std::nullopt;
  }
  return *value;
}

std::optional<double> quantity(Reader& reader,
                               const MapView& map,
                               std::string_view key,
                               Dimension dimension,
                               Bound bound,
                               bool required) {
  const Entry* e = map.lookup(key, required, quantityExpectation(dimension, bound));
  if (e == nullptr) return std::nullopt;
  return quantityNode(reader, e->value, map.childPath(key), dimension, bound);
}

std::optional<double> quantityWhere(Reader& reader,
                                    const MapView& map,
                                    std::string_view key,
                                    Dimension dimension,
                                    const std::string& expectation,
                                    const std::function<bool(double)>& accept,
                                    bool required,
                                    std::string_view rejected_note) {
  const Entry* e = map.lookup(key, required, expectation);
  if (e == nullptr) return std::nullopt;
  const std::string path = map.childPath(key);
  if (!e->value.IsScalar()) {
    reader.failValue(e->value, path, expectation);
    return std::nullopt;
  }
  auto value = parseQuantityAs(e->value.Scalar(), dimension);
  if (!value) {
    reader.failValue(e->value, path, fmt::format("{} ({})", expectation, value.error().message));
    return std::nullopt;
  }
  if (!accept(*value)) {
    reader.failValue(e->value, path, expectation + std::string(rejected_note));
    return std::nullopt;
  }
  return *value;
}

std::optional<double> quantityIn(Reader& reader,
                                 const MapView& map,
                                 std::string_view key,
                                 Dimension dimension,
                                 std::string_view lo,
                                 std::string_view hi,
                                 bool required) {
  const auto lo_si = parseQuantityAs(lo, dimension);
  const auto hi_si = parseQuantityAs(hi, dimension);
  SOFTSHAPE_DEMAND(lo_si && hi_si && *lo_si <= *hi_si);
  const double a = *lo_si;
  const double b = *hi_si;
  return quantityWhere(
      reader,
      map,
      key,
      dimension,
      fmt::format("{} in {} .. {}", dimensionNoun(dimension), lo, hi),
      [a, b](double v) { return v >= a && v <= b; },
      required);
}

std::optional<long long> integerNode(
    Reader& reader, const YAML::Node& node, const std::string& path, long long lo, long long hi) {
  const std::string expectation = fmt::format("an integer in {}..{}", lo, hi);
  std::optional<long long> value;
  if (node.IsScalar()) value = parseInteger(node.Scalar());
  if (!value || *value < lo || *value > hi) {
    reader.failValue(node, path, expectation);
    return std::nullopt;
  }
  return value;
}

std::optional<long long> integer(Reader& reader,
                                 const MapView& map,
                                 std::string_view key,
                                 long long lo,
                                 long long hi,
                                 bool required) {
  const Entry* e = map.lookup(key, required, fmt::format("an integer in {}..{}", lo, hi));
  if (e == nullptr) return std::nullopt;
  return integerNode(reader, e->value, map.childPath(key), lo, hi);
}

std::optional<std::string> text(Reader& reader,
                                const MapView& map,
                                std::string_view key,
                                bool required) {
  constexpr std::string_view kExpectation = "a non-empty text";
  const Entry* e = map.lookup(key, required, kExpectation);
  if (e == nullptr) return std::nullopt;
  if (!e->value.IsScalar() || e->value.Scalar().empty()) {
    reader.failValue(e->value, map.childPath(key), kExpectation);
    return std::nullopt;
  }
  return e->value.Scalar();
}

std::optional<bool> boolean(Reader& reader,
                            const MapView& map,
                            std::string_view key,
                            bool required) {
  constexpr std::string_view kExpectation = "true or false";
  const Entry* e = map.lookup(key, required, kExpectation);
  if (e == nullptr) return std::nullopt;
  if (e->value.IsScalar()) {
    const std::string& s = e->value.Scalar();
    if (s == "true" || s == "True" || s == "TRUE") return true;
    if (s == "false" || s == "False" || s == "FALSE") return false;
  }
  reader.failValue(e->value, map.childPath(key), kExpectation);
  return std::nullopt;
}

}  // namespace softshape::yaml_reader
