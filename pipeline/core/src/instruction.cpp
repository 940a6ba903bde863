// The instruction reader. An instruction is split into words; the objects it mentions are found
// by the scene's own names ("blue" / "blue cube" / "blue one" -> blue_cube, "burner" ->
// stove_burner); small marker phrases ("on top of", "at the base", "at the top", "at the
// corner", "keep ... at its original position") say what each mention is for.

#include "narrate/core/instruction.hpp"

#include <algorithm>
#include <cctype>
#include <map>
#include <set>

namespace narrate {
namespace {

using Words = std::vector<std::string>;

bool is_cube(const std::string& name) {
  return name.size() > 5 && name.compare(name.size() - 5, 5, "_cube") == 0;
}

bool one_of(const std::string& w, std::initializer_list<const char*> set) {
  return std::any_of(set.begin(), set.end(), [&](const char* s) { return w == s; });
}

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

void add_unique(std::vector<std::string>& v, const std::string& s) {
  if (!contains(v, s)) v.push_back(s);
}

Words split(const std::string& name, char sep) {
  Words out;
  std::string part;
  for (char c : name + sep) {
    if (c != sep) {
      part += c;
    } else if (!part.empty()) {
      out.push_back(part);
      part.clear();
    }
  }
  return out;
}

std::string join(const Words& words, const char* sep = " ") {
  std::string s;
  for (const auto& w : words) s += (s.empty() ? "" : sep) + w;
  return s;
}

// "a, b and c".
std::string listing(const std::vector<std::string>& items) {
  std::string s;
  for (std::size_t i = 0; i < items.size(); ++i)
    s += (i == 0 ? "" : i + 1 == items.size() ? " and " : ", ") + items[i];
  return s;
}

// Lower-case words, and the punctuation that ends a sentence or separates a list. '_' and '-'
// separate words ("blue_cube", "L-shape"); a typographic apostrophe is a plain one.
Words tokenize(std::string_view text) {
  Words out;
  std::string word;
  const auto flush = [&] {
    while (!word.empty() && word.back() == '\'') word.pop_back();
    if (!word.empty()) out.push_back(word);
    word.clear();
  };
  for (std::size_t i = 0; i < text.size(); ++i) {
    auto c = static_cast<unsigned char>(text[i]);
    if (c == 0xE2 && text.substr(i, 3) == "\xE2\x80\x99") c = '\'', i += 2;
    if (std::isalnum(c)) {
      word += static_cast<char>(std::tolower(c));
    } else if (c == '\'' && !word.empty()) {
      word += '\'';
    } else {
      flush();
      if (std::string_view(",.;:!?").find(static_cast<char>(c)) != std::string_view::npos)
        out.emplace_back(1, static_cast<char>(c));
    }
  }
  flush();
  return out;
}

// Colour words recognised as meant for a cube even when the scene has no cube of that colour
// (so "the yellow cube" is an error, not a word skipped). The scene's own colours need no list.
const std::set<std::string> kColourWords = {
    "red",    "green",   "blue",      "yellow", "orange", "purple", "violet",  "pink",
    "black",  "white",   "grey",      "gray",   "brown",  "cyan",   "magenta", "teal",
    "beige",  "gold",    "golden",    "silver", "maroon", "navy",   "olive",   "lime",
    "indigo", "crimson", "turquoise", "lilac",  "tan"};

// The ways a sentence names an object of the scene, longest first.
struct Phrase {
  Words words;
  std::string object;
};

// The scene's objects as the reader names them.
class Names {
 public:
  explicit Names(const std::vector<std::string>& objects) : objects_(objects) {
    for (const auto& o : objects)
      if (is_cube(o)) cubes_.push_back(o);
    for (const auto& o : objects) add_phrases(o);
    std::stable_sort(phrases_.begin(), phrases_.end(), [](const Phrase& a, const Phrase& b) {
      return a.words.size() > b.words.size();
    });
  }
  const std::vector<std::string>& cubes() const { return cubes_; }
  const std::vector<Phrase>& phrases() const { return phrases_; }
  /// The colour of a cube as spoken ("light blue").
  static std::string colour(const std::string& cube) {
    return join(split(cube.substr(0, cube.size() - 5), '_'));
  }
  std::string cube_colours() const {
    std::vector<std::string> c;
    for (const auto& cube : cubes_) c.push_back(colour(cube));
    return listing(c);
  }
  std::string object_list() const { return objects_.empty() ? "none" : join(objects_, ", "); }

