// Many GTP envs stepped by one call: the trainer's env pool steps its K envs in
// lockstep, and one call per phase (instead of one Python round trip per env)
// writes every env's results straight into the pool's stacked arrays.
//
// Randomness stays in Python, as for one kernel: step() reports which envs have
// deliverers, Python draws their replacement requests, then finish() ends the step.
#pragma once

#include <cstdint>
#include <vector>

#include "warehouse/gtp_step.hpp"

namespace warehouse {

// Stacked outputs: env e's rows start at e * (rows per env) of each array; manager_obs may be null.
struct GtpBatchArrays {
    float* obs_agv = nullptr;         // [K, n_agvs, obs_dim_agv]
    float* obs_picker = nullptr;      // [K, n_pickers, obs_dim_picker]
    std::int8_t* mask_agv = nullptr;  // [K, n_agvs, A]
    std::int8_t* mask_picker = nullptr;
    float* reward_agv = nullptr;      // [K, n_agvs]
    float* reward_picker = nullptr;
    std::uint8_t* idle_agv = nullptr;  // [K, n_agvs]: 1 = the agent decides this step
    std::uint8_t* idle_picker = nullptr;
    float* manager_obs = nullptr;     // [K, manager_idx.size()]
};

constexpr int kGtpCounterCount = 12;  // GtpCounters' fields, in declaration order

class GtpBatch {
public:
    // kernels[e], with its own source vector (cfg.source_size floats) and empty-rack flags
    // (n_items bytes), which stay the env's state between steps. All kernels share one shape.
    GtpBatch(std::vector<GtpKernel*> kernels, std::vector<float*> sources, std::vector<std::uint8_t*> empties,
             std::vector<std::int64_t> manager_idx);

    // Phases 1-4 of every env with active[e] != 0. actions: [K, n_agvs] and [K, n_pickers].
    // Every active env's actions are range-checked before any env moves. counters: [K, 12]
    // (GtpCounters order) for the active envs. Returns the active envs that have deliverers.
    std::vector<std::int32_t> step(const std::uint8_t* active, const std::int64_t* agv_actions,
                                   const std::int64_t* picker_actions, bool enforce_mask, std::int64_t* counters);
    // end_step and the outputs of every active env.
    void finish(const std::uint8_t* active, const GtpBatchArrays& out);

    std::int64_t size() const { return static_cast<std::int64_t>(kernels_.size()); }
    std::int64_t manager_dim() const { return static_cast<std::int64_t>(manager_idx_.size()); }
    const GtpKernel& kernel(std::int64_t e) const { return *kernels_.at(static_cast<std::size_t>(e)); }

private:
    std::vector<GtpKernel*> kernels_;
    std::vector<float*> sources_;
    std::vector<std::uint8_t*> empties_;
    std::vector<std::int64_t> manager_idx_;
    std::int32_t n_agvs_ = 0, n_pickers_ = 0, n_actions_ = 0;
    std::int64_t obs_dim_agv_ = 0, obs_dim_picker_ = 0;
    std::vector<std::int64_t> actions_;  // one env's actions, AGVs first
};

}  // namespace warehouse
