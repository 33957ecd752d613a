// The native rollout try without Python: a one-line episode timed by hand, the horizon, replaced future
// orders, random pick times, replenishment, bad input. (Bit-for-bit equality with the Python tries is tested from pytest:
// tests/test_ptg_rollout_native.py.)
#include <memory>
#include <vector>

#include "check.hpp"
#include "warehouse/ptg_rollout.hpp"

using warehouse::PtgModel;
using warehouse::PtgState;
using warehouse::ptg_rollout_try;

namespace {

// A corridor of three locations: delivery 0, items 1 and 2, 10 m apart. One AGV at the delivery point
// holding an order for location 2, one picker standing at location 1.
PtgModel corridor_model() {
    PtgModel m;
    m.V = 1;
    m.P = 1;
    m.L = 3;
    m.n_delivery = 1;
    m.from = {0, 10, 20, 10, 0, 10, 20, 10, 0};
    m.agv_speed = 2.0;
    m.picker_speed = 1.0;
    m.pick_s = 8.0;
    m.depot_s = 30.0;
    m.max_time_s = 3600.0;
    m.idle_tick_s = 5.0;
    return m;
}

PtgState corridor_start() {
    PtgState s;
    s.order_offsets = {0, 1};
    s.order_locs = {2};
    s.order_units = {1};
    s.release_t = {0.0};
    s.next_order = 1;   // the AGV holds order 0
    s.cur = {0, 1};
    s.tgt = {-1, -1};
    s.agv_state = {0};
    s.agv_order = {0};
    s.agv_remaining = {1};
    s.agv_need = {0, 0, 1};
    s.agv_units = {0, 0, 1};
    s.agv_arrive_t = {0.0};
    s.pk_state = {0};
    s.pk_serving = {-1};
    s.loc_agv_count = {0, 0, 0};
    s.loc_picker = {-1, -1, -1};
    s.queues.resize(3);
    s.loc_blocked_until = {0.0, 0.0, 0.0};
    s.agv_mask = {1, 0, 0, 1};   // no-op, delivery, item 1, item 2
    s.pk_row = {0, 0, 0, 0};
    return s;
}

void test_one_line_by_hand() {
    const PtgModel m = corridor_model();
    const PtgState s = corridor_start();
    // The AGV leaves for location 2 (20 m at 2 m/s: there at 10 s). It opens a location for the idle picker, so the
    // step ends at once; CN sends the picker (10 m at 1 m/s: there at 10 s). The pick runs 10-18 s, the AGV drives
    // back (10 s) and hands over the order (30 s): the episode ends at 58 s after three steps.
    const auto r = ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0);
    CHECK(r.lines_done == 1);
    CHECK(r.t == 58.0);
    CHECK(r.steps == 3);
    // With a 5 s horizon the try stops after the step that passes it: the pick is done at 18 s.
    const auto h = ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, 5.0);
    CHECK(h.lines_done == 1);
    CHECK(h.t == 18.0);
    CHECK(h.steps == 2);
    // If the AGV waits instead, nothing is pending: the clock ticks 5 s (IDLE_TICK_S), then CN plays it as above.
    const auto w = ptg_rollout_try(m, s, {0}, {0}, nullptr, nullptr, nullptr, -1.0);
    CHECK(w.lines_done == 1);
    CHECK(w.t == 63.0);
    CHECK(w.steps == 4);
    // The start state is a value: trying again gives the same.
    const auto again = ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0);
    CHECK(again.t == r.t && again.lines_done == r.lines_done);
}

void test_future_orders_replace_the_untaken_ones() {
    const PtgModel m = corridor_model();
    PtgState s = corridor_start();
    s.release_t = {0.0, 0.0};
    // One future order for location 1: after delivering at 58 s the AGV takes it, drives 10 m (5 s) to the picker
    // that stands at location 2 after the first pick; the picker walks back 10 m (10 s): the pick runs 68-76 s,
    // then 5 s back and 30 s at the depot: 111 s, two lines.
    const std::vector<std::int64_t> offsets = {0, 1};
    const std::vector<int> locs = {1}, units = {1};
    const auto r = ptg_rollout_try(m, s, {3}, {0}, &offsets, &locs, &units, -1.0);
    CHECK(r.lines_done == 2);
    CHECK(r.t == 111.0);
    // An empty future: the copy ends with the orders already taken.
    const std::vector<std::int64_t> none = {0};
    const std::vector<int> empty;
    const auto e = ptg_rollout_try(m, s, {3}, {0}, &none, &empty, &empty, -1.0);
    CHECK(e.lines_done == 1 && e.t == 58.0);
}

