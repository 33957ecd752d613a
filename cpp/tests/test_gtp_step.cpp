// GTP step kernel without Python: a turn costs a step, moves follow the path, a load
// needs a picker, bad input throws. (Full equivalence with the Python reference is
// tested from pytest: tests/test_gtp_backends.py.)
#include <vector>

#include "check.hpp"
#include "warehouse/gtp_batch.hpp"
#include "warehouse/gtp_step.hpp"

using warehouse::GtpBatch;
using warehouse::GtpBatchArrays;
using warehouse::GtpConfig;
using warehouse::GtpKernel;

namespace {

// One row "g...x.": delivery cell 0, rack cell 4; n_agvs AGVs, n_pickers pickers.
GtpConfig corridor(int n_agvs, int n_pickers) {
    GtpConfig c;
    c.rows = 1;
    c.cols = 6;
    const std::vector<std::uint8_t> all(6, 1), highway = {1, 1, 1, 1, 0, 1}, picker = {0, 1, 1, 1, 0, 1};
    c.passable[0] = all;
    c.passable[1] = all;
    c.passable[2] = picker;
    c.highway = highway;
    c.loc_cell = {0, 4};
    c.n_delivery = 1;
    c.n_agvs = n_agvs;
    c.n_pickers = n_pickers;
    c.stuck_threshold = 5;
    c.stuck_release = 10;
    const int n = n_agvs + n_pickers;
    std::int64_t k = 0;
    for (int i = 0; i < n_agvs; ++i) {
        for (int j = 0; j < 3; ++j) c.status_idx.push_back(k + j);
        c.pos_idx.push_back(k + 3); c.pos_idx.push_back(k + 4);
        c.target_idx.push_back(k + 5); c.target_idx.push_back(k + 6);
        k += 7;
    }
    for (int i = n_agvs; i < n; ++i) {
        c.pos_idx.push_back(k); c.pos_idx.push_back(k + 1);
        c.target_idx.push_back(k + 2); c.target_idx.push_back(k + 3);
        k += 4;
    }
    c.rack_order = {0};
    c.rack_offset = k;
    c.source_size = k + 2;
    return c;
}

}  // namespace

int main() {
    {  // a turn costs a step, then one cell per step
        GtpKernel k(corridor(1, 0));
        k.reset({3}, {0 /* up */}, {0});
        const std::int64_t go[1] = {2};  // rack location 0 (cell 4)
        const std::int64_t idle[1] = {0};
        k.step(go, false); k.end_step();
        CHECK(k.pos[0] == 3 && k.head[0] == 1 /* right */);
        k.step(idle, false); k.end_step();
        CHECK(k.pos[0] == 4);
        for (int t = 0; t < 5; ++t) { k.step(idle, false); k.end_step(); }
        CHECK(k.carrying[0] == -1 && k.busy[0] == 1);  // no picker: keeps waiting to load
    }
    {  // a picker on the cell lets the AGV load; the picker earns the reward
        GtpKernel k(corridor(1, 1));
        k.reset({3, 5}, {1, 3}, {0});
        std::vector<std::int8_t> m(2 * 3);
        std::vector<float> src(k.cfg.source_size), rew(2), obs(1);
        std::vector<std::uint8_t> busy(2), empty(1);
        k.write_outputs(src.data(), obs.data(), obs.data(), m.data(), rew.data(), busy.data(), empty.data());
        CHECK(m[0] == 1 && m[1] == 0 && m[2] == 1);  // AGV: no-op, not the goal, the requested rack
        CHECK(m[3] == 1 && m[5] == 0);               // picker: no AGV targets the rack yet
        const std::int64_t a1[2] = {2, 0}, a2[2] = {0, 2}, none[2] = {0, 0};
        k.step(a1, true); k.end_step();              // AGV onto the rack cell
        k.write_outputs(src.data(), obs.data(), obs.data(), m.data(), rew.data(), busy.data(), empty.data());
        CHECK(m[5] == 1);
        k.step(a2, true); k.end_step();              // picker joins it (AGV toggles: no picker yet)
        CHECK(k.pos[1] == 4 && k.carrying[0] == -1);
        k.step(none, true); k.end_step();
        CHECK(k.carrying[0] == 0);
        CHECK(k.reward[1] > 0.09 && k.reward[0] < 0.0);
    }
    {  // bad input
        GtpKernel k(corridor(1, 0));
        k.reset({3}, {0}, {0});
        const std::int64_t bad[1] = {3};
        CHECK(check::rejects([&] { k.step(bad, false); }));
        CHECK(check::rejects([&] { k.reset({99}, {0}, {0}); }));
        CHECK(check::rejects([&] { k.reset({1}, {7}, {0}); }));
        GtpConfig c = corridor(1, 0);
        c.pos_idx.pop_back();
        CHECK(check::rejects([&] { GtpKernel broken(c); }));
    }
    {  // a batch steps only its active envs and writes each env's rows at its own offset
        GtpKernel k0(corridor(1, 1)), k1(corridor(1, 1));
        k0.reset({3, 5}, {1, 3}, {0});
        k1.reset({3, 5}, {1, 3}, {0});
        std::vector<float> s0(k0.cfg.source_size), s1(k1.cfg.source_size);
        std::vector<std::uint8_t> e0(1), e1(1);
        GtpBatch b({&k0, &k1}, {s0.data(), s1.data()}, {e0.data(), e1.data()}, {});
        std::vector<std::int8_t> mask_agv(2 * 3, -1), mask_picker(2 * 3, -1);
        std::vector<float> rew_agv(2, 9.0f), rew_picker(2, 9.0f);
        std::vector<std::uint8_t> idle_agv(2, 9), idle_picker(2, 9);
        GtpBatchArrays out;
        out.mask_agv = mask_agv.data(); out.mask_picker = mask_picker.data();
        out.reward_agv = rew_agv.data(); out.reward_picker = rew_picker.data();
        out.idle_agv = idle_agv.data(); out.idle_picker = idle_picker.data();
        const std::uint8_t only_second[2] = {0, 1};
        const std::int64_t agv[2] = {2, 2}, picker[2] = {0, 0};
        std::vector<std::int64_t> counters(2 * warehouse::kGtpCounterCount, -1);
        b.step(only_second, agv, picker, false, counters.data());
        b.finish(only_second, out);
        CHECK(k0.pos[0] == 3 && k1.pos[0] == 4);         // env 1 moved onto the rack cell, env 0 did not
        CHECK(mask_agv[0] == -1 && mask_agv[3] == 1);      // only env 1's rows were written
        CHECK(rew_agv[0] == 9.0f && rew_agv[1] < 0.0f && idle_agv[1] == 0 && idle_picker[1] == 1);
        CHECK(counters[0] == -1 && counters[warehouse::kGtpCounterCount + 8] == 0);  // env 1: its AGV not idle
        const std::int64_t bad[2] = {0, 7};
        const std::uint8_t both[2] = {1, 1};
        const std::int32_t pos_before = k0.pos[0];
        CHECK(check::rejects([&] { b.step(both, agv, bad, false, counters.data()); }));  // env 1's picker
        CHECK(k0.pos[0] == pos_before && k1.pos[0] == 4);  // no env moved
    }
    return check::report("test_gtp_step");
}
