// Entry point of warehouse._core. Each topic binds itself from its own file
// (routing.cpp, gtp_step.cpp, ...) so that files stay one idea each.
#include <pybind11/pybind11.h>

namespace py = pybind11;

void bind_routing(py::module_& m);
void bind_gtp(py::module_& m);
void bind_ptg(py::module_& m);
void bind_order_draws(py::module_& m);

PYBIND11_MODULE(_core, m) {
    m.doc() = "warehouse routing core: grid graphs, distance matrices, batched shortest paths";
    bind_routing(m);
    bind_gtp(m);
    bind_ptg(m);
    bind_order_draws(m);
}
