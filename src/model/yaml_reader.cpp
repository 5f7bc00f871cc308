// YAML reading and validation helpers shared by the robot file and experiment spec readers.
#include "softshape/model/yaml_reader.hpp"

#include <algorithm>
#include <fmt/format.h>
#include <utility>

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

namespace {
/// At most `n` bytes of quoted input (cut at a character boundary, "…" appended, one line): a
/// field path or a value can be a whole multi-line block of a broken file.
std::string excerpt(std::string_view text, std::size_t n) {
  std::string out;
  for (const char c : text) out += c == '\n' || c == '\r' ? ' ' : c;
  if (out.size() <= n) return out;
  std::size_t cut = n;
  while (cut > 0 && (static_cast<unsigned char>(out[cut]) & 0xC0U) == 0x80U) --cut;
  return out.substr(0, cut) + "…";
}
}  // namespace

void Reader::fail(const YAML::Mark& mark,
                  std::string_view path_in,
                  std::string_view what_in,
                  std::string_view expectation) {
  const std::string path = excerpt(path_in, 80);
  const std::string what = excerpt(what_in, 100);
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
                 std::initializer_list<std::string_view> allowed)
    : reader_(&reader), node_(node), path_(std::move(path)), allowed_(allowed) {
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

}  // namespace softshape::yaml_reader
