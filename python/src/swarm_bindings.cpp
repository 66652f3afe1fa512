// diffeomap.Swarm (see bindings.hpp): registered by the next change.
#include "bindings.hpp"

namespace diffeomap::python {
void bind_swarm(py::module_&) {}
}  // namespace diffeomap::python
