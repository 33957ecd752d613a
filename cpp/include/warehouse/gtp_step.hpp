// GTP (TA-RWARE) step kernel: the per-step agent logic of warehouse/envs/gtp/dynamics.py
// in C++, phase for phase, so that both give identical trajectories. The Python
// module is the readable specification; see its docstring for the rules.
//
// Randomness stays in Python (one numpy Generator per env): the kernel reports
// which AGVs deliver, Python draws the replacement requests and hands them back.
#pragma once

#include <cstdint>
#include <unordered_map>
#include <vector>

namespace warehouse {

struct GtpConfig {
    std::int32_t rows = 0, cols = 0;
    std::vector<std::uint8_t> passable[3];  // per planner mode (free AGV, loaded AGV, picker), rows*cols
    std::vector<std::uint8_t> highway;      // rows*cols
    std::vector<std::int32_t> loc_cell;     // flat cell of each location (delivery first)
    std::int32_t n_delivery = 0;
    std::int32_t n_agvs = 0, n_pickers = 0;
    std::int32_t stuck_threshold = 5, stuck_release = 15, fixing_steps = 4;
    bool turn_penalty = true, first_reached = true;
    bool delivery_lag = true;               // deliver from the start-of-step cells (TA-RWARE)
    // Observation source vector layout (see observations.py): where to write what.
    std::vector<std::int64_t> status_idx;   // [n_agvs * 3]
    std::vector<std::int64_t> pos_idx;      // [n * 2]
    std::vector<std::int64_t> target_idx;   // [n * 2]
    std::vector<std::int64_t> rack_order;   // [n_items]: item at each rack slot
    std::int64_t rack_offset = 0;           // first rack slot in the source vector
    std::int64_t source_size = 0;
    // Observation vectors as gathers from the source vector: [n_agvs * obs_dim_agv], [n_pickers * obs_dim_picker].
    std::vector<std::int64_t> gather_agv, gather_picker;
    std::int64_t obs_dim_agv = 0, obs_dim_picker = 0;
};

// Where write_outputs puts one env's step results. Per-kind arrays are row-major
// ([n_agvs * obs_dim_agv], [n_agvs * A], ...); a null pointer skips that output.
// `busy` is [n] (AGVs first); `idle_agv` / `idle_picker` are its complements per kind.
struct GtpOutputs {
    float* source = nullptr;
    float* obs_agv = nullptr;
    float* obs_picker = nullptr;
    std::int8_t* mask_agv = nullptr;      // required: the kernel keeps a copy for enforce_mask
    std::int8_t* mask_picker = nullptr;   // required
    float* reward_agv = nullptr;
    float* reward_picker = nullptr;
    std::uint8_t* busy = nullptr;
    std::uint8_t* idle_agv = nullptr;
    std::uint8_t* idle_picker = nullptr;
    std::uint8_t* empty = nullptr;        // required: [n_items]
};

struct GtpCounters {
    std::int32_t clashes = 0, stucks = 0, agv_dist = 0, picker_dist = 0;
    std::int32_t agv_moves = 0, picker_moves = 0, loads = 0, unloads = 0;
    std::int32_t agv_idle = 0, picker_idle = 0, invalid = 0, deliverers = 0;
};

class GtpKernel {
public:
    explicit GtpKernel(GtpConfig cfg);

