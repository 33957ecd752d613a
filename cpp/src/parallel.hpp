// Internal: a tiny work-sharing loop over std::thread. Items are claimed one at
// a time from an atomic counter, so uneven items (searches that stop early)
// balance themselves.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace warehouse::detail {

// Splitting costs a thread start (tens of microseconds) and, on this machine
// kind, only pays off above roughly 5 ms of work (docs: PERFORMANCE.md).
constexpr double kMinParallelNs = 5e6;

inline int resolve_workers(int requested, std::int64_t items, double estimated_ns) {
    if (requested < 0) throw std::invalid_argument("threads must be >= 0 (0 = all hardware threads)");
    // Never more threads than the hardware has: more would only add switching.
    const int hardware = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
    const int hw = requested == 0 ? hardware : std::min(requested, hardware);
    if (estimated_ns < kMinParallelNs) return 1;
    return static_cast<int>(std::max<std::int64_t>(1, std::min<std::int64_t>(hw, items)));
}

// body(item, worker) for every item in [0, items); worker in [0, workers).
template <class Body>
void parallel_for(std::int64_t items, int workers, Body&& body) {
    if (workers <= 1 || items <= 1) {
        for (std::int64_t i = 0; i < items; ++i) body(i, 0);
        return;
    }
    std::atomic<std::int64_t> next{0};
    std::exception_ptr error;
    std::mutex error_mutex;
    auto run = [&](int worker) {
        try {
            for (std::int64_t i = next.fetch_add(1); i < items; i = next.fetch_add(1)) body(i, worker);
        } catch (...) {
            std::lock_guard<std::mutex> lock(error_mutex);
            if (!error) error = std::current_exception();
            next.store(items);
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    for (int w = 1; w < workers; ++w) pool.emplace_back(run, w);
    run(0);
    for (auto& t : pool) t.join();
    if (error) std::rethrow_exception(error);
}

}  // namespace warehouse::detail
