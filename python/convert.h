// What the module's bindings share: the Python exception types, task
// arguments, numpy arrays in and out.
//
// Consumes: Python objects handed to the module's functions (a task id, a
// path, a Task; arrays or anything numpy.asarray converts). Produces: the
// C++ values the stages take (tasks::TaskSpec, typed views of array data),
// or a Python exception whose message names the argument and what it
// should have been.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <cstddef>
#include <initializer_list>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "tasks/task_spec.h"

namespace rewardc::python {

namespace py = pybind11;

// The Python exception types the module defines (rewardc.TaskError,
// rewardc.CompileError), created once by RegisterExceptions; they live as
// long as the module does.
struct Exceptions {
  PyObject* task_error = nullptr;     // subclass of ValueError, with .errors
  PyObject* compile_error = nullptr;  // subclass of ValueError, with .diagnostics
};
const Exceptions& ModuleExceptions();
void RegisterExceptions(py::module_& m);

// Raises `type(message)` with the given attribute set on the exception.
[[noreturn]] void RaiseWith(PyObject* type, const std::string& message, const char* attribute,
                            py::object value);

// A loaded task, shared by the Task object and everything made from it.
using TaskPtr = std::shared_ptr<const tasks::TaskSpec>;

// What rewardc.Task wraps (bound in tasks.cc).
struct PyTask {
  TaskPtr spec;
};

// Loads a task by id or path, raising rewardc.TaskError with every problem.
TaskPtr LoadTaskOrRaise(const std::string& id_or_path);
// A task argument: a rewardc.Task, a task id, or a path (str or os.PathLike).
TaskPtr TaskArg(py::handle task);

// The text of a source argument: str (UTF-8), bytes (as they are), or an
// os.PathLike (the file's bytes; *name becomes its path when empty).
std::string SourceArg(py::handle source, std::string* name);

// A read-only view of a numeric array of rank 1 or 2, with strides in
// elements: element (i, j) is at data[i * stride0 + j * stride1].
struct ArrayView {
  const void* data = nullptr;
  bool f32 = false;  // float32, else float64
  int ndim = 0;
  ptrdiff_t rows = 0, cols = 1;
  ptrdiff_t stride0 = 0, stride1 = 0;
};

// numpy.asarray(obj) unless obj already is an ndarray (no copy either way
// for arrays; torch CPU tensors and lists convert). An object numpy cannot
// convert raises TypeError naming `what`.
py::array AsArray(py::handle obj, const std::string& what);

// The dtype check: float64 or float32, else a ValueError naming `what` and
// the dtype it has ("observable `copter_pos` has dtype int64; expected float64
// or float32 (use .astype(numpy.float64))").
void RequireFloat(const py::array& a, const std::string& what);

// The view of a float64 / float32 array whose rank (1 or 2) the caller has
// checked. An array in another byte order, misaligned, or with strides that
// are not whole items is first copied into a normal one, which replaces *a
// (so the caller keeps it alive as long as the view).
ArrayView ViewOf(py::array* a);

// "(N, 3)" / "(N,)": the shape a batched value of dim components has.
std::string BatchedShape(int dim);
// "(5, 2)": a shape as numpy prints it.
std::string ShapeText(const py::array& a);

// Copies a (rows x cols) view into a component-major block of doubles:
// block[j * rows + i] = v(i, j), the layout of runtime::ObsBatch. Runs
// without the GIL (it touches no Python object).
void CopyComponentMajor(const ArrayView& v, double* block);

// A new C-contiguous array of the given shape (at most 4 dimensions) whose
// data the caller fills. Made by numpy's C API directly: pybind11's array
// constructor builds shape and stride vectors, which was a fifth of what a
// reward call on one env added to the program's time.
PyObject* NewArrayObject(PyObject* descr, std::initializer_list<ptrdiff_t> shape);
template <typename T>
py::array_t<T> NewArray(std::initializer_list<ptrdiff_t> shape) {
  return py::reinterpret_steal<py::array_t<T>>(
      NewArrayObject(py::dtype::of<T>().release().ptr(), shape));
}

// {keys[r]: row r of block}: the rows of a C-contiguous (keys.size() x n)
// float64 array as (n,) arrays that share its data (and keep it alive).
py::dict RowsAsDict(const py::array_t<double>& block, std::span<const py::object> keys);

}  // namespace rewardc::python