 private:
  void add_phrases(const std::string& o) {
    const Words parts = split(o, '_');
    if (is_cube(o)) {
      const Words colour(parts.begin(), parts.end() - 1);
      for (const char* noun : {"cube", "cubes", "one", "block", "blocks"}) {
        Words w = colour;
        w.push_back(noun);
        phrases_.push_back({w, o});
      }
      phrases_.push_back({colour, o});
      return;
    }
    phrases_.push_back({parts, o});
    Words plural = parts;
    plural.back() += "s";
    phrases_.push_back({plural, o});
    // "burner" for stove_burner, "basin" for sink_basin: the last part alone when it is a noun
    // no other object ends with (left / right name sides, not things).
    const std::string& last = parts.back();
    if (parts.size() < 2 || last == "left" || last == "right") return;
    const auto same_last = std::count_if(objects_.begin(), objects_.end(), [&](const auto& other) {
      return split(other, '_').back() == last;
    });
    if (same_last == 1) phrases_.push_back({{last}, o});
  }

  std::vector<std::string> objects_, cubes_;
  std::vector<Phrase> phrases_;
};

/// Where the sentence names an object: words [begin, end).
struct Mention {
  std::size_t begin = 0, end = 0;
  std::string object;
};

/// Objects named one after another ("the red, green and orange cubes") and the words they take.
struct Span {
  std::vector<std::string> objects;
  std::size_t begin = 0, end = 0;
};

// Function words a list of objects may contain between its names, and colour words that are no
// cube's ("the yellow sponge": a cube colour would have been read as a cube).
bool list_word(const std::string& w) {
  return one_of(w, {"and", "or", ",", "the", "a", "an", "both", "cube", "cubes", "one", "ones",
                    "block", "blocks", "two", "three"}) ||
         kColourWords.count(w) > 0;
}

bool article(const std::string& w) { return one_of(w, {"the", "a", "an", "its", "their"}); }

bool sentence_end(const std::string& w) { return one_of(w, {".", ";", "!", "?"}); }

/// Words [begin, end) of the sentence: a marker phrase ("at the base") or a keep clause.
struct Range {
  std::size_t begin = 0, end = 0;
};

class Reader {
 public:
  Reader(std::string_view text, const std::vector<std::string>& objects)
      : text_(text), names_(objects), words_(tokenize(text)) {}

  Instruction read() {
    if (words_.empty()) throw InstructionError("the instruction is empty. " + instruction_forms());
    find_mentions();
    find_keeps();
    Instruction ins;
    ins.keep = keep_;
    ins.family = family();
    switch (ins.family) {
      case TaskFamily::Stack:
      case TaskFamily::Put:
        read_columns(ins);
        break;
      case TaskFamily::Pyramid:
        read_pyramid(ins);
        break;
      case TaskFamily::L:
        ins.corner = single(spans_before(markers({"at", "in", "as", "on", "for"}, {"corner"})),
                            "the L's corner");
        break;
      default:
        read_kitchen(ins);
    }
    return ins;
  }

 private:
  std::string quoted() const { return "\"" + std::string(text_) + "\""; }
  [[noreturn]] void fail(const std::string& why) const {
    throw InstructionError(quoted() + ": " + why);
  }
  bool word_is(std::size_t i, std::initializer_list<const char*> set) const {
    return i < words_.size() && one_of(words_[i], set);
  }
  bool has_word(std::initializer_list<const char*> set) const {
    return std::any_of(words_.begin(), words_.end(), [&](const auto& w) { return one_of(w, set); });
  }
  bool has_sequence(const Words& seq, std::size_t from = 0) const { return find(seq, from) >= 0; }
  long find(const Words& seq, std::size_t from = 0, std::size_t to = std::string::npos) const {
    to = std::min(to, words_.size());
    for (std::size_t i = from; i + seq.size() <= to; ++i)
      if (std::equal(seq.begin(), seq.end(), words_.begin() + static_cast<long>(i)))
        return static_cast<long>(i);
    return -1;
  }

