// The native part of the Python package hosmid (python/hosmid/__init__.py adds the
// pure-Python layer: identify's result and error, pandas conversions). docs/python.md.

#include "python/bindings.h"

PYBIND11_MODULE(_hosmid, m) {
  m.doc() = "hosmid: identification of gimbaled gyroscopes (Brown & Shtessel, AIAA 2011-6395)";
  hosmid::python::BindRecording(m);
  hosmid::python::BindPipelines(m);
}
