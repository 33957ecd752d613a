// Draws of order locations that repeat numpy's Generator.choice(replace=False) bit for bit.
//
// The rollout planner redraws the future orders at every decision (thousands of orders per
// decision); one numpy call per order made those draws a third of its time. These functions take
// numpy's own bit generator (its bitgen_t, from BitGenerator.capsule) and make the same calls on it
// that Generator.choice makes, so the numbers and the generator's state afterwards are numpy's.
// warehouse/envs/ptg/order_draws.py checks them against numpy at first use and falls back to numpy
// when they differ (a numpy release may change choice's algorithm).
#pragma once

#include <cstdint>
#include <vector>

namespace warehouse {

// Layout of numpy's bitgen_t (numpy/random/bitgen.h): a state and its four draw functions.
struct BitGen {
    void* state;
    std::uint64_t (*next_uint64)(void* state);
    std::uint32_t (*next_uint32)(void* state);
    double (*next_double)(void* state);
    std::uint64_t (*next_raw)(void* state);
};

// A uniform integer in [0, max], by Lemire's rejection on 32-bit draws, as numpy's
// random_bounded_uint64 does for a range below 2^32 - 1 (the only ranges used here).
std::uint32_t bounded_uint32(BitGen& bits, std::uint32_t max);

// Generator.choice(population, size, replace=False) with no probabilities (shuffle=True): Floyd's
// algorithm then a shuffle, or a partial shuffle of the whole population when it is over 10,000
// and the sample over a 50th of it. Writes `size` distinct indices, in choice's order.
void choose_uniform(BitGen& bits, std::int64_t population, std::int64_t size, std::int64_t* out);

// Generator.choice(len(p), size, replace=False, p=p): rounds of uniform draws against the cdf of
// the probabilities not yet taken, keeping each round's new indices in the order first drawn.
void choose_weighted(BitGen& bits, const double* p, std::int64_t population, std::int64_t size,
                     std::int64_t* out);

// One draw of orders as OrderSampler.sample_given makes it when units need no draw: for each
// order in turn, `counts[i]` distinct items (uniform when `weights` is null), sorted, plus `offset`.
struct OrderLocations {
    std::vector<std::int64_t> offsets;   // order i holds locations[offsets[i], offsets[i+1])
    std::vector<std::int32_t> locations;
};
OrderLocations draw_order_locations(BitGen& bits, const std::int64_t* counts, std::int64_t n_orders,
                                    const double* weights, std::int64_t n_items, std::int32_t offset);

}  // namespace warehouse
