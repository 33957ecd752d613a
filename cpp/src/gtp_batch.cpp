#include "warehouse/gtp_batch.hpp"

#include <stdexcept>
#include <string>

namespace warehouse {

GtpBatch::GtpBatch(std::vector<GtpKernel*> kernels, std::vector<float*> sources, std::vector<std::uint8_t*> empties,
                   std::vector<std::int64_t> manager_idx)
    : kernels_(std::move(kernels)), sources_(std::move(sources)), empties_(std::move(empties)),
      manager_idx_(std::move(manager_idx)) {
    if (kernels_.empty()) throw std::invalid_argument("GtpBatch: needs at least one kernel");
    if (sources_.size() != kernels_.size() || empties_.size() != kernels_.size())
        throw std::invalid_argument("GtpBatch: one source vector and one empty-rack buffer per kernel");
    const GtpKernel& k0 = *kernels_[0];
    n_agvs_ = k0.cfg.n_agvs;
    n_pickers_ = k0.cfg.n_pickers;
    n_actions_ = k0.n_actions;
    obs_dim_agv_ = k0.cfg.obs_dim_agv;
    obs_dim_picker_ = k0.cfg.obs_dim_picker;
    for (std::size_t e = 0; e < kernels_.size(); ++e) {
        const GtpKernel* k = kernels_[e];
        if (!k || !sources_[e] || !empties_[e]) throw std::invalid_argument("GtpBatch: null kernel or buffer");
        if (k->cfg.n_agvs != n_agvs_ || k->cfg.n_pickers != n_pickers_ || k->n_actions != n_actions_ ||
            k->cfg.obs_dim_agv != obs_dim_agv_ || k->cfg.obs_dim_picker != obs_dim_picker_ ||
            k->cfg.source_size != k0.cfg.source_size)
            throw std::invalid_argument("GtpBatch: kernel " + std::to_string(e) + " has another shape than kernel 0");
    }
    for (std::int64_t i : manager_idx_)
        if (i < 0 || i >= k0.cfg.source_size) throw std::invalid_argument("GtpBatch: manager index out of range");
    actions_.resize(static_cast<std::size_t>(n_agvs_ + n_pickers_));
}

std::vector<std::int32_t> GtpBatch::step(const std::uint8_t* active, const std::int64_t* agv_actions,
                                         const std::int64_t* picker_actions, bool enforce_mask,
                                         std::int64_t* counters) {
    const std::int64_t K = size();
    for (std::int64_t e = 0; e < K; ++e) {  // check everything first: a bad action moves no env
        if (!active[e]) continue;
        kernels_[e]->require_state("step");   // an env never reset, before any other env moves
        for (std::int32_t i = 0; i < n_agvs_ + n_pickers_; ++i) {
            const bool agv = i < n_agvs_;
            const std::int64_t a = agv ? agv_actions[e * n_agvs_ + i] : picker_actions[e * n_pickers_ + i - n_agvs_];
            if (a < 0 || a >= n_actions_)
                throw std::invalid_argument("env " + std::to_string(e) + ", " + (agv ? "agv_" : "picker_") +
                                            std::to_string(agv ? i : i - n_agvs_) + ": action " + std::to_string(a) +
                                            " out of range; valid actions are 0.." + std::to_string(n_actions_ - 1));
        }
    }
    std::vector<std::int32_t> delivering;
    for (std::int64_t e = 0; e < K; ++e) {
        if (!active[e]) continue;
        std::copy(agv_actions + e * n_agvs_, agv_actions + (e + 1) * n_agvs_, actions_.begin());
        std::copy(picker_actions + e * n_pickers_, picker_actions + (e + 1) * n_pickers_, actions_.begin() + n_agvs_);
        const GtpCounters c = kernels_[e]->step(actions_.data(), enforce_mask);
        const std::int32_t values[kGtpCounterCount] = {c.clashes, c.stucks, c.agv_dist, c.picker_dist,
                                                       c.agv_moves, c.picker_moves, c.loads, c.unloads,
                                                       c.agv_idle, c.picker_idle, c.invalid, c.deliverers};
        std::copy(values, values + kGtpCounterCount, counters + e * kGtpCounterCount);
        if (c.deliverers) delivering.push_back(static_cast<std::int32_t>(e));
    }
    return delivering;
}

void GtpBatch::finish(const std::uint8_t* active, const GtpBatchArrays& out) {
    if (!out.mask_agv || !out.mask_picker) throw std::invalid_argument("GtpBatch.finish: the masks are required");
    const std::int64_t K = size(), A = n_actions_, m = static_cast<std::int64_t>(manager_idx_.size());
    for (std::int64_t e = 0; e < K; ++e) {
        if (!active[e]) continue;
        GtpKernel& k = *kernels_[e];
        k.end_step();
        GtpOutputs o;
        o.source = sources_[e];
        o.empty = empties_[e];
        o.obs_agv = out.obs_agv ? out.obs_agv + e * n_agvs_ * obs_dim_agv_ : nullptr;
        o.obs_picker = out.obs_picker ? out.obs_picker + e * n_pickers_ * obs_dim_picker_ : nullptr;
        o.mask_agv = out.mask_agv + e * n_agvs_ * A;
        o.mask_picker = out.mask_picker + e * n_pickers_ * A;
        o.reward_agv = out.reward_agv ? out.reward_agv + e * n_agvs_ : nullptr;
        o.reward_picker = out.reward_picker ? out.reward_picker + e * n_pickers_ : nullptr;
        o.idle_agv = out.idle_agv ? out.idle_agv + e * n_agvs_ : nullptr;
        o.idle_picker = out.idle_picker ? out.idle_picker + e * n_pickers_ : nullptr;
        k.write_outputs(o);
        if (out.manager_obs)
            for (std::int64_t j = 0; j < m; ++j) out.manager_obs[e * m + j] = o.source[manager_idx_[j]];
    }
}

}  // namespace warehouse
