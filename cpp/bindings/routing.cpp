// Python face of the routing core. Arrays arrive as plain py::array and are
// checked here (dtype, C-contiguity, shape) so that every bad input raises
// ValueError naming the argument, as docs/CONTRACTS.md promises; pybind11's own
// conversions would either copy silently or raise TypeError. The searches run
// with the GIL released.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>
#include <utility>
#include <vector>

#include "warehouse/routing.hpp"

namespace py = pybind11;
using warehouse::CsrGraph;
using warehouse::PathBatch;

namespace {

std::string dtype_name(const py::array& a) { return py::str(a.dtype()).cast<std::string>(); }

std::string shape_str(const py::array& a) {
    std::string s = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
    return s + (a.ndim() == 1 ? ",)" : ")");
}

// Checks dtype T (or, with bool_ok, numpy bool for uint8 masks), C-contiguity and
// number of dimensions; returns the data pointer.
// Lists and other non-arrays are refused (not converted): a silent conversion
// would pick int64/float64 and fail the dtype check with a less clear message.
py::array as_array(const char* fn, const char* name, const py::object& obj) {
    if (!py::isinstance<py::array>(obj))
        throw py::value_error(std::string(fn) + ": " + name + " must be a numpy array, got " +
                              py::str(py::type::of(obj).attr("__name__")).cast<std::string>());
    return obj.cast<py::array>();
}

// Same numpy type number and native byte order: a native int32 carrying metadata
// is fine, a byte-swapped one is not (the core reads native memory).
template <class T>
bool same_dtype(const py::dtype& d) {
    if (d.num() != py::dtype::of<T>().num()) return false;
    const char order = d.byteorder();
    const std::uint16_t probe = 1;
    const bool little = *reinterpret_cast<const unsigned char*>(&probe) == 1;
    return order == '=' || order == '|' || order == (little ? '<' : '>');
}

template <class T>
const T* checked(const char* fn, const char* name, const py::array& a, py::ssize_t ndim, bool bool_ok = false) {
    const bool dtype_ok = same_dtype<T>(a.dtype()) || (bool_ok && same_dtype<bool>(a.dtype()));
    if (!dtype_ok)
        throw py::value_error(std::string(fn) + ": " + name + " must have dtype " +
                              py::str(py::dtype::of<T>()).cast<std::string>() + ", got " + dtype_name(a));
    if (a.ndim() != ndim)
        throw py::value_error(std::string(fn) + ": " + name + " must be " + std::to_string(ndim) +
                              "-dimensional, got shape " + shape_str(a));
    if (!(a.flags() & py::array::c_style))
        throw py::value_error(std::string(fn) + ": " + name + " must be C-contiguous");
    return static_cast<const T*>(a.data());
}

CsrGraph graph_of(const char* fn, const py::array& indptr, const py::array& indices, const py::array& lengths) {
    CsrGraph g;
    g.indptr = checked<std::int32_t>(fn, "indptr", indptr, 1);
    g.indices = checked<std::int32_t>(fn, "indices", indices, 1);
    g.lengths = checked<double>(fn, "lengths", lengths, 1);
    if (indptr.shape(0) < 1) throw py::value_error(std::string(fn) + ": indptr must have n + 1 >= 1 entries");
    g.n = indptr.shape(0) - 1;
    g.m = indices.shape(0);
    if (lengths.shape(0) != g.m)
        throw py::value_error(std::string(fn) + ": lengths has " + std::to_string(lengths.shape(0)) +
                              " entries but indices has " + std::to_string(g.m));
    return g;
}

void check_threads(const char* fn, int threads) {
    if (threads < 0) throw py::value_error(std::string(fn) + ": threads must be >= 0 (0 = all hardware threads)");
}

// Hands a vector's buffer to numpy without copying it.
template <class T>
py::array_t<T> to_numpy(std::vector<T>&& v) {
    auto* owned = new std::vector<T>(std::move(v));
    py::capsule free_when_done(owned, [](void* p) { delete static_cast<std::vector<T>*>(p); });
    return py::array_t<T>(static_cast<py::ssize_t>(owned->size()), owned->data(), free_when_done);
}

py::tuple to_python(PathBatch&& batch) {
    return py::make_tuple(to_numpy(std::move(batch.nodes)), to_numpy(std::move(batch.offsets)));
}

// std::invalid_argument from the core becomes ValueError; prefix the function name.
template <class F>
auto with_name(const char* fn, F&& f) -> decltype(f()) {
    try {
        return f();
    } catch (const std::invalid_argument& e) {
        throw py::value_error(std::string(fn) + ": " + e.what());
    }
}

warehouse::RowMatrixXd py_distance_matrix(const py::object& indptr_obj, const py::object& indices_obj,
                                          const py::object& lengths_obj, const py::object& sources_obj,
                                          const py::object& targets_obj, int threads) {
    const char* fn = "distance_matrix";
    const py::array indptr = as_array(fn, "indptr", indptr_obj), indices = as_array(fn, "indices", indices_obj),
                    lengths = as_array(fn, "lengths", lengths_obj), sources = as_array(fn, "sources", sources_obj),
                    targets = as_array(fn, "targets", targets_obj);
    const CsrGraph g = graph_of(fn, indptr, indices, lengths);
    const auto* src = checked<std::int32_t>(fn, "sources", sources, 1);
    const auto* tgt = checked<std::int32_t>(fn, "targets", targets, 1);
    check_threads(fn, threads);
    const auto k = sources.shape(0), t = targets.shape(0);
    return with_name(fn, [&] {
        py::gil_scoped_release release;
        return warehouse::distance_matrix(g, src, k, tgt, t, threads);
    });
}

py::tuple py_shortest_paths(const py::object& indptr_obj, const py::object& indices_obj, const py::object& lengths_obj,
                            const py::object& starts_obj, const py::object& goals_obj, const py::object& allowed,
                            int threads) {
    const char* fn = "shortest_paths";
    const py::array indptr = as_array(fn, "indptr", indptr_obj), indices = as_array(fn, "indices", indices_obj),
                    lengths = as_array(fn, "lengths", lengths_obj), starts = as_array(fn, "starts", starts_obj),
                    goals = as_array(fn, "goals", goals_obj);
    const CsrGraph g = graph_of(fn, indptr, indices, lengths);
    const auto* s = checked<std::int32_t>(fn, "starts", starts, 1);
    const auto* t = checked<std::int32_t>(fn, "goals", goals, 1);
    if (starts.shape(0) != goals.shape(0))
        throw py::value_error(std::string(fn) + ": starts and goals must have the same length, got " +
                              std::to_string(starts.shape(0)) + " and " + std::to_string(goals.shape(0)));
    check_threads(fn, threads);
    const std::uint8_t* mask = nullptr;
    py::array allowed_arr;
    if (!allowed.is_none()) {
        allowed_arr = as_array(fn, "allowed", allowed);
        mask = checked<std::uint8_t>(fn, "allowed", allowed_arr, 1, /*bool_ok=*/true);
        if (allowed_arr.shape(0) != g.n)
            throw py::value_error(std::string(fn) + ": allowed must have one entry per node (" + std::to_string(g.n) +
                                  "), got " + std::to_string(allowed_arr.shape(0)));
    }
    const auto count = starts.shape(0);
    PathBatch batch = with_name(fn, [&] {
        py::gil_scoped_release release;
        return warehouse::shortest_paths(g, s, t, count, mask, threads);
    });
    return to_python(std::move(batch));
}

py::tuple py_grid_paths(const py::object& passable_obj, const py::object& starts_obj, const py::object& goals_obj,
                        bool turn_penalty, bool first_reached) {
    const char* fn = "grid_paths";
    const py::array passable = as_array(fn, "passable", passable_obj), starts = as_array(fn, "starts", starts_obj),
                    goals = as_array(fn, "goals", goals_obj);
    const auto* grid = checked<std::uint8_t>(fn, "passable", passable, 2, /*bool_ok=*/true);
    const auto* s = checked<std::int32_t>(fn, "starts", starts, 2);
    const auto* t = checked<std::int32_t>(fn, "goals", goals, 2);
    if (starts.shape(1) != 2) throw py::value_error(std::string(fn) + ": starts must have shape (N, 2), got " + shape_str(starts));
    if (goals.shape(1) != 2) throw py::value_error(std::string(fn) + ": goals must have shape (N, 2), got " + shape_str(goals));
    if (starts.shape(0) != goals.shape(0))
        throw py::value_error(std::string(fn) + ": starts and goals must have the same length, got " +
                              std::to_string(starts.shape(0)) + " and " + std::to_string(goals.shape(0)));
    const auto rows = passable.shape(0), cols = passable.shape(1), count = starts.shape(0);
    PathBatch batch = with_name(fn, [&] {
        py::gil_scoped_release release;
        return warehouse::grid_paths(grid, rows, cols, s, t, count, turn_penalty, first_reached);
    });
    return to_python(std::move(batch));
}

}  // namespace

