#include "cli/generation_args.h"

#include <algorithm>

namespace exg::cli {

void add_generation_options(std::set<std::string>& valued, std::set<std::string>& flags, bool with_seed) {
  valued.insert({"steps", "mode-steps", "patch-iterations", "vote-iterations", "fast-rounds", "fast-cold-rounds",
                 "fast-random", "source-balance", "budget-mb"});
  if (with_seed) valued.insert("seed");
  flags.insert({"exact", "fast", "strict-vote", "no-coarse-context"});
}

Status bind_generation_args(const Args& args, bool with_seed, GenerationConfig& c) {
  namespace d = defaults;
  c = GenerationConfig();
  if (args.has("exact") && args.has("fast")) return Status(StatusCode::invalid_argument, "--exact and --fast exclude each other");
  const long max = d::kMaxSteps;
  long seed = static_cast<long>(d::kSeed), steps, mode_steps, iterations, votes, rounds, cold, random, budget_mb;
  for (const Status& s :
       {with_seed ? args.get_int("seed", 1, 0x7FFFFFFF, static_cast<long>(d::kSeed), seed) : Status(),
        args.get_int("steps", 0, max, d::kGcaSteps, steps), args.get_int("mode-steps", 0, max, d::kGcaModeSteps, mode_steps),
        args.get_int("patch-iterations", 1, max, d::kPatchIterations, iterations),
        args.get_int("vote-iterations", 0, max, d::kVoteIterations, votes),
        args.get_int("fast-rounds", 1, max, d::kFastRounds, rounds),
        args.get_int("fast-cold-rounds", 1, max, d::kFastColdRounds, cold),
        args.get_int("fast-random", 0, max, d::kFastRandom, random), args.get_int("budget-mb", 0, 1 << 20, 0, budget_mb)})
    EXG_RETURN_IF_ERROR(s);
  // As the C API: without --vote-iterations, the default capped by the iterations.
  if (!args.has("vote-iterations")) votes = std::min(votes, iterations);
  if (votes > iterations)
    return Status(StatusCode::invalid_argument, "--vote-iterations must not exceed --patch-iterations (" +
                                                    std::to_string(iterations) + ")");
  c.seed = static_cast<uint64_t>(seed);
  c.gca_steps = static_cast<uint32_t>(steps);
  c.gca_mode_steps = static_cast<uint32_t>(mode_steps);
  c.patch_iterations = static_cast<uint32_t>(iterations);
  c.vote_iterations = static_cast<uint32_t>(votes);
  c.fast_rounds = static_cast<uint32_t>(rounds);
  c.fast_cold_rounds = static_cast<uint32_t>(cold);
  c.fast_random = static_cast<uint32_t>(random);
  c.search = args.has("fast") ? patch::SearchMode::fast : patch::SearchMode::exact;
  c.keep_coverage = !args.has("strict-vote");
  c.coarse_context = !args.has("no-coarse-context");
  c.memory_budget_bytes = static_cast<size_t>(budget_mb) << 20;
  std::vector<float> balance;
  EXG_RETURN_IF_ERROR(args.get_floats("source-balance", 1, balance));
  if (!balance.empty()) {
    if (!(balance[0] >= 0 && balance[0] <= 1000))
      return Status(StatusCode::invalid_argument, "--source-balance must be in [0, 1000] (0: plain nearest neighbour)");
    c.source_balance = balance[0];
  }
  return Status();
}

}  // namespace exg::cli
