// One decision's tries of a joint action, one per draw of the future orders, on several threads.
#include "parallel.hpp"
#include "warehouse/ptg_rollout.hpp"

namespace warehouse {

namespace {
// A rough cost of one try (a 300 s try on PTG Medium takes about 0.8 ms), so that a handful of short tries
// stays on one thread (parallel.hpp: splitting pays off above about 5 ms of work).
constexpr double kTryNsGuess = 5e5;
}  // namespace

std::vector<PtgTryResult> ptg_rollout_tries(const PtgModel& model, const PtgState& start,
                                            const std::vector<std::int64_t>& agv_action,
                                            const std::vector<std::int64_t>& picker_action,
                                            const std::vector<PtgFuture>& futures, double horizon_s, int threads) {
    const auto n = static_cast<std::int64_t>(futures.size());
    std::vector<PtgTryResult> out(futures.size());
    const int workers = detail::resolve_workers(threads, n, static_cast<double>(n) * kTryNsGuess);
    detail::parallel_for(n, workers, [&](std::int64_t i, int) {
        const PtgFuture& f = futures[static_cast<std::size_t>(i)];
        out[static_cast<std::size_t>(i)] =
            ptg_rollout_try(model, start, agv_action, picker_action, f.real ? nullptr : &f.offsets,
                            f.real ? nullptr : &f.locs, f.real ? nullptr : &f.units, horizon_s, nullptr);
    });
    return out;
}

}  // namespace warehouse
