// The generation options `generate` and `eval` share, bound once onto a
// GenerationConfig (defaults from generate/generation_defaults.h, the same the
// C API's zero fields mean): --steps, --mode-steps, --patch-iterations,
// --vote-iterations, --exact/--fast, --fast-rounds, --fast-cold-rounds,
// --fast-random, --strict-vote, --no-coarse-context, --source-balance, --budget-mb, and --seed where
// the command takes one seed.
#pragma once

#include <set>
#include <string>

#include "cli/args.h"
#include "generate/generation_config.h"

namespace exg::cli {

// Adds the option names the binder reads to a command's Args::parse sets.
void add_generation_options(std::set<std::string>& valued, std::set<std::string>& flags, bool with_seed);

// Reads the options into `config` (starting from GenerationConfig{}); an error
// names the option and its range.
Status bind_generation_args(const Args& args, bool with_seed, GenerationConfig& config);

}  // namespace exg::cli