  // ---- mentions ------------------------------------------------------------------------------

  const Phrase* phrase_at(std::size_t i) const {
    for (const auto& p : names_.phrases())
      if (i + p.words.size() <= words_.size() &&
          std::equal(p.words.begin(), p.words.end(), words_.begin() + static_cast<long>(i)))
        return &p;
    return nullptr;
  }

  void find_mentions() {
    for (std::size_t i = 0; i < words_.size();) {
      if (const Phrase* p = phrase_at(i)) {
        mentions_.push_back({i, i + p->words.size(), p->object});
        i += p->words.size();
        continue;
      }
      check_colour(i);
      ++i;
    }
  }

  // A colour word that names no cube of the scene: an error when it is meant for a cube (a cube
  // noun follows, or the scene has cubes and no other object's name follows: "the yellow
  // sponge" is a sponge).
  void check_colour(std::size_t i) const {
    if (!kColourWords.count(words_[i])) return;
    const bool cube_noun = word_is(i + 1, {"cube", "cubes", "one", "block", "blocks"});
    const Phrase* next = i + 1 < words_.size() ? phrase_at(i + 1) : nullptr;
    if (!cube_noun && (names_.cubes().empty() || (next && !is_cube(next->object)))) return;
    if (names_.cubes().empty())
      throw InstructionError(
          "there is no " + words_[i] +
          " cube in the scene; it has no cubes (objects: " + names_.object_list() + ")");
    throw InstructionError("there is no " + words_[i] + " cube in the scene; its cubes are " +
                           names_.cube_colours());
  }

  const Mention* mention_ending_at(std::size_t end) const {
    for (const auto& m : mentions_)
      if (m.end == end) return &m;
    return nullptr;
  }
  const Mention* mention_starting_at(std::size_t begin) const {
    for (const auto& m : mentions_)
      if (m.begin == begin) return &m;
    return nullptr;
  }

  // The list of objects that ends just before word `end` ("red and blue cube" before "at the
  // base").
  Span span_before(std::size_t end) const {
    Span s{{}, end, end};
    std::size_t k = end;
    while (k > 0) {
      if (const Mention* m = mention_ending_at(k)) {
        s.objects.insert(s.objects.begin(), m->object);
        k = m->begin;
      } else if (list_word(words_[k - 1])) {
        --k;
      } else {
        break;
      }
      if (!s.objects.empty()) s.begin = k;
    }
    return s;
  }

  // The list of objects that starts at word `begin` ("the green cube" after "don't move").
  Span span_after(std::size_t begin) const {
    Span s{{}, begin, begin};
    for (std::size_t k = begin; k < words_.size();) {
      if (const Mention* m = mention_starting_at(k)) {
        s.objects.push_back(m->object);
        k = m->end;
        s.end = k;
      } else if (list_word(words_[k])) {
        ++k;
      } else {
        break;
      }
    }
    return s;
  }

  // "<prep> [article] <noun>" markers, e.g. at/as/on + the + base/bottom. "top" followed by
  // "of" is a support ("on top of the blue cube"), not the top of a pyramid.
  std::vector<Range> markers(std::initializer_list<const char*> preps,
                             std::initializer_list<const char*> nouns) const {
    std::vector<Range> out;
    for (std::size_t i = 0; i + 1 < words_.size(); ++i) {
      if (!one_of(words_[i], preps)) continue;
      std::size_t n = i + 1;
      if (article(words_[n])) ++n;
      if (n < words_.size() && one_of(words_[n], nouns) && !word_is(n + 1, {"of"}))
        out.push_back({i, n + 1});
    }
    return out;
  }

  std::vector<Span> spans_before(const std::vector<Range>& ms) const {
    std::vector<Span> out;
    for (const auto& m : ms) out.push_back(span_before(m.begin));
    return out;
  }

