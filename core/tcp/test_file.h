// Test files: how a test id and its reported source file are matched against a change. A test's own
// file is its `file` when the runner reported one, else the file part of a path-like id
// ("tests/test_x.py::test_y", "spec/foo_spec.rb"); its stem is that file's base name, or a class id's last
// segment ("org.x.FooSuite"), without the affixes test frameworks add (Suite, Test, Tests, Spec, IT,
// test_, _test, _spec), lowercased, '_' and '-' removed: FooSuite, FooTest, test_foo and foo_spec all
// have the stem "foo", as do Foo.scala and foo.py. Pure functions; thread-safe.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "core/tcp/name_facts.h"

namespace qprio::tcp {

class ChangeSet;

// The file a test id names, when it is path-like (holds a '/' or "::"): the part before "::", '#' or ' ';
// empty otherwise.
std::string_view file_of_id(std::string_view test) noexcept;

// The normalised stem of a file path (its base name without extension) and of a class or module id (its
// last dotted segment, or the class before a lowercase method: "FooTest.testBar"); empty when nothing is left.
std::string file_stem(std::string_view path);
std::string id_stem(std::string_view id);
// The stem of a test: of its file when known, else of its id's file part, else of its id.
std::string test_stem(std::string_view test, std::string_view file);

// Lowercased words of a path or id: split at '/', '.', ':', '_', '-', ' ', digits kept in words, and at
// lower-to-upper case changes ("BlockManagerSuite" -> block, manager, suite). Words of one letter dropped.
std::vector<std::string> name_tokens(std::string_view text);
// The same words as 64-bit hashes (util::Fnv1a64 of the lowercased word), appended to `out`: what the
// name signal compares, without a string per word.
void name_token_hashes(std::string_view text, std::vector<std::uint64_t>& out);
// The distinct hashes of the words of `text` and `more` together, sorted, appended to `out`: one test's
// token set (its name and its file), as the name signal sums it.
void distinct_token_hashes(std::string_view text, std::string_view more, std::vector<std::uint64_t>& out);

// Whether the test's own file is in `changes`: its file (else its id's file part) changed, or a changed
// file has the test's stem.
bool own_file_changed(std::string_view test, std::string_view file, const ChangeSet& changes);
// The same answer from what NameFacts worked out of `test` once (`facts`, NameFacts::of its id).
bool own_file_changed(std::string_view test, std::string_view file, const NameFacts::Of& facts, const ChangeSet& changes);
// Whether `file` is the file part of `test`'s id (then the name's facts hold the file's stem and tokens).
inline bool is_id_file(std::string_view test, std::string_view file, const NameFacts::Of& facts) noexcept {
  return facts.id_file_length > 0 && file == test.substr(0, facts.id_file_length);
}

}  // namespace qprio::tcp
