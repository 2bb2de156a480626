// Bundles across format versions: the golden bundle of every released version
// (tests/data/golden) loads and generates the same bytes; a bundle from a newer
// minor version (an unknown optional section, Metadata fields this runtime
// does not know) still loads and generates the same; what needs a newer
// runtime (an unknown required section, another major version) is refused
// with a message naming the versions.
#include <doctest/doctest.h>

#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bake/bundle_file.h"
#include "bundle/bundle.h"
#include "bundle_next_generated.h"
#include "support/run_cli.h"
#include "util/file.h"

namespace {

const std::string kGolden = std::string(EXG_SOURCE_DIR) + "/tests/data/golden/";

struct GoldenEntry {
  std::string file, version, fast, exact;
};

std::vector<GoldenEntry> golden_entries() {
  std::ifstream f(kGolden + "expected.txt");
  std::vector<GoldenEntry> out;
  std::string line;
  while (std::getline(f, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    GoldenEntry e;
    in >> e.file >> e.version >> e.fast >> e.exact;
    if (!e.exact.empty()) out.push_back(e);
  }
  return out;
}

// sha256 of the PLY that `generate` writes for the golden settings.
std::string generated_sha(const std::string& bundle, const std::string& mode, const std::string& extra = "") {
  const std::string ply = "/tmp/exg_test_golden_" + mode + ".ply";
  const exg::test::RunResult r = exg::test::run_cli("generate " + bundle + " --volume exemplar --seed 5 --threads 1 --" +
                                                    mode + extra + " --out " + ply);
  if (r.exit_code != 0) return "generate failed: " + r.out;
  const exg::test::RunResult sha = exg::test::run_command("sha256sum " + ply);
  std::remove(ply.c_str());
  return sha.out.substr(0, 64);
}

}  // namespace

// Without the coarse context term the distance is the one before it, and so
// are the bytes: the hashes recorded before the term landed (expected.txt).
TEST_CASE("bundle versions: --no-coarse-context generates the bytes recorded before the coarse context term") {
  const std::string path = kGolden + "plant2000_v1.1.exgb";
  CHECK(generated_sha(path, "fast", " --no-coarse-context") ==
        "92e91025968470446afee4702336a7c19732757b264f49834dccd3cc6e410f89");
  CHECK(generated_sha(path, "exact", " --no-coarse-context") ==
        "e4ac69c1af90ec90ff395d835e1c41aa51283ed0eae274cfca378ab71e63af0d");
}

namespace {

// The sections of a bundle file, as written (kind, flags, bytes).
std::vector<exg::RawSection> sections_of(const std::vector<uint8_t>& file, uint32_t& header_flags) {
  exg::bundle::BundleHeader h;
  std::memcpy(&h, file.data(), sizeof h);
  header_flags = h.flags;
  std::vector<exg::RawSection> out;
  for (uint32_t i = 0; i < h.section_count; ++i) {
    exg::bundle::SectionEntry e;
    std::memcpy(&e, file.data() + sizeof h + i * sizeof e, sizeof e);
    out.push_back({e.kind, e.flags, std::vector<uint8_t>(file.begin() + static_cast<long>(e.offset),
                                                         file.begin() + static_cast<long>(e.offset + e.size))});
  }
  return out;
}

exg::Status load(const std::vector<uint8_t>& bytes, exg::Bundle& b) {
  return exg::Bundle::load_memory(bytes.data(), bytes.size(), "test.exgb", exg::BundleLoadOptions(), b);
}

}  // namespace

TEST_CASE("bundle versions: every released version's golden bundle loads and generates the recorded bytes") {
  const std::vector<GoldenEntry> entries = golden_entries();
  REQUIRE(entries.size() >= 2);
  for (const GoldenEntry& e : entries) {
    const std::string path = kGolden + e.file;
    exg::Bundle b;
    const exg::Status st = exg::Bundle::load_file(path, exg::BundleLoadOptions(), b);
    REQUIRE_MESSAGE(st.ok(), e.file << ": " << st.message());
    CHECK(std::to_string(b.format_version()) + "." + std::to_string(b.minor_version()) == e.version);
    CHECK(b.trained());
    const exg::test::RunResult info = exg::test::run_cli("info " + path);
    CHECK(info.out.find("format: excellgen bundle v" + e.version) != std::string::npos);
    CHECK_MESSAGE(generated_sha(path, "fast") == e.fast, e.file);
    CHECK_MESSAGE(generated_sha(path, "exact") == e.exact, e.file);
  }
}

TEST_CASE("bundle versions: a newer minor version's optional section and fields load; what needs a newer runtime is refused") {
  const GoldenEntry newest = golden_entries().back();
  std::vector<uint8_t> file;
  REQUIRE(exg::read_file_bytes(kGolden + newest.file, file).ok());
  uint32_t flags = 0;
  std::vector<exg::RawSection> sections = sections_of(file, flags);
  REQUIRE(sections.size() == 4);
  REQUIRE(sections[0].kind == static_cast<uint32_t>(exg::bundle::SectionKind::metadata));

  // A later writer: its Metadata has fields this runtime does not know, and it
  // adds an optional section of a kind this runtime does not know.
  exg::schema_next::MetadataT next;
  flatbuffers::GetRoot<exg::schema_next::Metadata>(sections[0].bytes.data())->UnPackTo(&next);
  // The old bytes read by the newer schema: the same values, the new fields absent.
  exg::Bundle current;
  REQUIRE(load(file, current).ok());
  CHECK(next.source_name == current.metadata().source_name);
  CHECK(next.next_note.empty());
  next.next_note = "written by a newer baker";
  next.next_count = 42;
  flatbuffers::FlatBufferBuilder fbb;
  fbb.Finish(exg::schema_next::Metadata::Pack(fbb, &next));
  std::vector<exg::RawSection> newer = sections;
  newer[0].bytes.assign(fbb.GetBufferPointer(), fbb.GetBufferPointer() + fbb.GetSize());
  REQUIRE(newer[0].bytes.size() > sections[0].bytes.size());
  newer.push_back({77, exg::bundle::kSectionOptional, std::vector<uint8_t>(100, 0xAB)});
  const uint32_t minor = exg::bundle::kFormatMinorVersion + 3;
  const std::vector<uint8_t> newer_file = exg::assemble_bundle(newer, flags, minor);
  exg::Bundle b;
  const exg::Status st = load(newer_file, b);
  REQUIRE_MESSAGE(st.ok(), st.message());
  CHECK(b.minor_version() == minor);
  const std::string path = "/tmp/exg_test_newer_minor.exgb";
  REQUIRE(exg::write_file_atomic(path, newer_file.data(), newer_file.size()).ok());
  CHECK(generated_sha(path, "fast") == newest.fast);
  std::remove(path.c_str());

  // The unknown section's checksum still counts: a damaged file is not intact.
  std::vector<uint8_t> damaged = newer_file;
  damaged[damaged.size() - 10] ^= 0x01;  // inside the optional section, the last one
  CHECK(load(damaged, b).code() == exg::StatusCode::corrupt);

  // The same section without the optional flag: this runtime cannot read the bundle.
  newer.back().flags = 0;
  exg::Status refused = load(exg::assemble_bundle(newer, flags, minor), b);
  CHECK(refused.code() == exg::StatusCode::version_mismatch);
  CHECK(refused.message().find("kind 77 is required by bundle version 1." + std::to_string(minor)) != std::string::npos);
  CHECK(refused.message().find("use a newer runtime") != std::string::npos);

  // Another major version, newer or older.
  for (uint32_t major : {2u, 0u}) {
    std::vector<uint8_t> other = exg::assemble_bundle(sections, flags, 0);
    exg::bundle::BundleHeader h;
    std::memcpy(&h, other.data(), sizeof h);
    h.format_version = major;
    h.header_crc = 0;
    std::memcpy(other.data(), &h, sizeof h);
    refused = load(other, b);
    CHECK(refused.code() == exg::StatusCode::version_mismatch);
    CHECK(refused.message().find("bundle format version " + std::to_string(major) + ".0 is not supported") !=
          std::string::npos);
    CHECK(refused.message().find(major > 1 ? "use a newer runtime" : "re-bake the exemplar") != std::string::npos);
  }
}