  // The one object the spans name together ("" when none); more is an error naming `role`.
  std::string single(const std::vector<Span>& spans, const std::string& role) const {
    std::vector<std::string> named;
    for (const auto& s : spans)
      for (const auto& o : s.objects) add_unique(named, o);
    if (named.size() > 1) fail("names " + listing(named) + " for " + role + "; it takes one");
    return named.empty() ? "" : named[0];
  }

  // ---- "keep X at its original position" ------------------------------------------------------

  // The end of the phrase that says "where it was" within the sentence from `from`, or 0.
  std::size_t stay_phrase_end(std::size_t from) const {
    static const std::vector<Words> stay = {{"original", "position"},
                                            {"original", "positions"},
                                            {"original", "place"},
                                            {"original", "spot"},
                                            {"in", "place"},
                                            {"in", "its", "place"},
                                            {"in", "their", "place"},
                                            {"in", "position"},
                                            {"where", "it", "is"},
                                            {"where", "it", "was"},
                                            {"where", "they", "are"},
                                            {"as", "it", "is"},
                                            {"its", "position"},
                                            {"its", "place"},
                                            {"still"},
                                            {"fixed"},
                                            {"unmoved"},
                                            {"untouched"},
                                            {"alone"},
                                            {"stationary"}};
    std::size_t to = from;
    while (to < words_.size() && !sentence_end(words_[to])) ++to;
    long best = -1;
    std::size_t best_end = 0;
    for (const auto& s : stay) {
      const long at = find(s, from, to);
      if (at >= 0 && (best < 0 || at < best))
        best = at, best_end = static_cast<std::size_t>(at) + s.size();
    }
    return best < 0 ? 0 : best_end;
  }

  // "don't move", "do not move", "never move", "without moving", "not moving": the word after.
  std::size_t dont_move_end(std::size_t i) const {
    if (word_is(i, {"don't", "dont", "never", "without", "not"}) &&
        word_is(i + 1, {"move", "moving", "touch", "touching"}))
      return i + 2;
    if (word_is(i, {"do"}) && word_is(i + 1, {"not"}) && word_is(i + 2, {"move", "touch"}))
      return i + 3;
    return 0;
  }

  // Keep clauses: their objects are kept, and their words name nothing else.
  void find_keeps() {
    for (std::size_t i = 0; i < words_.size(); ++i) {
      std::size_t end = 0;
      if (word_is(i, {"keep", "keeping", "leave", "leaving"})) {
        end = stay_phrase_end(i + 1);
      } else if (const std::size_t verb_end = dont_move_end(i)) {
        end = span_after(verb_end).end;
      }
      if (end <= i) continue;
      for (const auto& m : mentions_)
        if (m.begin >= i && m.end <= end) add_unique(keep_, m.object);
      kept_.push_back({i, end});
    }
  }

  // Mentions outside the keep clauses, in order.
  std::vector<const Mention*> main_mentions(bool cubes_only) const {
    std::vector<const Mention*> out;
    for (const auto& m : mentions_) {
      const bool kept = std::any_of(kept_.begin(), kept_.end(), [&](const Range& k) {
        return m.begin >= k.begin && m.end <= k.end;
      });
      if (!kept && (!cubes_only || is_cube(m.object))) out.push_back(&m);
    }
    return out;
  }

  // ---- the family ----------------------------------------------------------------------------

  TaskFamily family() const {
    if (has_word({"pyramid", "pyramids"})) return TaskFamily::Pyramid;
    if (has_word({"l"})) return TaskFamily::L;
    if (has_word({"stack", "stacks", "stacked", "stacking", "tower", "pile"}) ||
        has_sequence({"on", "top", "of", "each", "other"}) ||
        has_sequence({"on", "top", "of", "one", "another"}))
      return TaskFamily::Stack;
    if (has_word({"clean", "cleaning", "scrub", "wipe", "wash"})) return TaskFamily::Clean;
    if (has_word({"cook", "cooking", "fry", "grill", "sear"})) return TaskFamily::CookSteak;
    if (has_word({"sponge", "sponges"}) && has_word({"sink"})) return TaskFamily::MoveWet;
    if (has_word({"put", "place", "set", "move", "lay", "bring"}) && !columns(false).pairs.empty())
      return TaskFamily::Put;
    fail("this is no task the reader knows. " + instruction_forms());
  }

