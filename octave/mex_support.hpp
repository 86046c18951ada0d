#pragma once
// What the MEX functions of sense share (docs/octave.md): one sense::Error becomes one
// Octave/MATLAB error whose identifier names its category (sense:input, sense:usage,
// sense:resource, sense:internal); controllers are cached per file; JSON summaries
// become structs. Written against the MEX API only, so that the same sources build
// with Octave's `mkoctfile --mex` and MATLAB's `mex`.
#include <sense/controller_queries.hpp>
#include <sense/error.hpp>

#include <mex.h>
#include <nlohmann/json.hpp>

#include <sys/stat.h>

#include <cctype>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace sense::mex {

inline const char* error_id(ErrorCategory c) {
  switch (c) {
    case ErrorCategory::input: return "sense:input";
    case ErrorCategory::usage: return "sense:usage";
    case ErrorCategory::resource: return "sense:resource";
    case ErrorCategory::internal: return "sense:internal";
  }
  return "sense:internal";
}

// Runs body; any error is raised once no C++ object of the body is alive any more
// (mexErrMsgIdAndTxt does not return).
template <class Body>
void guarded(Body&& body) {
  std::string id, message;
  try {
    body();
    return;
  } catch (const Error& e) {
    id = error_id(e.category());
    message = e.what();
  } catch (const std::exception& e) {
    id = "sense:internal";
    message = e.what();
  }
  mexErrMsgIdAndTxt(id.c_str(), "%s", message.c_str());
}

inline std::string text_of(const mxArray* a, const char* what) {
  if (!a || !mxIsChar(a)) throw Error(std::string(what) + ": expected a string", ErrorCategory::usage);
  char* s = mxArrayToString(a);
  std::string out(s ? s : "");
  mxFree(s);
  return out;
}

inline double number_of(const mxArray* a, const char* what) {
  if (!a || !mxIsNumeric(a) || mxGetNumberOfElements(a) != 1)
    throw Error(std::string(what) + ": expected a number", ErrorCategory::usage);
  return mxGetScalar(a);
}

inline std::vector<double> numbers_of(const mxArray* a, const char* what) {
  if (!a || !mxIsDouble(a)) throw Error(std::string(what) + ": expected numbers", ErrorCategory::usage);
  const double* p = mxGetPr(a);
  return std::vector<double>(p, p + mxGetNumberOfElements(a));
}

// The controller file of a struct from sense_load, or a file name.
inline std::string controller_file_of(const mxArray* a) {
  if (a && mxIsStruct(a)) {
    const mxArray* f = mxGetField(a, 0, "file");
    if (!f) throw Error("controller: a struct from sense_load (with a field 'file')", ErrorCategory::usage);
    return text_of(f, "controller.file");
  }
  return text_of(a, "controller");
}

// The queries of a controller file, read again only when the file changed.
inline const ControllerQueries& controller(const std::string& file) {
  struct Entry {
    long long mtime = 0;
    std::unique_ptr<ControllerQueries> queries;
  };
  // Never destroyed: at exit the engine's BDD package may be gone before this library's statics.
  static auto& cache = *new std::map<std::string, Entry>;
  struct stat st {};
  const long long mtime = ::stat(file.c_str(), &st) == 0 ? static_cast<long long>(st.st_mtime) : -1;
  Entry& e = cache[file];
  if (!e.queries || e.mtime != mtime) {
    e.queries.reset();
    e.queries = std::make_unique<ControllerQueries>(file);
    e.mtime = mtime;
  }
  return *e.queries;
}

inline mxArray* strings(const std::vector<std::string>& v) {
  mxArray* c = mxCreateCellMatrix(1, v.size());
  for (std::size_t i = 0; i < v.size(); ++i) mxSetCell(c, i, mxCreateString(v[i].c_str()));
  return c;
}

// A field name MATLAB accepts: letters, digits and underscores, a letter first.
inline std::string field_name(const std::string& key) {
  std::string out;
  for (char ch : key) out += std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_';
  if (out.empty() || !std::isalpha(static_cast<unsigned char>(out[0]))) out = "x" + out;
  return out;
}

// JSON as Octave values: objects as structs, arrays of numbers as row vectors, other arrays
// as cells, strings as char, booleans as logical, null as [].
inline mxArray* from_json(const nlohmann::json& j) {
  if (j.is_null()) return mxCreateDoubleMatrix(0, 0, mxREAL);
  if (j.is_boolean()) return mxCreateLogicalScalar(j.get<bool>());
  if (j.is_number()) return mxCreateDoubleScalar(j.get<double>());
  if (j.is_string()) return mxCreateString(j.get<std::string>().c_str());
  if (j.is_array()) {
    bool numbers = true;
    for (const auto& v : j) numbers = numbers && v.is_number();
    if (numbers) {
      mxArray* a = mxCreateDoubleMatrix(1, j.size(), mxREAL);
      double* p = mxGetPr(a);
      for (std::size_t i = 0; i < j.size(); ++i) p[i] = j[i].get<double>();
      return a;
    }
    mxArray* c = mxCreateCellMatrix(1, j.size());
    for (std::size_t i = 0; i < j.size(); ++i) mxSetCell(c, i, from_json(j[i]));
    return c;
  }
  mxArray* s = mxCreateStructMatrix(1, 1, 0, nullptr);
  for (const auto& [key, value] : j.items()) {
    const std::string name = field_name(key);
    mxAddField(s, name.c_str());
    mxSetField(s, 0, name.c_str(), from_json(value));
  }
  return s;
}

}  // namespace sense::mex