void test_random_pick_times_come_from_the_snapshot() {
    PtgModel m = corridor_model();
    PtgState s = corridor_start();
    // The pick (8 s base) takes 1.5x as long: it runs 10-22 s, so the episode ends 4 s later than by hand above.
    m.pick_noise = 2;
    s.pick_factors = std::make_shared<const std::vector<double>>(std::vector<double>{1.5});
    CHECK(ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0).t == 62.0);
    // Normal noise clamps a negative pick time at 0 s (pick_duration's max(0, ...)): 8 s sooner than by hand.
    m.pick_noise = 1;
    s.pick_factors = std::make_shared<const std::vector<double>>(std::vector<double>{-0.25});
    CHECK(ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0).t == 50.0);
    // Every try of a snapshot starts from its first draw; a try that needs more draws than it holds fails.
    CHECK(ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0).t == 50.0);
    s.pick_factors = std::make_shared<const std::vector<double>>();
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0); }));
    s.pick_factors = nullptr;
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0); }));
    m.pick_noise = 3;
    CHECK(check::rejects([&] { m.check(); }));
}

// Draws as a test gives them: every pick at its base time, every replenishment draw the same.
struct FixedDraws : warehouse::PtgDraws {
    double u = 0.0;
    int asked = 0;
    double pick_factor() override { return 1.0; }
    double uniform() override {
        ++asked;
        return u;
    }
};

void test_replenishment_closes_the_location() {
    PtgModel m = corridor_model();
    m.replenish_p = 0.5;
    m.replenish_s = 100.0;
    PtgState s = corridor_start();
    s.release_t = {0.0, 0.0};
    // A second order for location 2 again: by hand as in the future-orders test, the AGV is back there at 68 s.
    const std::vector<std::int64_t> offsets = {0, 1};
    const std::vector<int> locs = {2}, units = {1};
    FixedDraws never;
    never.u = 0.9;   // >= replenish_p: no replenishment. The second pick runs 68-76 s, back at 86 s, done at 116 s.
    const auto open = ptg_rollout_try(m, s, {3}, {0}, &offsets, &locs, &units, -1.0, &never);
    CHECK(open.lines_done == 2 && open.t == 116.0);
    CHECK(never.asked == 2);   // one draw per finished pick
    FixedDraws always;
    always.u = 0.1;   // the first pick (done at 18 s) closes location 2 until 118 s: the second pick waits 50 s
    const auto closed = ptg_rollout_try(m, s, {3}, {0}, &offsets, &locs, &units, -1.0, &always);
    CHECK(closed.lines_done == 2 && closed.t == 166.0);
    // Without draws a replenished episode cannot be tried; a closed location in the snapshot delays its pick.
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {3}, {0}, nullptr, nullptr, nullptr, -1.0); }));
    PtgModel plain = corridor_model();
    PtgState later = corridor_start();
    later.loc_blocked_until = {0.0, 0.0, 30.0};   // closed until 30 s: the pick runs 30-38 s instead of 10-18 s
    CHECK(ptg_rollout_try(plain, later, {3}, {0}, nullptr, nullptr, nullptr, -1.0).t == 78.0);
}

void test_bad_input_is_refused() {
    const PtgModel m = corridor_model();
    const PtgState s = corridor_start();
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {3, 0}, {0}, nullptr, nullptr, nullptr, -1.0); }));   // 2 AGVs
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {2}, {0}, nullptr, nullptr, nullptr, -1.0); }));      // masked
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {9}, {0}, nullptr, nullptr, nullptr, -1.0); }));      // range
    const std::vector<std::int64_t> offsets = {0, 1};
    const std::vector<int> depot = {0}, units = {1};
    CHECK(check::rejects([&] { ptg_rollout_try(m, s, {3}, {0}, &offsets, &depot, &units, -1.0); }));   // a depot line
    PtgState short_state = s;
    short_state.agv_need.pop_back();
    CHECK(check::rejects([&] { short_state.check(m); }));
    PtgModel bad = m;
    bad.from.pop_back();
    CHECK(check::rejects([&] { bad.check(); }));
    PtgState over = s;
    over.done = true;
    CHECK(check::rejects([&] { ptg_rollout_try(m, over, {3}, {0}, nullptr, nullptr, nullptr, -1.0); }));
}

}  // namespace

int main() {
    test_one_line_by_hand();
    test_future_orders_replace_the_untaken_ones();
    test_random_pick_times_come_from_the_snapshot();
    test_replenishment_closes_the_location();
    test_bad_input_is_refused();
    return check::report("test_ptg_rollout");
}