  // ---- stacks and pairs ----------------------------------------------------------------------

  // A mention right after "on", "onto", "on top of", "upon", "atop" (articles between).
  bool is_support(const Mention& m) const {
    std::size_t k = m.begin;
    while (k > 0 && article(words_[k - 1])) --k;
    if (k == 0) return false;
    const std::string& w = words_[k - 1];
    if (one_of(w, {"onto", "upon", "atop", "on"})) return true;
    return w == "of" && k >= 3 && words_[k - 2] == "top" && words_[k - 3] == "on";
  }

  // Objects followed by "at the bottom" / "as the base": a stack's base named by its place.
  std::vector<std::string> bottom_named() const {
    std::vector<std::string> out;
    for (const auto& s : spans_before(markers({"at", "as", "on", "for", "in"}, {"bottom", "base"})))
      for (const auto& o : s.objects) add_unique(out, o);
    return out;
  }

  struct Columns {
    std::vector<Placement> pairs;
    std::vector<std::string> loose;  ///< named, put on nothing
    std::vector<std::string>
        bare;                  ///< supports named with nothing put on them yet ("all cubes on X")
    bool list_on_one = false;  ///< several objects put on one support
  };

  // Reads "A on B", "A on B on C", "A, B and C on D", "A on B and C on A" into pairs. A list put
  // on one support is a column: the first on the support, each next on the one before.
  Columns columns(bool cubes_only, const std::vector<std::string>& skip = {}) const {
    Columns c;
    std::vector<std::string> pending;
    std::string previous_support;
    for (const Mention* m : main_mentions(cubes_only)) {
      if (contains(skip, m->object)) continue;
      if (!is_support(*m)) {
        pending.push_back(m->object);
        previous_support.clear();
        continue;
      }
      if (pending.empty() && !previous_support.empty())
        c.pairs.push_back({previous_support, m->object});
      else if (pending.empty())
        add_unique(c.bare, m->object);
      for (std::size_t k = 0; k < pending.size(); ++k)
        c.pairs.push_back({pending[k], k == 0 ? m->object : pending[k - 1]});
      c.list_on_one = c.list_on_one || pending.size() > 1;
      pending.clear();
      previous_support = m->object;
    }
    c.loose = pending;
    return c;
  }

  // The pairs in an order that can be carried out; an object put in two places, or on itself
  // through others, is an error.
  std::vector<Placement> ordered(const std::vector<Placement>& pairs) const {
    std::map<std::string, std::string> support;
    for (const auto& p : pairs) {
      if (p.object == p.support) fail("puts " + p.object + " on itself");
      if (support.count(p.object) && support[p.object] != p.support)
        fail("puts " + p.object + " on both " + support[p.object] + " and " + p.support);
      support[p.object] = p.support;
    }
    std::vector<Placement> out;
    std::set<std::string> done;
    while (out.size() < support.size()) {
      const std::size_t before = out.size();
      for (const auto& p : pairs)
        if (!done.count(p.object) && (!support.count(p.support) || done.count(p.support))) {
          out.push_back(p);
          done.insert(p.object);
        }
      if (out.size() == before) fail("its pairs put the objects on each other in a circle");
    }
    return out;
  }

  // The supports nothing puts anywhere (the bottoms of the columns).
  static std::vector<std::string> roots(const std::vector<Placement>& pairs) {
    std::vector<std::string> out;
    for (const auto& p : pairs)
      if (std::none_of(pairs.begin(), pairs.end(),
                       [&](const Placement& q) { return q.object == p.support; }))
        add_unique(out, p.support);
    return out;
  }

