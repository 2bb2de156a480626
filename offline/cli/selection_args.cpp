#include "cli/selection_args.h"

namespace exg::cli {

Status selection_from_args(const Args& args, const std::string& iterations_option, SelectionSpec& out) {
  if (args.has("selection")) {
    for (const std::string& name : {std::string("clusters"), std::string("seed"), std::string("smooth-radius"),
                                   std::string("keep-clusters"), std::string("drop-clusters"), iterations_option})
      if (args.has(name))
        return Status(StatusCode::invalid_argument,
                      "--selection sets the clustering and the steps; remove --" + name + " (or edit the file)");
    return read_selection_file(args.get("selection"), out);
  }
  SelectionSpec s;
  long clusters, iterations, seed, radius;
  EXG_RETURN_IF_ERROR(args.get_int("clusters", 1, 64, 10, clusters));
  EXG_RETURN_IF_ERROR(args.get_int(iterations_option, 0, 1000, 10, iterations));
  EXG_RETURN_IF_ERROR(args.get_int("seed", 0, 2147483647L, 1, seed));
  EXG_RETURN_IF_ERROR(args.get_int("smooth-radius", 0, 8, 2, radius));
  s.clustering.clusters = static_cast<uint32_t>(clusters);
  s.clustering.iterations = static_cast<uint32_t>(iterations);
  s.clustering.seed = static_cast<uint64_t>(seed);
  s.features.smooth_radius = static_cast<uint32_t>(radius);
  SelectionStep keep, drop;
  EXG_RETURN_IF_ERROR(args.get_uint_list("keep-clusters", s.clustering.clusters, keep.clusters));
  EXG_RETURN_IF_ERROR(args.get_uint_list("drop-clusters", s.clustering.clusters, drop.clusters));
  drop.op = SelectionOp::drop;
  if (args.has("keep-clusters")) s.steps.push_back(keep);
  if (args.has("drop-clusters")) s.steps.push_back(drop);
  out = std::move(s);
  return Status::ok_status();
}

}  // namespace exg::cli