void bind_routing(py::module_& m) {
    m.def("distance_matrix", &py_distance_matrix, py::arg("indptr"), py::arg("indices"), py::arg("lengths"),
          py::arg("sources"), py::arg("targets"), py::arg("threads") = 0,
          R"doc(Shortest distances float64[k, t] from each source to each target of a directed CSR graph.

+inf where unreachable. BFS when all lengths are equal, Dijkstra otherwise; parallel over
sources (threads=0: all hardware threads, used only when the work is worth it); GIL released.
Arrays must be C-contiguous: indptr/indices/sources/targets int32, lengths float64.)doc");
    m.def("shortest_paths", &py_shortest_paths, py::arg("indptr"), py::arg("indices"), py::arg("lengths"),
          py::arg("starts"), py::arg("goals"), py::arg("allowed") = py::none(), py::arg("threads") = 0,
          R"doc(Optimal paths starts[i] -> goals[i] as (nodes int32[total], offsets int64[N+1]).

Path i = nodes[offsets[i]:offsets[i+1]], start and goal included, empty if unreachable.
allowed (uint8 or bool [n], optional): nodes with 0 are never entered except the goal; the
start is always allowed. Ties: from each node, the first CSR out-edge on a shortest path.)doc");
    m.def("grid_paths", &py_grid_paths, py::arg("passable"), py::arg("starts"), py::arg("goals"),
          py::arg("turn_penalty") = true, py::arg("first_reached") = true,
          R"doc(4-connected A* on a grid: (cells int32[total] flat row*cols+col, offsets int64[N+1]).

passable uint8 (or bool) [R, C]; starts/goals int32 [N, 2] as (row, col), always passable.
turn_penalty: +1 per change of direction. first_reached: a cell keeps the first route that
reaches it (fast, not optimal). turn_penalty=False, first_reached=False is plain optimal A*
and reproduces TA-RWARE's pyastar2d search exactly (same tie-breaking).)doc");
}