  // The column standing on `base`, bottom first; two things put on one is an error for a stack.
  std::vector<std::string> column_on(const std::string& base,
                                     const std::vector<Placement>& pairs) const {
    std::vector<std::string> out;
    for (std::string below = base;;) {
      std::vector<std::string> above;
      for (const auto& p : pairs)
        if (p.support == below) above.push_back(p.object);
      if (above.empty()) return out;
      if (above.size() > 1)
        fail("puts " + listing(above) + " directly on " + below + "; a stack is one column");
      out.push_back(above[0]);
      below = above[0];
    }
  }

  void read_columns(Instruction& ins) const {
    const bool stack = ins.family == TaskFamily::Stack;
    const std::vector<std::string> bottom = bottom_named();
    const Columns c = columns(stack, bottom);
    const std::vector<Placement> pairs = ordered(c.pairs);
    if (!stack && !c.list_on_one && c.loose.empty()) {
      ins.placements = pairs;
      const auto r = roots(pairs);
      if (r.size() == 1) ins.base = r[0];
      return;
    }
    ins.family = TaskFamily::Stack;  // "put A, B and C on D" is a stack on D
    std::vector<std::string> bases = bottom;
    if (bases.empty()) bases = roots(pairs);
    if (bottom.empty())
      for (const auto& b : c.bare) add_unique(bases, b);
    read_stack(ins, bases, pairs, c.loose);
  }

  void read_stack(Instruction& ins, const std::vector<std::string>& bases,
                  const std::vector<Placement>& pairs,
                  const std::vector<std::string>& loose) const {
    if (bases.size() > 1) fail("names " + listing(bases) + " as the base; a stack has one");
    if (!bases.empty()) ins.base = bases[0];
    if (!ins.base.empty())
      for (const auto& o : column_on(ins.base, pairs)) add_unique(ins.on_top, o);
    for (const auto& r : roots(pairs))
      if (r != ins.base) {
        add_unique(ins.on_top, r);
        for (const auto& o : column_on(r, pairs)) add_unique(ins.on_top, o);
      }
    for (const auto& o : loose)
      if (o != ins.base) add_unique(ins.on_top, o);
    const bool all =
        has_word({"all", "every", "everything", "each", "rest", "remaining", "others", "other"});
    if (ins.base.empty() || !(all || ins.on_top.empty())) return;
    for (const auto& cube : names_.cubes())
      if (cube != ins.base && !contains(ins.keep, cube)) add_unique(ins.on_top, cube);
  }

  // ---- pyramids ------------------------------------------------------------------------------

  std::vector<std::string> cubes_of(const std::vector<Span>& spans) const {
    std::vector<std::string> out;
    for (const auto& s : spans)
      for (const auto& o : s.objects)
        if (is_cube(o)) add_unique(out, o);
    return out;
  }

  void read_pyramid(Instruction& ins) const {
    std::vector<Span> base_spans = spans_before(
        markers({"at", "as", "for", "on", "in", "forming", "form"}, {"base", "bottom"}));
    for (const char* noun : {"base", "bottom"})
      for (long at = find({noun, "of"}); at >= 0;
           at = find({noun, "of"}, static_cast<std::size_t>(at) + 1))
        base_spans.push_back(span_after(static_cast<std::size_t>(at) + 2));
    std::vector<std::string> base = cubes_of(base_spans);
    const std::vector<std::string> top =
        cubes_of(spans_before(markers({"at", "as", "on"}, {"top"})));
    if (top.size() > 1) fail("names " + listing(top) + " for the pyramid's top; it takes one");
    if (!top.empty()) ins.top = top[0];
    if (base.empty()) {
      for (const Mention* m : main_mentions(true))
        if (m->object != ins.top) add_unique(base, m->object);
      if (base.size() == 1 || base.size() > 2)
        fail("names " + listing(base) +
             " for the pyramid without saying which two are at the base (e.g. \"build a pyramid "
             "with red and blue cube at the base\")");
    }
    if (!base.empty() && base.size() != 2)
      fail("names " + std::to_string(base.size()) + " cube(s) for the pyramid's base (" +
           listing(base) + "); it has two (e.g. \"red and blue cube at the base\")");
    if (contains(base, ins.top)) fail("puts " + ins.top + " both at the base and at the top");
    ins.pyramid_base = base;
  }

