// excellgen: the offline tool (bake, info, render, ...). Sub-commands live in
// cmd_*.cpp; this file only dispatches.
#include <cstdio>
#include <cstring>
#include <string>
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "cli/commands.h"

namespace exg::cli {

int fail(const char* command, const std::string& message) {
  std::fprintf(stderr, "excellgen %s: error: %s\n", command, message.c_str());
  return 1;
}

}  // namespace exg::cli

static void usage(FILE* to) {
  std::fprintf(to,
               "usage: excellgen <command> [options]\n"
               "commands:\n"
               "  bake EXEMPLAR --out NAME.exgb [--center x,y,z --size S --yaw DEG --up x,y,z]\n"
               "       [--finest 128 --fine 64 --coarse 16] [--opacity-threshold 0.1] [--height-m H | --metres-per-unit U]\n"
               "       [--selection S.json | --clusters 10 --kmeans-iterations 10 --seed 1 --smooth-radius 2\n"
               "        --keep-clusters a,b --drop-clusters a,b]\n"
               "       [--preset default|paper|tiny] [--iterations N (0: untrained)] [--batch B] [--lr X] [--train-seed S]\n"
               "       [--width 16 --levels 2 --blocks 1] [--checkpoint F] [--resume] [--loss-log F] [--loss-plot F]\n"
               "       [--threads T] [--credit TEXT | --credit-file F] [--licence TEXT | --licence-file F] [--quality]\n"
               "       [--preview CLUSTERS.png]\n"
               "                                 bake an exemplar into a versioned bundle\n"
               "  eval BUNDLE --volume exemplar|box:x0,y0,z0,x1,y1,z1|exemplar-box:...|mesh:FILE.glb|scene:FILE [--seeds 1,2]\n"
               "       [--threads T]\n"
               "       [--method NAME] [--baseline NAME|all] [--render G.png] [GENERATION OPTIONS]\n"
               "                                 generate and print coverage, spill, IoU, feature distances, structure\n"
               "  generate BUNDLE --volume exemplar|box:...|exemplar-box:...|mesh:FILE.glb|scene:FILE --seed N (1..)\n"
               "       --out scene.ply|.spz|.glb [--stats]\n"
               "       [--render G.png] [--threads T] [--translate x,y,z --yaw DEG --scale S] [GENERATION OPTIONS]\n"
               "       [--cache DIR]    (reuse or store the result in the generation cache DIR)\n"
               "                                 generate splats for a volume (GCA, patch consistency, assembly)\n"
               "  tiles BUNDLE --box x0,y0,z0,x1,y1,z1 | --band MESH.glb,HEIGHT_M[,x0,z0,x1,z1] | --mesh MESH.glb --seed N --out field.ply\n"
               "       [--metres-per-unit U] [--margin CELLS] [--order forward|reverse|interleaved] [--limit-tiles K]\n"
               "       [--threads T] [--stats] [--seams] [GENERATION OPTIONS]\n"
               "                                 an exemplar-scale volume (metres, any extent) generated in seamless tiles\n"
               "     GENERATION OPTIONS (generate, eval and tiles): [--exact | --fast] [--steps 7 --mode-steps 1]\n"
               "       [--patch-iterations 7 --vote-iterations 5] [--fast-rounds 4 --fast-cold-rounds 8 --fast-random 2]\n"
               "       [--strict-vote] [--no-coarse-context] [--source-balance 0.5 (0: plain nearest neighbour)] [--budget-mb M]\n"
               "  convert IN --out OUT [--spz-version 3|4]\n"
               "                                 rewrite a scene as .ply, .spz, .compressed.ply or .glb (by OUT's extension)\n"
               "  info FILE                      summary of a Gaussian scene (.ply, .splat, .spz, .glb/.gltf)\n"
               "  render FILE --out X.png [--width W] [--height H] [--view K] [--backend cpu]\n"
               "         [--threads T] [--background r,g,b] [--sh-degree D] [--pale-stats]\n"
               "                                 render one of the documented orbit views (K = 0..8)\n"
               "  select FILE --preview X.png [--selection S.json | --clusters K --iterations I --seed S\n"
               "         --smooth-radius R --keep-clusters a,b --drop-clusters a,b] [--threads T]\n"
               "         [--width W --height H] [--view V] [--sheet Y.png] [--opacity-threshold O]\n"
               "         [--out SELECTED.ply] [--save-selection S.json]\n"
               "                                 cluster the Gaussians, apply a selection, preview and export it\n");
}

// Training and generation free and re-allocate buffers of a few MB every
// iteration; by default glibc returns them to the kernel (mmap / trim), and
// faulting the pages back in cost about 7% of a training iteration. The tool
// keeps freed memory instead (the runtime library leaves this to its host).
static void keep_freed_memory() {
#if defined(__GLIBC__)
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
#endif
}

int main(int argc, char** argv) {
  keep_freed_memory();
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0) {
    usage(argc < 2 ? stderr : stdout);
    return argc < 2 ? 1 : 0;
  }
  const std::string cmd = argv[1];
  if (cmd == "info") return exg::cli::cmd_info(argc - 2, argv + 2);
  if (cmd == "render") return exg::cli::cmd_render(argc - 2, argv + 2);
  if (cmd == "convert") return exg::cli::cmd_convert(argc - 2, argv + 2);
  if (cmd == "bake") return exg::cli::cmd_bake(argc - 2, argv + 2);
  if (cmd == "eval") return exg::cli::cmd_eval(argc - 2, argv + 2);
  if (cmd == "generate") return exg::cli::cmd_generate(argc - 2, argv + 2);
  if (cmd == "tiles") return exg::cli::cmd_tiles(argc - 2, argv + 2);
  if (cmd == "select") return exg::cli::cmd_select(argc - 2, argv + 2);
  std::fprintf(stderr, "excellgen: error: unknown command '%s'\n", cmd.c_str());
  usage(stderr);
  return 1;
}
