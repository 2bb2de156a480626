// `excellgen convert IN --out OUT [--spz-version 3|4]`: reads any scene format and
// writes the one OUT's extension names (.compressed.ply is checked before .ply).
#include <cctype>
#include <cstdio>

#include "cli/args.h"
#include "cli/commands.h"
#include "io/scene_io.h"

namespace exg::cli {
namespace {

enum class OutFormat { unknown, ply, compressed_ply, spz, glb };

bool ends_with_nocase(const std::string& s, const std::string& suffix) {
  if (s.size() < suffix.size()) return false;
  for (size_t i = 0; i < suffix.size(); ++i)
    if (std::tolower(static_cast<unsigned char>(s[s.size() - suffix.size() + i])) != suffix[i]) return false;
  return true;
}

OutFormat out_format(const std::string& path) {
  if (ends_with_nocase(path, ".compressed.ply")) return OutFormat::compressed_ply;
  if (ends_with_nocase(path, ".ply")) return OutFormat::ply;
  if (ends_with_nocase(path, ".spz")) return OutFormat::spz;
  if (ends_with_nocase(path, ".glb")) return OutFormat::glb;
  return OutFormat::unknown;
}

const char* out_format_name(OutFormat f) {
  switch (f) {
    case OutFormat::ply: return "ply";
    case OutFormat::compressed_ply: return "compressed-ply (PlayCanvas)";
    case OutFormat::spz: return "spz";
    case OutFormat::glb: return "glb (KHR_gaussian_splatting)";
    case OutFormat::unknown: break;
  }
  return "unknown";
}

Status write_scene(const GaussianScene& scene, const std::string& path, OutFormat f, int spz_version) {
  if (f == OutFormat::ply) return io::write_ply_file(scene, path);
  if (f == OutFormat::compressed_ply) return io::write_compressed_ply_file(scene, path);
  if (f == OutFormat::glb) return io::write_gltf_splats_file(scene, path);
  io::SpzWriteOptions o;
  o.version = spz_version;
  return io::write_spz_file(scene, path, o);
}

}  // namespace

int cmd_convert(int argc, char** argv) {
  Args args;
  Status st = args.parse(argc, argv, {"out", "spz-version"}, {});
  if (!st.ok()) return fail("convert", st.message());
  if (args.positional().size() != 1) return fail("convert", "expected one input FILE argument");
  if (!args.has("out")) return fail("convert", "missing --out OUT (.ply, .compressed.ply, .spz or .glb)");
  const std::string out = args.get("out");
  const OutFormat format = out_format(out);
  if (format == OutFormat::unknown)
    return fail("convert", "--out " + out + ": unknown output extension (expected .ply, .compressed.ply, .spz or .glb)");
  long spz_version;
  st = args.get_int("spz-version", 3, 4, 3, spz_version);
  if (!st.ok()) return fail("convert", st.message());
  if (args.has("spz-version") && format != OutFormat::spz) return fail("convert", "--spz-version needs a .spz output");

  GaussianScene scene;
  io::SceneFormat in_format = io::SceneFormat::unknown;
  st = io::read_scene_file(args.positional()[0], scene, &in_format);
  if (!st.ok()) return fail("convert", st.message());
  st = write_scene(scene, out, format, static_cast<int>(spz_version));
  if (!st.ok()) return fail("convert", st.message());

  std::printf("read: %s (%s, %zu splats, sh_degree %d)\n", args.positional()[0].c_str(),
              io::scene_format_name(in_format), scene.size(), scene.sh_degree);
  if (format != OutFormat::ply && scene.feature_count() > 0)
    std::printf("dropped: %zu feature channels (%s has no place for them)\n", scene.feature_count(),
                out_format_name(format));
  std::printf("wrote: %s (%s)\n", out.c_str(), out_format_name(format));
  return 0;
}

}  // namespace exg::cli