  // ---- kitchen tasks -------------------------------------------------------------------------

  // The first object named right after one of `preps` ("with the sponge", "to the sink").
  std::string object_after(std::initializer_list<const char*> preps) const {
    for (std::size_t i = 0; i < words_.size(); ++i)
      if (one_of(words_[i], preps))
        if (const Span s = span_after(i + 1); !s.objects.empty()) return s.objects[0];
    return "";
  }

  void read_kitchen(Instruction& ins) const {
    if (ins.family == TaskFamily::Clean) ins.tool = object_after({"with", "using"});
    if (ins.family == TaskFamily::MoveWet) {
      ins.tool = object_after({"using", "with"});
      ins.destination = object_after({"to", "into", "in", "over"});
    }
    if (ins.family == TaskFamily::CookSteak)
      ins.destination = object_after({"on", "onto", "in", "into"});
    for (const Mention* m : main_mentions(false))
      if (m->object != ins.tool && m->object != ins.destination) {
        ins.object = m->object;
        break;
      }
    for (std::size_t i = 0; i + 1 < words_.size() && ins.arm.empty(); ++i)
      if (word_is(i, {"left", "right"}) && word_is(i + 1, {"robot", "arm", "hand", "gripper"}))
        ins.arm = words_[i];
  }

  std::string_view text_;
  Names names_;
  Words words_;
  std::vector<Mention> mentions_;
  std::vector<Range> kept_;  ///< word spans of the keep clauses
  std::vector<std::string> keep_;
};

}  // namespace

std::string to_string(TaskFamily family) {
  switch (family) {
    case TaskFamily::Stack:
      return "stack";
    case TaskFamily::Put:
      return "put";
    case TaskFamily::Pyramid:
      return "pyramid";
    case TaskFamily::L:
      return "l";
    case TaskFamily::Clean:
      return "clean";
    case TaskFamily::MoveWet:
      return "wet";
    case TaskFamily::CookSteak:
      return "steak";
  }
  return "?";
}

std::string Instruction::describe() const {
  const auto either = [](const std::string& s) {
    return s.empty() ? std::string("(not named)") : s;
  };
  std::string s = to_string(family);
  switch (family) {
    case TaskFamily::Stack:
      s += ": on " + either(base) + " " + (on_top.empty() ? "(not named)" : join(on_top, ", ")) +
           " (bottom first)";
      break;
    case TaskFamily::Put:
      for (std::size_t i = 0; i < placements.size(); ++i)
        s += std::string(i == 0 ? ": " : "; ") + placements[i].object + " on " +
             placements[i].support;
      break;
    case TaskFamily::Pyramid:
      s += ": base " + (pyramid_base.empty() ? "(not named)" : listing(pyramid_base)) + ", top " +
           either(top);
      break;
    case TaskFamily::L:
      s += ": corner " + either(corner);
      break;
    default:
      s += ": " + either(object);
      if (!tool.empty()) s += " with " + tool;
      if (!destination.empty()) s += " to " + destination;
      if (!arm.empty()) s += " by the " + arm + " robot";
  }
  if (!keep.empty()) s += "; keep " + listing(keep);
  return s;
}

Instruction read_instruction(std::string_view text, const std::vector<std::string>& objects) {
  return Reader(text, objects).read();
}

std::string instruction_forms() {
  return "Understood: stacks (\"stack all cubes on top of the blue one\", \"put the red, green and "
         "orange cubes on top of the blue cube\", \"make a stack of cubes on the red one\"), "
         "pairs (\"put the red cube on the blue cube and the green cube on the red cube\"), "
         "pyramids (\"build a pyramid with red and blue cube at the base\", \"... and the green "
         "cube at the top. keep the red cube at its original position\"), the letter L (\"write "
         "the letter L flat on the table\", \"... with the red cube at the corner\"), cleaning "
         "(\"clean the pan with the sponge\"), moving the wet sponge (\"move the sponge to the "
         "sink with the left robot ... using the pan\") and cooking (\"cook the steak\"); any "
         "colour of a cube in the scene.";
}

}  // namespace narrate