    // Agents idle at cells with headings; shelf s on item location s; requests = shelf ids.
    void reset(const std::vector<std::int32_t>& cells, const std::vector<std::int32_t>& headings,
               const std::vector<std::int32_t>& requests);
    // Phases 1-4 (assign, moves, stuck, execute). actions: [n], 0 = no-op. Out-of-range
    // actions throw (naming the agent); with enforce_mask, an idle agent's action that the
    // last written mask forbids becomes a no-op (counted in `invalid`).
    GtpCounters step(const std::int64_t* actions, bool enforce_mask = false);
    // AGVs on a delivery cell carrying a requested shelf, in delivery-location order.
    std::vector<std::int32_t> deliverers() const;
    // Shelves neither requested nor carried, ascending.
    std::vector<std::int32_t> free_shelves() const;
    // AGV `agv` delivers its shelf; `new_shelf` takes its place in the request queue.
    void deliver(std::int32_t agv, std::int32_t new_shelf);
    void end_step();
    // Observation source vector, observations [n_agvs * obs_dim_agv] / [n_pickers * obs_dim_picker],
    // masks [n * A] (AGVs first), rewards [n], busy flags [n], empty-rack flags [n_items].
    void write_outputs(float* source, float* obs_agv, float* obs_picker, std::int8_t* mask, float* reward,
                       std::uint8_t* busy, std::uint8_t* empty);
    // The same with every output placed separately (GtpBatch writes straight into stacked arrays).
    void write_outputs(const GtpOutputs& out);
    // Test hook: agents idle at cells/headings, the given requests, shelves lifted onto AGVs.
    void set_state(const std::vector<std::int32_t>& cells, const std::vector<std::int32_t>& headings,
                   const std::vector<std::int32_t>& requests, const std::vector<std::int32_t>& carry_agv,
                   const std::vector<std::int32_t>& carry_item);
    std::int32_t mode(std::int32_t i) const;
    // The per-agent state exists from the first reset(); a call that reads it before threw nothing and read
    // empty vectors (found by ASan through the Python bindings). GtpBatch asks before it moves any env.
    void require_state(const char* call) const;
    std::int32_t plan_length(std::int32_t mode, std::int32_t start, std::int32_t goal);

    const GtpConfig cfg;
    const std::int32_t n, n_items, n_actions, n_cells;
    // per-agent state (AGVs first)
    std::vector<std::int32_t> pos, head, busy, target, fixing, stuck_pos, stuck_count, carrying, delivered, req, kind;
    std::vector<std::vector<std::int32_t>> path;  // reversed: next cell last
    // shelves and requests
    std::vector<std::int32_t> shelf_loc;       // item location of each shelf, -1 when carried
    std::vector<std::int32_t> shelf_at_cell;   // shelf on each cell (not carried), -1
    std::vector<std::int32_t> requests;        // request queue (shelf ids)
    std::vector<std::uint8_t> requested;       // per shelf
    std::vector<double> reward;

private:
    const std::vector<std::int32_t>& plan(std::int32_t mode, std::int32_t start, std::int32_t goal);
    std::vector<std::int32_t> plan_on(std::int32_t mode, std::int32_t start, std::int32_t goal,
                                      const std::vector<std::uint8_t>& passable) const;
    std::vector<std::int32_t> plan_around(std::int32_t mode, std::int32_t start, std::int32_t goal) const;
    std::vector<std::int32_t> search(const std::vector<std::uint8_t>& passable, std::int32_t start,
                                     std::int32_t goal) const;
    std::int32_t micro(std::int32_t i, std::int32_t next) const;
    void rebuild_occupancy();
    bool has_state_ = false;
    void assign(const std::int64_t* actions, GtpCounters& c);
    void resolve_moves(GtpCounters& c);
    void clash_rules(const std::vector<std::int32_t>& want, std::vector<std::uint8_t>& committed, GtpCounters& c);
    void resolve_stuck(GtpCounters& c);
    void execute(GtpCounters& c);

    std::vector<std::int32_t> item_of_cell_, delivery_order_;
    std::vector<std::int8_t> last_mask_;  // [n * n_actions], empty until outputs are written
    std::vector<std::uint8_t> occupied_, req_loc_;  // write_outputs' scratch, kept to spare allocations
    std::vector<std::int8_t> pick_row_;
    std::vector<std::int32_t> agv_at_, picker_at_, rep_, pos_start_;
    std::unordered_map<std::uint64_t, std::vector<std::int32_t>> cache_;
};

}  // namespace warehouse
