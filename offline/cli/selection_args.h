// The selection options `select` and `bake` share: either --selection FILE (a
// selection file, select/selection_spec.h) or the clustering flags --clusters,
// --seed, --smooth-radius, the iterations flag (named per command) and the
// steps --keep-clusters a,b / --drop-clusters a,b (applied in that order).
#pragma once

#include <string>

#include "cli/args.h"
#include "select/selection_spec.h"

namespace exg::cli {


Status selection_from_args(const Args& args, const std::string& iterations_option, SelectionSpec& out);

}  // namespace exg::cli
