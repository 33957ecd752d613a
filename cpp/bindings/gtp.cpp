// Python face of the GTP step kernel (used by warehouse/envs/gtp/fast.py only).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "warehouse/gtp_batch.hpp"
#include "warehouse/gtp_step.hpp"

namespace py = pybind11;
using warehouse::GtpBatch;
using warehouse::GtpBatchArrays;
using warehouse::GtpConfig;
using warehouse::GtpCounters;
using warehouse::GtpKernel;

namespace {

template <class T>
std::vector<T> vec(const py::array_t<T, py::array::c_style | py::array::forcecast>& a) {
    return std::vector<T>(a.data(), a.data() + a.size());
}

template <class T>
T* out_buffer(const char* name, py::array& a, py::ssize_t size) {
    if (!a.dtype().is(py::dtype::of<T>()) || !(a.flags() & py::array::c_style) || !a.writeable() || a.size() != size)
        throw py::value_error(std::string("GtpKernel.write_outputs: ") + name + " must be a writable C-contiguous " +
                              py::str(py::dtype::of<T>()).cast<std::string>() + " array of " + std::to_string(size) +
                              " elements");
    return static_cast<T*>(a.mutable_data());
}

template <class T>
py::array_t<T> to_np(const std::vector<T>& v) {
    py::array_t<T> a(static_cast<py::ssize_t>(v.size()));
    std::copy(v.begin(), v.end(), a.mutable_data());
    return a;
}

// The data of a C-contiguous array of `size` elements of T (any one-byte bool/int8/uint8 array when T is one
// byte), or null for None where the argument is optional.
template <class T>
T* buffer_of(const char* where, const char* name, const py::object& obj, py::ssize_t size, bool writable,
             bool optional = false) {
    if (obj.is_none()) {
        if (optional) return nullptr;
        throw py::value_error(std::string(where) + ": " + name + " is required");
    }
    if (!py::isinstance<py::array>(obj))   // reinterpret_borrow took any object for an array and read its dtype
        throw py::value_error(std::string(where) + ": " + name + " must be a numpy array, got " +
                              py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
    py::array a = py::reinterpret_borrow<py::array>(obj);
    const char kind = a.dtype().kind();
    const bool one_byte = sizeof(T) == 1;
    const bool dtype_ok = one_byte ? a.itemsize() == 1 && (kind == 'b' || kind == 'i' || kind == 'u')
                                   : a.dtype().is(py::dtype::of<T>());
    if (!dtype_ok || !(a.flags() & py::array::c_style) || (writable && !a.writeable()) || a.size() != size)
        throw py::value_error(std::string(where) + ": " + name + " must be a " + (writable ? "writable " : "") +
                              "C-contiguous " +
                              (one_byte ? std::string("bool/int8/uint8") : py::str(py::dtype::of<T>()).cast<std::string>()) +
                              " array of " + std::to_string(size) + " elements");
    return static_cast<T*>(writable ? a.mutable_data() : const_cast<void*>(a.data()));
}

// GtpBatch with the Python objects whose memory it writes kept alive beside it.
struct PyGtpBatch {
    PyGtpBatch(const py::list& kernels, const py::list& sources, const py::list& empties, const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& manager_idx)
        // tuples of the items, not the lists: a caller clearing its list freed the buffers the batch writes
        : keep(py::make_tuple(py::tuple(kernels), py::tuple(sources), py::tuple(empties))),
          batch(make(kernels, sources, empties, manager_idx)) {}

    static GtpBatch make(const py::list& kernels, const py::list& sources, const py::list& empties,
                         const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>& manager_idx) {
        std::vector<GtpKernel*> ks;
        std::vector<float*> src;
        std::vector<std::uint8_t*> emp;
        if (sources.size() != kernels.size() || empties.size() != kernels.size())
            throw py::value_error("GtpBatch: one source vector and one empty-rack buffer per kernel");
        for (std::size_t e = 0; e < kernels.size(); ++e) {
            if (!py::isinstance<GtpKernel>(kernels[e]))   // None cast to a null kernel, read before any check
                throw py::value_error("GtpBatch: kernels[" + std::to_string(e) + "] is not a GtpKernel");
            GtpKernel* k = kernels[e].cast<GtpKernel*>();
            ks.push_back(k);
            src.push_back(buffer_of<float>("GtpBatch", "sources[e]", sources[e], k->cfg.source_size, true));
            emp.push_back(buffer_of<std::uint8_t>("GtpBatch", "empties[e]", empties[e], k->n_items, true));
        }
        return GtpBatch(std::move(ks), std::move(src), std::move(emp),
                        std::vector<std::int64_t>(manager_idx.data(), manager_idx.data() + manager_idx.size()));
    }

    py::tuple keep;  // first: destroyed after batch (members are destroyed in reverse order)
    GtpBatch batch;
};

py::tuple counters(const GtpCounters& c) {
    return py::make_tuple(c.clashes, c.stucks, c.agv_dist, c.picker_dist, c.agv_moves, c.picker_moves, c.loads,
                          c.unloads, c.agv_idle, c.picker_idle, c.invalid, c.deliverers);
}

}  // namespace

void bind_gtp(py::module_& m) {
    using I32 = py::array_t<std::int32_t, py::array::c_style | py::array::forcecast>;
    using I64 = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;
    using U8 = py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>;
    py::class_<GtpKernel>(m, "GtpKernel", "TA-RWARE step kernel (see warehouse/envs/gtp/dynamics.py)")
        .def(py::init([](std::int32_t rows, std::int32_t cols, const U8& free, const U8& loaded, const U8& picker,
                         const U8& highway, const I32& loc_cell, std::int32_t n_delivery, std::int32_t n_agvs,
                         std::int32_t n_pickers, std::int32_t stuck_threshold, std::int32_t stuck_release,
                         std::int32_t fixing_steps, bool turn_penalty, bool first_reached, bool delivery_lag,
                         const I64& status_idx,
                         const I64& pos_idx, const I64& target_idx, const I64& rack_order, std::int64_t rack_offset,
                         std::int64_t source_size, const I64& gather_agv, const I64& gather_picker,
                         std::int64_t obs_dim_agv, std::int64_t obs_dim_picker) {
                 GtpConfig c;
                 c.rows = rows; c.cols = cols;
                 c.passable[0] = vec(free); c.passable[1] = vec(loaded); c.passable[2] = vec(picker);
                 c.highway = vec(highway);
                 c.loc_cell = vec(loc_cell);
                 c.n_delivery = n_delivery; c.n_agvs = n_agvs; c.n_pickers = n_pickers;
                 c.stuck_threshold = stuck_threshold; c.stuck_release = stuck_release; c.fixing_steps = fixing_steps;
                 c.turn_penalty = turn_penalty; c.first_reached = first_reached; c.delivery_lag = delivery_lag;
                 c.status_idx = vec(status_idx); c.pos_idx = vec(pos_idx); c.target_idx = vec(target_idx);
                 c.rack_order = vec(rack_order); c.rack_offset = rack_offset; c.source_size = source_size;
                 c.gather_agv = vec(gather_agv); c.gather_picker = vec(gather_picker);
                 c.obs_dim_agv = obs_dim_agv; c.obs_dim_picker = obs_dim_picker;
                 return new GtpKernel(std::move(c));
             }),
             py::arg("rows"), py::arg("cols"), py::arg("free"), py::arg("loaded"), py::arg("picker"),
             py::arg("highway"), py::arg("loc_cell"), py::arg("n_delivery"), py::arg("n_agvs"), py::arg("n_pickers"),
             py::arg("stuck_threshold"), py::arg("stuck_release"), py::arg("fixing_steps"), py::arg("turn_penalty"),
             py::arg("first_reached"), py::arg("delivery_lag"), py::arg("status_idx"), py::arg("pos_idx"), py::arg("target_idx"),
             py::arg("rack_order"), py::arg("rack_offset"), py::arg("source_size"), py::arg("gather_agv"),
             py::arg("gather_picker"), py::arg("obs_dim_agv"), py::arg("obs_dim_picker"))
        .def("reset", [](GtpKernel& k, const I32& cells, const I32& heads, const I32& reqs) {
            k.reset(vec(cells), vec(heads), vec(reqs));
        })
        .def("set_state", [](GtpKernel& k, const I32& cells, const I32& heads, const I32& reqs, const I32& agvs,
                             const I32& items) { k.set_state(vec(cells), vec(heads), vec(reqs), vec(agvs), vec(items)); })
        .def("step", [](GtpKernel& k, const I64& agv, const I64& picker, bool enforce_mask) {
            if (agv.size() != k.cfg.n_agvs || picker.size() != k.cfg.n_pickers)
                throw py::value_error("GtpKernel.step: need one action per agent of each kind");
            std::vector<std::int64_t> a(agv.data(), agv.data() + agv.size());
            a.insert(a.end(), picker.data(), picker.data() + picker.size());
            return counters(k.step(a.data(), enforce_mask));
        }, py::arg("agv"), py::arg("picker"), py::arg("enforce_mask") = false)
        .def("deliverers", &GtpKernel::deliverers)
        .def("free_shelves", [](const GtpKernel& k) { return to_np(k.free_shelves()); })
        .def("deliver", &GtpKernel::deliver)
        .def("end_step", &GtpKernel::end_step)
        .def("plan_length", &GtpKernel::plan_length)
        .def("mode", &GtpKernel::mode)
        .def("write_outputs", [](GtpKernel& k, py::array source, py::array obs_agv, py::array obs_picker,
                                 py::array mask, py::array reward, py::array busy, py::array empty) {
            k.write_outputs(out_buffer<float>("source", source, k.cfg.source_size),
                            out_buffer<float>("obs_agv", obs_agv, k.cfg.n_agvs * k.cfg.obs_dim_agv),
                            out_buffer<float>("obs_picker", obs_picker, k.cfg.n_pickers * k.cfg.obs_dim_picker),
                            out_buffer<std::int8_t>("mask", mask, static_cast<py::ssize_t>(k.n) * k.n_actions),
                            out_buffer<float>("reward", reward, k.n), out_buffer<std::uint8_t>("busy", busy, k.n),
                            out_buffer<std::uint8_t>("empty", empty, k.n_items));
        })
        .def_property_readonly("pos", [](const GtpKernel& k) { return k.pos; })
        .def_property_readonly("head", [](const GtpKernel& k) { return k.head; })
        .def_property_readonly("busy", [](const GtpKernel& k) { return k.busy; })
        .def_property_readonly("target", [](const GtpKernel& k) { return k.target; })
        .def_property_readonly("carrying", [](const GtpKernel& k) { return k.carrying; })
        .def_property_readonly("req", [](const GtpKernel& k) { return k.req; })
        .def_property_readonly("requests", [](const GtpKernel& k) { return k.requests; })
        .def_property_readonly("requested", [](const GtpKernel& k) { return to_np(k.requested); })
        .def_property_readonly("shelf_loc", [](const GtpKernel& k) { return to_np(k.shelf_loc); })
        .def_property_readonly("shelf_at_cell", [](const GtpKernel& k) { return to_np(k.shelf_at_cell); })
        .def_property_readonly("stuck_count", [](const GtpKernel& k) { return k.stuck_count; })
        .def_property_readonly("fixing", [](const GtpKernel& k) { return k.fixing; })
        .def_property_readonly("paths", [](const GtpKernel& k) { return k.path; });

    py::class_<PyGtpBatch>(m, "GtpBatch", "K GtpKernels stepped by one call, outputs written into stacked arrays")
        .def(py::init<const py::list&, const py::list&, const py::list&,
                      const py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>&>(),
             py::arg("kernels"), py::arg("sources"), py::arg("empties"), py::arg("manager_idx"))
        .def("__len__", [](const PyGtpBatch& b) { return b.batch.size(); })
        .def("step", [](PyGtpBatch& b, const py::object& active, const py::object& agv, const py::object& picker,
                        bool enforce_mask, const py::object& counters) {
            const GtpKernel& k0 = b.batch.kernel(0);
            const py::ssize_t K = b.batch.size();
            const char* w = "GtpBatch.step";
            return b.batch.step(buffer_of<std::uint8_t>(w, "active", active, K, false),
                                buffer_of<std::int64_t>(w, "agv actions", agv, K * k0.cfg.n_agvs, false),
                                buffer_of<std::int64_t>(w, "picker actions", picker, K * k0.cfg.n_pickers, false),
                                enforce_mask,
                                buffer_of<std::int64_t>(w, "counters", counters, K * warehouse::kGtpCounterCount, true));
        }, py::arg("active"), py::arg("agv"), py::arg("picker"), py::arg("enforce_mask"), py::arg("counters"))
        .def("finish", [](PyGtpBatch& b, const py::object& active, const py::object& obs_agv,
                          const py::object& obs_picker, const py::object& mask_agv, const py::object& mask_picker,
                          const py::object& reward_agv, const py::object& reward_picker, const py::object& idle_agv,
                          const py::object& idle_picker, const py::object& manager_obs) {
            const GtpKernel& k0 = b.batch.kernel(0);
            const py::ssize_t K = b.batch.size(), na = k0.cfg.n_agvs, np_ = k0.cfg.n_pickers, A = k0.n_actions;
            const char* w = "GtpBatch.finish";
            GtpBatchArrays o;
            o.obs_agv = buffer_of<float>(w, "obs_agv", obs_agv, K * na * k0.cfg.obs_dim_agv, true);
            o.obs_picker = buffer_of<float>(w, "obs_picker", obs_picker, K * np_ * k0.cfg.obs_dim_picker, true);
            o.mask_agv = buffer_of<std::int8_t>(w, "mask_agv", mask_agv, K * na * A, true);
            o.mask_picker = buffer_of<std::int8_t>(w, "mask_picker", mask_picker, K * np_ * A, true);
            o.reward_agv = buffer_of<float>(w, "reward_agv", reward_agv, K * na, true);
            o.reward_picker = buffer_of<float>(w, "reward_picker", reward_picker, K * np_, true);
            o.idle_agv = buffer_of<std::uint8_t>(w, "idle_agv", idle_agv, K * na, true);
            o.idle_picker = buffer_of<std::uint8_t>(w, "idle_picker", idle_picker, K * np_, true);
            o.manager_obs = buffer_of<float>(w, "manager_obs", manager_obs, K * b.batch.manager_dim(), true, true);
            b.batch.finish(buffer_of<std::uint8_t>(w, "active", active, K, false), o);
        }, py::arg("active"), py::arg("obs_agv"), py::arg("obs_picker"), py::arg("mask_agv"), py::arg("mask_picker"),
           py::arg("reward_agv"), py::arg("reward_picker"), py::arg("idle_agv"), py::arg("idle_picker"),
           py::arg("manager_obs") = py::none());
}
