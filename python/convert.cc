#include "python/convert.h"

#include <pybind11/stl.h>

#include <algorithm>
#include <bit>
#include <cassert>
#include <iterator>

#include <fmt/format.h>

namespace rewardc::python {
namespace {

Exceptions exceptions;

// Element (i, j) of a view as a double.
template <typename T>
void CopyGeneral(const T* data, const ArrayView& v, double* block) {
  for (ptrdiff_t j = 0; j < v.cols; ++j) {
    double* out = block + j * v.rows;
    const T* column = data + j * v.stride1;
    for (ptrdiff_t i = 0; i < v.rows; ++i) out[i] = static_cast<double>(column[i * v.stride0]);
  }
}

// Rows of K values one after the other (a C-contiguous (N, K) array, or
// rows of one with a row stride): one pass over the data, K output streams.
template <int K, typename T>
void CopyRows(const T* data, ptrdiff_t rows, ptrdiff_t stride0, double* block) {
  double* out[K];
  for (int j = 0; j < K; ++j) out[j] = block + j * rows;
  for (ptrdiff_t i = 0; i < rows; ++i) {
    const T* row = data + i * stride0;
    for (int j = 0; j < K; ++j) out[j][i] = static_cast<double>(row[j]);
  }
}

// Longer rows, in tiles of 32 rows: a column of a tile is written as one
// run, and the tile stays in L1 while its columns are read. (Writing every
// column's stream row by row is 3x slower at N = 4096: 12 streams 32 KiB
// apart compete for the same L1 sets.)
template <typename T>
void CopyTiles(const T* data, ptrdiff_t rows, ptrdiff_t cols, ptrdiff_t stride0, double* block) {
  constexpr ptrdiff_t kTile = 32;
  for (ptrdiff_t i0 = 0; i0 < rows; i0 += kTile) {
    const ptrdiff_t m = std::min(kTile, rows - i0);
    for (ptrdiff_t j = 0; j < cols; ++j) {
      double* out = block + j * rows + i0;
      const T* in = data + i0 * stride0 + j;
      for (ptrdiff_t b = 0; b < m; ++b) out[b] = static_cast<double>(in[b * stride0]);
    }
  }
}

template <typename T>
void Copy(const T* data, const ArrayView& v, double* block) {
  if (v.cols == 1 || v.stride1 == 1) {
    switch (v.cols) {
      case 1: return CopyRows<1>(data, v.rows, v.stride0, block);
      case 2: return CopyRows<2>(data, v.rows, v.stride0, block);
      case 3: return CopyRows<3>(data, v.rows, v.stride0, block);
      case 4: return CopyRows<4>(data, v.rows, v.stride0, block);
      default: return CopyTiles(data, v.rows, v.cols, v.stride0, block);
    }
  }
  CopyGeneral(data, v, block);
}

}  // namespace

const Exceptions& ModuleExceptions() { return exceptions; }

void RegisterExceptions(py::module_& m) {
  // The types are created once and kept for the life of the process (the
  // module holds a reference too), so raising never looks them up.
  exceptions.task_error = PyErr_NewExceptionWithDoc(
      "rewardc.TaskError",
      "A task id or task file that cannot be loaded; .errors lists every problem "
      "(file:line:col: error: message).",
      PyExc_ValueError, nullptr);
  exceptions.compile_error = PyErr_NewExceptionWithDoc(
      "rewardc.CompileError",
      "A reward that does not compile; .diagnostics holds every diagnostic (errors "
      "and warnings), str() the errors in the compiler's format.",
      PyExc_ValueError, nullptr);
  if (exceptions.task_error == nullptr || exceptions.compile_error == nullptr)
    throw py::error_already_set();
  m.add_object("TaskError", py::handle(exceptions.task_error));
  m.add_object("CompileError", py::handle(exceptions.compile_error));
}

void RaiseWith(PyObject* type, const std::string& message, const char* attribute,
               py::object value) {
  py::object exc = py::reinterpret_borrow<py::object>(type)(message);
  exc.attr(attribute) = std::move(value);
  PyErr_SetObject(type, exc.ptr());
  throw py::error_already_set();
}

TaskPtr LoadTaskOrRaise(const std::string& id_or_path) {
  tasks::LoadResult r;
  {
    py::gil_scoped_release release;
    r = tasks::LoadTask(id_or_path);
  }
  if (r.spec) return std::make_shared<const tasks::TaskSpec>(std::move(*r.spec));
  std::vector<std::string> errors;
  for (const tasks::TaskError& e : r.errors) errors.push_back(tasks::ToString(e));
  std::string message = fmt::format("cannot load task `{}`", id_or_path);
  for (const std::string& e : errors) message += "\n" + e;
  RaiseWith(ModuleExceptions().task_error, message, "errors", py::cast(errors));
}

TaskPtr TaskArg(py::handle task) {
  if (py::isinstance<PyTask>(task)) return task.cast<const PyTask&>().spec;
  if (py::isinstance<py::str>(task)) return LoadTaskOrRaise(task.cast<std::string>());
  if (py::hasattr(task, "__fspath__")) {
    return LoadTaskOrRaise(py::module_::import("os").attr("fspath")(task).cast<std::string>());
  }
  throw py::type_error(fmt::format(
      "task must be a rewardc.Task, a task id such as 'quadcopter/hovering' or a path to a "
      "task file, not {}",
      py::str(py::type::handle_of(task).attr("__name__")).cast<std::string>()));
}

std::string SourceArg(py::handle source, std::string* name) {
  if (py::isinstance<py::str>(source)) return source.cast<std::string>();
  if (py::isinstance<py::bytes>(source)) return source.cast<std::string>();
  if (py::hasattr(source, "__fspath__")) {
    const py::object path = py::module_::import("os").attr("fspath")(source);
    if (name->empty()) *name = py::str(path).cast<std::string>();
    py::object file = py::module_::import("io").attr("open")(path, "rb");
    py::object data = file.attr("read")();
    file.attr("close")();
    return data.cast<std::string>();
  }
  throw py::type_error(
      fmt::format("source must be str, bytes or a path (os.PathLike), not {}",
                  py::str(py::type::handle_of(source).attr("__name__")).cast<std::string>()));
}

py::array AsArray(py::handle obj, const std::string& what) {
  if (py::isinstance<py::array>(obj)) return py::reinterpret_borrow<py::array>(obj);
  try {
    return py::module_::import("numpy").attr("asarray")(obj);
  } catch (py::error_already_set& e) {
    throw py::type_error(fmt::format(
        "{} cannot be read as an array ({}: {})", what,
        py::str(py::type::handle_of(obj).attr("__name__")).cast<std::string>(), e.what()));
  }
}

void RequireFloat(const py::array& a, const std::string& what) {
  const py::dtype dt = a.dtype();
  if (dt.kind() == 'f' && (dt.itemsize() == 8 || dt.itemsize() == 4)) return;
  throw py::value_error(fmt::format(
      "{} has dtype {}; expected float64 or float32 (convert with .astype(numpy.float64))", what,
      py::str(py::handle(dt)).cast<std::string>()));
}

namespace {

// The view of a float64 / float32 ndarray of rank 1 or 2 read where it is,
// or false when it must be copied first (another byte order, misaligned,
// strides that are not whole items). Reads numpy's structs directly: no
// reference counting, no Python calls.
bool ViewInPlace(PyObject* array, ArrayView* v) {
  const auto* a = py::detail::array_proxy(array);
  const auto* d = py::detail::array_descriptor_proxy(a->descr);
  // 4 or 8 bytes (the caller checked): whole items are tested with a mask
  const int shift = d->elsize == 8 ? 3 : 2;
  const uintptr_t mask = (uintptr_t{1} << shift) - 1;
  const bool native = d->byteorder == '=' || d->byteorder == '|' ||
                      d->byteorder == (std::endian::native == std::endian::little ? '<' : '>');
  uintptr_t misaligned = reinterpret_cast<uintptr_t>(a->data);
  for (int k = 0; k < a->nd; ++k) misaligned |= static_cast<uintptr_t>(a->strides[k]);
  if (!native || (misaligned & mask) != 0) return false;
  v->data = a->data;
  v->f32 = shift == 2;
  v->ndim = a->nd;
  v->rows = a->nd >= 1 ? a->dimensions[0] : 1;
  v->cols = a->nd >= 2 ? a->dimensions[1] : 1;
  v->stride0 = a->nd >= 1 ? a->strides[0] >> shift : 0;
  v->stride1 = a->nd >= 2 ? a->strides[1] >> shift : 0;
  return true;
}

}  // namespace

ArrayView ViewOf(py::array* a) {
  ArrayView v;
  if (ViewInPlace(a->ptr(), &v)) return v;
  *a = py::module_::import("numpy").attr("ascontiguousarray")(
      *a, a->itemsize() == 8 ? py::dtype::of<double>() : py::dtype::of<float>());
  if (!ViewInPlace(a->ptr(), &v))
    throw py::value_error("numpy.ascontiguousarray gave an array it cannot read");
  return v;
}

PyObject* NewArrayObject(PyObject* descr, std::initializer_list<ptrdiff_t> shape) {
  Py_intptr_t dims[4] = {};
  assert(shape.size() <= std::size(dims));
  std::copy(shape.begin(), shape.end(), dims);
  auto& api = py::detail::npy_api::get();
  // steals the reference to descr
  PyObject* array = api.PyArray_NewFromDescr_(
      api.PyArray_Type_, descr, static_cast<int>(shape.size()), dims, nullptr, nullptr, 0, nullptr);
  if (array == nullptr) throw py::error_already_set();
  return array;
}

py::dict RowsAsDict(const py::array_t<double>& block, std::span<const py::object> keys) {
  auto& api = py::detail::npy_api::get();
  const auto* b = py::detail::array_proxy(block.ptr());
  Py_intptr_t n = b->nd == 2 ? b->dimensions[1] : 0;
  py::dict out;
  for (size_t r = 0; r < keys.size(); ++r) {
    py::object row = py::reinterpret_steal<py::object>(
        api.PyArray_NewFromDescr_(api.PyArray_Type_, py::dtype::of<double>().release().ptr(), 1, &n,
                                  nullptr, b->data + r * static_cast<size_t>(n) * sizeof(double),
                                  py::detail::npy_api::NPY_ARRAY_WRITEABLE_, nullptr));
    if (!row) throw py::error_already_set();
    // steals a reference to the block: the row keeps it alive
    if (api.PyArray_SetBaseObject_(row.ptr(), block.inc_ref().ptr()) != 0)
      throw py::error_already_set();
    if (PyDict_SetItem(out.ptr(), keys[r].ptr(), row.ptr()) != 0) throw py::error_already_set();
  }
  return out;
}

std::string BatchedShape(int dim) { return dim == 1 ? "(N,)" : fmt::format("(N, {})", dim); }

std::string ShapeText(const py::array& a) {
  if (a.ndim() == 1) return fmt::format("({},)", a.shape(0));
  std::string s = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) s += (d ? ", " : "") + std::to_string(a.shape(d));
  return s + ")";
}

void CopyComponentMajor(const ArrayView& v, double* block) {
  if (v.f32) {
    Copy(static_cast<const float*>(v.data), v, block);
  } else {
    Copy(static_cast<const double*>(v.data), v, block);
  }
}

}  // namespace rewardc::python
