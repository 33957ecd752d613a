// The rollout planner's try in C++: copy a PTG episode's state, step one joint action, then play CN.
//
// warehouse/heuristics/rollout.py spends its time in tries: a copy of the env steps a candidate joint
// action, then Coordinated Nearest (CN) plays it for a horizon. In Python a 300 s try on PTG Medium
// takes about 25 ms, nearly all of it small numpy calls (benchmarks/results/ptg_rollout_try.txt).
// This is the same try on plain arrays: the event simulation of warehouse/envs/ptg/events.py and the
// step of env.py (the parts that decide what happens next; metrics, observations and rewards are
// left out) and CN's choices of warehouse/heuristics/coordinated_nearest.py. The arithmetic is the
// Python code's, operation for operation, so a try ends with the same lines and the same clock,
// bit for bit (tests/test_ptg_rollout_native.py compares them on thousands of tries).
//
// Random pick times and replenishment are played from the env's own generator (numpy's, copied at the
// snapshot), so those episodes match too: without replenishment the pick times' factors are drawn at the
// snapshot (`pick_factors`); with it the draws interleave, so each try asks a PtgDraws for them in turn.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

namespace warehouse {

// What does not change within an episode: the layout's distances, the workers' speeds and times, CN's weight.
struct PtgModel {
    int V = 0;                    // AGVs
    int P = 0;                    // pickers
    int L = 0;                    // locations, delivery points first
    int n_delivery = 0;
    std::vector<double> from;     // [L * L] metres between locations
    double agv_speed = 1.0;       // m/s
    double picker_speed = 1.0;    // m/s
    double pick_s = 0.0;          // seconds per line
    double pick_unit_s = 0.0;     // seconds per unit after the first
    double depot_s = 0.0;         // seconds at a delivery point
    double max_time_s = 0.0;      // the episode's time limit
    double idle_tick_s = 0.0;     // time that passes when everyone waits and nothing is pending
    std::int64_t max_steps = -1;  // the env's step limit; -1: none
    double cn_weight = 2.0;       // CN: metres of picker walk per metre of AGV travel
    // How a pick's base time meets its draw (events.py's pick_duration): 0 no noise; 1 normal,
    // max(0, base * factor); 2 lognormal or uniform, base * factor.
    int pick_noise = 0;
    double replenish_p = 0.0;     // chance that a finished pick closes its location for replenishment
    double replenish_s = 0.0;     // seconds it stays closed (a pick there waits for it)

    void check() const;           // throws std::invalid_argument naming the bad field
};

struct PtgEvent {
    double t;
    std::int64_t seq;
    int kind;
    int agent;
};

// The state of one episode mid-way, as warehouse/envs/ptg/events.py keeps it (the fields a try reads).
struct PtgState {
    double t = 0.0;
    std::int64_t seq = 0;
    std::int64_t steps = 0;
    std::vector<PtgEvent> heap;            // a binary min-heap on (t, seq), as heapq keeps it
    // orders: order k's lines are locs[offsets[k] .. offsets[k + 1]), with their units
    std::vector<std::int64_t> order_offsets;
    std::vector<int> order_locs;
    std::vector<int> order_units;
    std::vector<double> release_t;         // [orders] seconds at which each order is available
    int next_order = 0;
    int orders_done = 0;
    std::int64_t lines_done = 0;
    std::vector<int> cur, tgt;             // [V + P] location, target (-1: none); AGVs first
    std::vector<int> agv_state, agv_order, agv_remaining;   // [V]
    std::vector<std::uint8_t> agv_need;    // [V * L] lines left by location
    std::vector<int> agv_units;            // [V * L]
    std::vector<double> agv_arrive_t;      // [V]
    std::vector<int> pk_state, pk_serving; // [P]
    std::vector<int> loc_agv_count, loc_picker;   // [L]
    // [L] AGVs at each item location, head first. Vectors, not deques: a try copies the state, and an empty
    // deque allocates its first block, so L deques made L allocations per try; queues hold a few AGVs.
    std::vector<std::vector<int>> queues;
    std::vector<double> loc_blocked_until; // [L] seconds at which each location's replenishment ends
    std::vector<std::uint8_t> agv_mask;    // [V * (L + 1)]
    std::vector<std::uint8_t> pk_row;      // [L + 1] the locations a free picker may choose
    int n_pk_opts = 0;
    bool done = false;
    // pick_duration's factors, in the order the env's generator would draw them from this state on: one
    // per pick of a line with a base time > 0. Shared, not copied, by the tries of one snapshot.
    std::shared_ptr<const std::vector<double>> pick_factors;
    std::size_t next_factor = 0;

    void check(const PtgModel& model) const;   // throws std::invalid_argument naming the bad field
    int n_orders() const { return static_cast<int>(order_offsets.size()) - 1; }
};

// A try's random draws, one at a time, in the order the env's generator would give them (with replenishment).
struct PtgDraws {
    virtual ~PtgDraws() = default;
    virtual double pick_factor() = 0;   // events.py's pick_factor for the next noisy pick
    virtual double uniform() = 0;       // the generator's random() for the next replenishment draw
};

struct PtgTryResult {
    std::int64_t lines_done;
    double t;
    std::int64_t steps;   // env steps the try took, the first (the given action) included
};

// Copy `start`, replace the orders from next_order on with `future` (when given: offsets of its orders,
// their locations and units), step the joint action (agv_action [V], picker_action [P], 0 = no-op), then
// play CN until the episode ends or `horizon_s` simulated seconds have passed (horizon_s < 0: no horizon).
// `draws`: where the try's random draws come from; needed with replenishment, else the snapshot's
// pick_factors serve.
PtgTryResult ptg_rollout_try(const PtgModel& model, const PtgState& start, const std::vector<std::int64_t>& agv_action,
                             const std::vector<std::int64_t>& picker_action, const std::vector<std::int64_t>* future_offsets,
                             const std::vector<int>* future_locs, const std::vector<int>* future_units,
                             double horizon_s, PtgDraws* draws = nullptr);

// One decision's draws of the future orders, as ptg_rollout_try takes them; `real` plays the episode's own.
struct PtgFuture {
    bool real = true;
    std::vector<std::int64_t> offsets;
    std::vector<int> locs, units;
};

// ptg_rollout_try of one joint action against each future, the tries shared among up to `threads` threads
// (0: all hardware threads; one when the work is too small to split). Each try is independent and reads
// only `model` and `start`, so the results are the same for any thread count. Only for tries whose draws
// come from the snapshot (no replenishment).
std::vector<PtgTryResult> ptg_rollout_tries(const PtgModel& model, const PtgState& start,
                                            const std::vector<std::int64_t>& agv_action,
                                            const std::vector<std::int64_t>& picker_action,
                                            const std::vector<PtgFuture>& futures, double horizon_s, int threads);

}  // namespace warehouse
